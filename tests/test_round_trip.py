"""Inverse → forward round trips (issue 17): the excitations (or activations) an inverse study solved drive a
forward run of the same limb under the same loads, which must follow the motion the inverse study was given."""

import json

import numpy as np
import pytest

from pipeline.analyses.muscle_forward_dynamics import muscle_forward_dynamics
from pipeline.io.tables import read_table
from pipeline.multibody.kinematics import solve_kinematics
from pipeline.studies import forward, inverse
from pipeline.studies.study_file import load_study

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


def round_trip(inverse_run, name, *edits):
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
    summary, table = round_trip(inverse_run, "excitation")
    assert summary["round_trip_max_error_deg"]["elbow"] < 0.5
    assert summary["activation_kind"] == "excitation"
    inverse = read_table(inverse_run[1] / "inverse" / "coordinates.csv")
    np.testing.assert_allclose(table["elbow.inverse"], inverse["elbow"], atol=1e-9)
    np.testing.assert_allclose(table["elbow.error"], table["elbow.forward"] - table["elbow.inverse"], atol=1e-12)


def test_interpolated_activations_also_reproduce_the_elbow_motion_within_half_a_degree(inverse_run):
    summary, _ = round_trip(inverse_run, "activation", ('use = "excitation"', 'use = "activation"'))
    assert summary["round_trip_max_error_deg"]["elbow"] < 0.5


def test_activations_of_another_load_do_not_reproduce_the_motion(inverse_run):
    # the check can fail: the same excitations driving the limb without its 20 N load leave the motion
    workspace, folder = inverse_run
    workspace.edit(folder / "flexion_extension.toml", "force = [0.0, 0.0, -20.0]", "force = [0.0, 0.0, 0.0]")
    try:
        summary, _ = round_trip(inverse_run, "unloaded")
    finally:
        workspace.edit(folder / "flexion_extension.toml", "force = [0.0, 0.0, 0.0]", "force = [0.0, 0.0, -20.0]")
    assert summary["round_trip_max_error_deg"]["elbow"] > 5.0


@pytest.fixture(scope="module")
def gait_inverse_run(tmp_path_factory):
    """walk_nonphysiological_mso.toml solved into results/walk_mso of a scratch copy (as the gait round trips name)."""
    from tests.catalogue import Workspace

    workspace = Workspace(tmp_path_factory.mktemp("gait_round_trip"))
    folder = workspace.robot("lower_limb")
    result = workspace.run("run", folder / "walk_nonphysiological_mso.toml", "--out", workspace.root / "results" /
                           "walk_mso")
    assert result.code == 0, result.err
    return workspace, folder


def test_at_the_first_stance_frame_the_forward_accelerations_are_the_inverse_kinematics(gait_inverse_run):
    # muscles, hip drivers, prescribed pelvis and sampled ground reaction: the forward model is the inverse one
    _, folder = gait_inverse_run
    study = load_study(folder / "walk_round_trip_stance.toml")
    setup = forward.build(study)
    trip = setup.round_trip
    res = muscle_forward_dynamics(setup.cs, setup.paths, setup.activation, setup.q0, setup.qd0, setup.times[:2],
                                  loads=setup.loads, fatigue=setup.fatigue, physiological=setup.physiological,
                                  settings=study.integrator, motion=trip.motion, joint_torques=trip.joint_torques,
                                  ground_reactions=trip.ground_reactions)
    inverse_setup = inverse.build(load_study(study.inverse.study))
    kin = solve_kinematics(inverse_setup.cs, inverse_setup.motion)
    first = int(np.argmin(np.abs(kin.time - setup.times[0])))
    assert trip.ground_reactions is not None and trip.motion is not None
    assert np.max(np.abs(trip.ground_reactions(setup.times[0])[0].force)) > 300.0       # the foot is loaded
    np.testing.assert_allclose(res.qdd[0], kin.qdd[first], rtol=0, atol=1e-7 * np.max(np.abs(kin.qdd[first])))


def test_a_swing_window_with_the_pelvis_prescribed_follows_every_joint_within_half_a_degree(gait_inverse_run):
    workspace, folder = gait_inverse_run
    study = folder / "walk_round_trip_swing.toml"
    workspace.edit(study, "end = 1.7", "end = 1.6")
    result = workspace.run("run", study, "--out", workspace.root / "swing")
    assert result.code == 0, result.err
    summary = json.loads((workspace.root / "swing" / "summary.json").read_text())
    assert summary["round_trip_prescribed_base"]
    assert {"hip_flexion_r", "hip_adduction_r", "hip_rotation_r"} <= set(summary["round_trip_driver_torques"])
    assert summary["round_trip_max_error_deg_all"] < 0.5


def test_a_fatiguing_hold_round_trips_along_the_inverse_runs_compartments(tmp_path):
    # hold_150N.toml's first second (fatigue in the loop) and its round trip from the activations it solved
    from tests.catalogue import Workspace

    workspace = Workspace(tmp_path)
    folder = workspace.robot("upper_limb")
    workspace.edit(folder / "hold_150N.toml", "end = 100.0", "end = 1.0")
    assert workspace.run("run", folder / "hold_150N.toml", "--out", folder / "hold").code == 0
    (folder / "trip.toml").write_text('analysis = "forward"\n[inverse]\nstudy = "hold_150N.toml"\nresults = "hold"\n'
                                      '[integrator]\nrtol = 1e-8\natol = 1e-8\n')
    result = workspace.run("run", folder / "trip.toml", "--out", folder / "trip")
    assert result.code == 0, result.err
    summary = json.loads((folder / "trip" / "summary.json").read_text())
    assert summary["fatigue"] is True
    assert summary["round_trip_max_error_deg"]["elbow"] < 0.5
    inverse_rc = read_table(folder / "hold" / "muscles.csv")["BIClong.RC"]
    forward_rc = read_table(folder / "trip" / "muscles.csv")["BIClong.RC"]
    assert inverse_rc[-1] < 1 - 1e-4                                   # it does fatigue
    np.testing.assert_allclose(forward_rc, inverse_rc, atol=1e-12)
