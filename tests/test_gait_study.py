"""The gait study end to end: `python -m pipeline run robots/lower_limb/walk_nonphysiological.toml`.

Its files, its frames (every 60 Hz frame of 0.5–2.0 s on OpenSim's grid), the bounded
knee and ankle drivers, the muscles' moments against the muscle-less joint torques, and
`python -m pipeline compare` of its tibialis anterior against walk.toml's.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.io.results_folder import RESULTS_MARKER
from pipeline.studies import inverse
from pipeline.studies.study_file import load_study
from tests.conftest import ROBOTS

LIMB = ROBOTS / "lower_limb"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk") / "nonphysiological"
    assert main(["run", str(LIMB / "walk_nonphysiological.toml"), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def physiological_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk") / "physiological"
    assert main(["-q", "run", str(LIMB / "walk.toml"), "--out", str(out)]) == 0
    return out


def table(path):
    from pipeline.io.tables import read_table

    return read_table(path)


def test_writes_the_tables_and_figures(run):
    for name in ("summary.json", "muscles.csv", "muscles.sto", "coordinates.csv", "reactions.csv", "scene.json",
                 "group_activations.png", "group_forces.png"):
        assert (run / name).is_file(), name


def test_compare_draws_the_tibialis_anterior_of_both_runs(run, physiological_run, tmp_path):
    out = tmp_path / "compare"
    assert main(["-q", "compare", str(physiological_run), str(run), "--muscles", "tib_ant_r", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [RESULTS_MARKER, "compare_tib_ant_r.png"]


def test_frames_are_every_60_hz_frame_from_half_a_second_to_two(run):
    summary = json.loads((run / "summary.json").read_text())
    assert summary["frames"] == summary["frames_solved"] == 91
    assert summary["first_frame_s"] == pytest.approx(0.5, abs=1e-5)
    assert summary["last_frame_s"] == pytest.approx(2.0, abs=1e-5)
    assert summary["infeasible_frames"] == 0
    assert summary["external_loads_skipped"] == ["ExternalForce_2 (calcn_l)"]
    assert summary["wall_time_s"] > 0
    t = table(run / "muscles.csv")["time"]
    assert np.diff(t) == pytest.approx(np.full(90, 1 / 60), abs=1e-6)


def test_knee_and_ankle_drivers_stay_within_epsilon(run):
    r = table(run / "reactions.csv")
    for joint in ("knee_angle_r", "ankle_angle_r"):
        assert np.abs(r[f"{joint}.driver_torque"]).max() <= 1e-3 + 1e-6   # ε, to the QP tolerance
    assert np.abs(r["hip_flexion_r.driver_torque"]).max() > 1.0     # free: takes what the muscles leave


def test_reactions_hold_hip_knee_ankle_forces_and_pelvis_residuals(run):
    names = table(run / "reactions.csv").names
    for joint in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        assert all(f"{joint}.force_{a}" in names for a in "xyz")
    assert all(f"pelvis.pose_driver.{k}_{a}" in names for k in ("force", "moment") for a in "xyz")


def test_muscle_moments_balance_the_joint_torques_without_muscles(run):
    """Σ r_m F_m cos α_m about knee and ankle = the muscle-less driver torque, within ε."""
    from pipeline.multibody.inverse_dynamics import inverse_dynamics

    study = load_study(LIMB / "walk_nonphysiological.toml")
    setup = inverse.build(study)
    from pipeline.multibody.kinematics import solve_kinematics

    kin = solve_kinematics(setup.cs, setup.motion)
    torques = inverse_dynamics(setup.cs, kin, setup.loads).joint_torques
    m = table(run / "muscles.csv")
    names = setup.muscle_set.names
    cos = np.cos([p.pennation for p in setup.muscle_set.parameters])
    force = np.column_stack([m[f"{n}.force"] for n in names]) * cos
    for joint in ("knee_angle_r", "ankle_angle_r"):
        arms = setup.paths.moment_arms(kin.q, joint)
        assert np.einsum("fm,fm->f", arms, force) == pytest.approx(torques[joint], abs=2e-3)


def test_non_physiological_force_is_activation_times_f0(run):
    study = load_study(LIMB / "walk_nonphysiological.toml")
    m = table(run / "muscles.csv")
    for p in inverse.build(study).muscle_set.parameters:
        assert m[f"{p.name}.force"] == pytest.approx(m[f"{p.name}.activation"] * p.F0, rel=1e-9, abs=1e-9)
        assert np.all(m[f"{p.name}.f_pe"] == 0)
