"""Inverse → forward round trips (issue 17): the excitations (or activations) an inverse study solved drive a
forward run of the same limb under the same loads, which must follow the motion the inverse study was given."""

import json

import numpy as np
import pytest

from pipeline.io.tables import read_table

STUDY = "flexion_extension_round_trip.toml"


@pytest.fixture(scope="module")
def inverse_run(tmp_path_factory):
    """The shipped upper-limb flexion–extension solved with MSO over its first half second, in a scratch copy; the
    round trip at rtol = atol = 1e-7 (its error is the frame step's, not the integrator's: docs/mso.md)."""
    from tests.catalogue import Workspace

    workspace = Workspace(tmp_path_factory.mktemp("round_trip"))
    folder = workspace.robot("upper_limb")
    workspace.edit(folder / "flexion_extension.toml", "end = 4.0", "end = 0.5")
    workspace.edit(folder / STUDY, 'results = "../../results/upper_limb_flexion_extension"', 'results = "inverse"')
    workspace.edit(folder / STUDY, "rtol = 1e-8\natol = 1e-8", "rtol = 1e-7\natol = 1e-7")
    result = workspace.run("run", folder / "flexion_extension.toml", "--out", folder / "inverse")
    assert result.code == 0, result.err
    return workspace, folder


def forward(inverse_run, name, *edits):
    workspace, folder = inverse_run
    study = folder / STUDY
    text = study.read_text()
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    (folder / f"{name}.toml").write_text(text)
    result = workspace.run("run", folder / f"{name}.toml", "--out", folder / name)
    assert result.code == 0, result.err
    return json.loads((folder / name / "summary.json").read_text()), read_table(folder / name / "round_trip.csv")


def test_excitations_of_an_mso_run_reproduce_the_elbow_motion_within_half_a_degree(inverse_run):
    summary, table = forward(inverse_run, "excitation")
    assert summary["round_trip_max_error_deg"]["elbow"] < 0.5
    assert summary["activation_kind"] == "excitation"
    inverse = read_table(inverse_run[1] / "inverse" / "coordinates.csv")
    np.testing.assert_allclose(table["elbow.inverse"], inverse["elbow"], atol=1e-9)
    np.testing.assert_allclose(table["elbow.error"], table["elbow.forward"] - table["elbow.inverse"], atol=1e-12)


def test_interpolated_activations_also_reproduce_the_elbow_motion_within_half_a_degree(inverse_run):
    summary, _ = forward(inverse_run, "activation", ('use = "excitation"', 'use = "activation"'))
    assert summary["round_trip_max_error_deg"]["elbow"] < 0.5


def test_activations_of_another_load_do_not_reproduce_the_motion(inverse_run):
    # the check can fail: the same excitations driving the limb without its 20 N load leave the motion
    workspace, folder = inverse_run
    workspace.edit(folder / "flexion_extension.toml", "force = [0.0, 0.0, -20.0]", "force = [0.0, 0.0, 0.0]")
    try:
        summary, _ = forward(inverse_run, "unloaded")
    finally:
        workspace.edit(folder / "flexion_extension.toml", "force = [0.0, 0.0, 0.0]", "force = [0.0, 0.0, -20.0]")
    assert summary["round_trip_max_error_deg"]["elbow"] > 5.0
