"""Muscle paths over a torus on arm26 (pipeline.musculoskeletal.paths with a torus wrap): the moment arms against
−∂L/∂θ, the power identity and continuity where the paths start touching. The torus is a test surface: its tube
passes through the place of arm26's TRI cylinder, along the elbow's axis there, its hole on the posterior side,
so that the triceps pass through the hole and the cylinder OpenSim places on it turns as the elbow flexes."""

import tomllib

import numpy as np
import pytest

from pipeline.io.muscle_set_toml import muscle_set_toml
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.muscle_set import load_muscle_set, muscle_set_from_dict
from pipeline.musculoskeletal.paths import MusclePaths
from tests.conftest import ROBOTS
from tests.test_wrapped_paths import arm26_set, assert_power_identity, elbow_sweep

OUTER, INNER = 0.03, 0.016
TORUS = {"name": "TOR", "kind": "torus", "link": "r_humerus", "xyz": [0.0028 - OUTER, -0.2919, -0.0069],
         "rotation": [-np.pi / 2, 0.0, 0.0], "inner_radius": INNER, "outer_radius": OUTER}
"""[m, rad] The torus: its axis along the humerus's y, its tube's centre circle through TRI's centre."""

WRAPPED = ("TRIlong", "TRIlat", "TRImed")
"""The muscles that pass through the torus's hole (BRA passes in front of the elbow: OpenSim's torus would force it
through the hole from the far side, a path no model means)."""


@pytest.fixture(scope="module")
def model():
    return load_model(ROBOTS / "arm26" / "arm26.urdf")


def test_moment_arms_equal_minus_the_length_derivative(model):
    """r = −∂L/∂θ by central differences in the elbow angle, 0–130°, the wraps on (the triceps above ~66°) and off:
    the cylinder's turning with the path is in the gradient."""
    paths = MusclePaths(model, arm26_set(TORUS, WRAPPED))
    straight = MusclePaths(model, arm26_set(TORUS, ()))
    degrees = np.arange(0.5, 130.0, 1.0)
    q = elbow_sweep(model, degrees)
    touching = paths.kinematics(q).length - straight.kinematics(q).length > 1e-9
    assert all(10 < touching[:, m].sum() < len(degrees) for m, name in enumerate(paths.names) if name in WRAPPED)
    h = 1e-4
    arms = paths.moment_arms(q, "r_elbow_flex")
    plus = paths.kinematics(elbow_sweep(model, degrees + np.degrees(h))).length
    minus = paths.kinematics(elbow_sweep(model, degrees - np.degrees(h))).length
    assert np.max(np.abs(arms + (plus - minus) / (2 * h))) < 1e-8


def test_power_of_the_generalised_force_is_minus_tension_times_lengthening_rate(model):
    """P = Qᵀ q̇ with Q = −(∂L/∂q)ᵀ F equals −F dL/dt (central differences in time) along a motion of both joints,
    the shoulder turning the humerus and the torus with it."""
    assert_power_identity(model, MusclePaths(model, arm26_set(TORUS, WRAPPED)))


def test_no_jump_where_the_paths_start_touching(model):
    """Through each elbow angle where a path starts or stops touching the torus (0.01° grid), in steps of 1e-4°
    over ±0.5°: no length step above |r| · step, no moment-arm step above 3× the largest half a degree away."""
    wrapped, straight = MusclePaths(model, arm26_set(TORUS, WRAPPED)), MusclePaths(model, arm26_set(TORUS, ()))
    grid = np.arange(0.0, 130.0, 0.01)
    q = elbow_sweep(model, grid)
    touching = wrapped.kinematics(q).length - straight.kinematics(q).length > 1e-12
    step, seen = np.radians(1e-4), set()
    largest = 0.0
    for m, name in enumerate(wrapped.names):
        for c in np.flatnonzero(np.diff(touching[:, m].astype(int))):
            fine = elbow_sweep(model, grid[c] + np.arange(-0.5, 0.5, 1e-4))
            kin = wrapped.kinematics(fine)
            arms, lengths = wrapped.moment_arms(fine, "r_elbow_flex", kin)[:, m], kin.length[:, m]
            assert np.abs(np.diff(lengths)).max() <= np.abs(arms).max() * step * 1.001, (name, grid[c])
            darm = np.abs(np.diff(arms))
            assert darm.max() < 3 * max(darm[:100].max(), darm[-100:].max()), (name, grid[c])
            largest = max(largest, np.abs(np.diff(lengths)).max())
            seen.add(name)
    print("torus on arm26: largest length step through contact", largest, "m")
    assert seen == set(WRAPPED)


def test_torus_round_trips_through_the_muscle_set_file(tmp_path):
    muscle_set = arm26_set(TORUS, WRAPPED)
    path = tmp_path / "muscles.toml"
    path.write_text(muscle_set_toml(muscle_set))
    back = load_muscle_set(path)
    assert back.surfaces == muscle_set.surfaces


def test_torus_surface_reads_its_radii():
    s = arm26_set(TORUS, WRAPPED).surfaces[0]
    assert (s.kind, s.inner_radius, s.outer_radius, s.quadrant) == ("torus", INNER, OUTER, "all")


def test_moment_arms_with_the_torus_settled_beside_a_cylinder(model):
    """TRIlong over the torus and arm26's TRIlongglen cylinder (the two wraps settled together), shoulder 0–150°
    and elbow 0–130° in 5° steps: both moment arms equal −∂L/∂θ by central differences, where both wraps are in
    use (273 of the 837 poses) and elsewhere."""
    wrapped = tomllib.loads((ROBOTS / "arm26" / "muscles_wrapped.toml").read_text())
    data = tomllib.loads((ROBOTS / "arm26" / "muscles.toml").read_text())
    data["surface"] = [TORUS, next(s for s in wrapped["surface"] if s["name"] == "TRIlongglen")]
    data["muscle"] = [m | {"wraps": [{"surface": "TOR"}, {"surface": "TRIlongglen"}]} for m in data["muscle"]
                      if m["name"] == "TRIlong"]
    paths = MusclePaths(model, muscle_set_from_dict(data, "torus_and_cylinder.toml"))
    grid = np.radians([(s, e) for s in range(0, 151, 5) for e in range(0, 131, 5)])

    def at(angles):
        return model.q_from_joint_angles({"r_shoulder_elev": angles[:, 0], "r_elbow_flex": angles[:, 1]})

    kin = paths.kinematics(at(grid))
    assert sum(len(a) == 2 for a in kin.arcs[0]) > 200
    h = 1e-6
    for k, joint in enumerate(("r_shoulder_elev", "r_elbow_flex")):
        step = h * np.eye(2)[k]
        derivative = (paths.kinematics(at(grid + step)).length - paths.kinematics(at(grid - step)).length) / (2 * h)
        assert np.max(np.abs(paths.moment_arms(at(grid), joint, kin) + derivative)) < 1e-8, joint
