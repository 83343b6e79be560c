"""Via-point paths on OpenSim's arm26 against OpenSim 4.6 (wrapping off), and what wrapping adds."""

import numpy as np
import pytest

from pipeline.io.tables import read_table
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from tests.conftest import OPENSIM_EXPECTED, ROBOTS

MUSCLES = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]


@pytest.fixture(scope="module")
def arm26():
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(ROBOTS / "arm26" / "muscles.toml"))
    ref = read_table(OPENSIM_EXPECTED / "arm26_paths_nowrap.csv")
    q = np.stack([model.q_from_joint_angles({"r_shoulder_elev": s, "r_elbow_flex": e})
                  for s, e in zip(ref["r_shoulder_elev_rad"], ref["r_elbow_flex_rad"])])
    kin = paths.kinematics(q)
    arms = paths.moment_arms(q, "r_elbow_flex", kin)
    return paths, ref, kin, arms


def test_path_lengths_match_opensim_without_wrapping(arm26):
    paths, ref, kin, _ = arm26
    for m, name in enumerate(paths.names):
        assert np.max(np.abs(kin.length[:, m] - ref[f"{name}_length"])) < 1e-6, name


def test_elbow_moment_arms_match_opensim_without_wrapping(arm26):
    paths, ref, _, arms = arm26
    for m, name in enumerate(paths.names):
        assert np.max(np.abs(arms[:, m] - ref[f"{name}_moment_arm_r_elbow_flex"])) < 1e-6, name


def test_wrapping_changes_the_triceps_and_brachialis_paths(arm26):
    """What OpenSim's wrap objects add, which via points alone cannot give (docs/muscle_paths.md)."""
    paths, _, kin, arms = arm26
    wrap = read_table(OPENSIM_EXPECTED / "arm26_paths.csv")
    for m, name in enumerate(paths.names):
        dl = np.max(np.abs(kin.length[:, m] - wrap[f"{name}_length"]))
        dr = np.max(np.abs(arms[:, m] - wrap[f"{name}_moment_arm_r_elbow_flex"]))
        if name in ("TRIlong", "TRIlat", "TRImed", "BRA"):
            assert dl > 1e-3 and dr > 1e-3, name
        if name == "BICshort":
            assert dl < 1e-6 and dr < 1e-6
