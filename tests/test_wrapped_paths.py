"""Muscle paths with wrapping surfaces on arm26 (pipeline.musculoskeletal.paths with wraps): derivatives,
power, continuity, and the path over arm26's TRI cylinder against OpenSim 4.6."""

import tomllib

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.io.tables import read_table
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.muscle_set import load_muscle_set, muscle_set_from_dict
from pipeline.musculoskeletal.paths import MusclePaths
from tests.conftest import OPENSIM_EXPECTED, ROBOTS

TRI = {"name": "TRI", "kind": "cylinder", "link": "r_humerus", "xyz": [0.0028, -0.2919, -0.0069],
       "rotation": [-0.14015, -0.00628319, 0.154985], "radius": 0.016, "length": 0.05}
"""arm26's WrapCylinder TRI (arm26.osim), on the humerus at the elbow."""

BALL = {"name": "ball", "kind": "sphere", "link": "r_humerus", "xyz": [0.0028, -0.2919, -0.0069],
        "rotation": [0.0, 0.0, 0.0], "radius": 0.018}
"""A sphere in TRI's place (no counterpart in arm26)."""

WRAPPED = ("TRIlong", "TRIlat", "TRImed", "BRA")


@pytest.fixture(scope="module")
def model():
    return load_model(ROBOTS / "arm26" / "arm26.urdf")


def arm26_set(surface, muscles=WRAPPED):
    """arm26's muscle set with ``surface`` added and wrapped by ``muscles``."""
    data = tomllib.loads((ROBOTS / "arm26" / "muscles.toml").read_text())
    data["surface"] = [surface]
    for m in data["muscle"]:
        if m["name"] in muscles:
            m["wraps"] = [{"surface": surface["name"]}]
    return muscle_set_from_dict(data, "arm26_wrapped.toml")


def elbow_sweep(model, degrees, shoulder=0.0):
    e = np.radians(degrees)
    return model.q_from_joint_angles({"r_shoulder_elev": np.full_like(e, shoulder), "r_elbow_flex": e})


@pytest.mark.parametrize("surface", [TRI, BALL], ids=["cylinder", "sphere"])
def test_moment_arms_equal_minus_the_length_derivative(model, surface):
    """r = −∂L/∂θ by central differences in the elbow angle (exact kinematics), 0–130°, wraps on and off."""
    paths = MusclePaths(model, arm26_set(surface))
    degrees = np.arange(0.5, 130.0, 1.0)
    h = 1e-4
    arms = paths.moment_arms(elbow_sweep(model, degrees), "r_elbow_flex")
    plus = paths.kinematics(elbow_sweep(model, degrees + np.degrees(h))).length
    minus = paths.kinematics(elbow_sweep(model, degrees - np.degrees(h))).length
    assert np.max(np.abs(arms + (plus - minus) / (2 * h))) < 1e-8


def test_power_of_the_generalised_force_is_minus_tension_times_lengthening_rate(model):
    """P = Qᵀ q̇ with Q = −(∂L/∂q)ᵀ F equals −F dL/dt, dL/dt by central differences in time along a motion
    of both joints (the tangent points moving on the cylinder)."""
    assert_power_identity(model, MusclePaths(model, arm26_set(TRI)))


def assert_power_identity(model, paths):
    """P = Qᵀ q̇ = −F dL/dt to 1e-6 F_max, and the paths' rate = dL/dt to 1e-8 m/s (central differences in time),
    along a motion of both of arm26's joints."""
    t = np.linspace(0.0, 1.0, 201)
    angles = {"r_shoulder_elev": 0.3 * np.sin(2 * t), "r_elbow_flex": 0.2 + 2.0 * t}
    rates = {"r_shoulder_elev": 0.6 * np.cos(2 * t), "r_elbow_flex": 2.0 + 0 * t}
    q = model.q_from_joint_angles(angles)
    qd = sum(model.joint_tangent(q, j) * rates[j][:, None] for j in rates)
    kin = paths.kinematics(q, qd)
    F = np.linspace(10.0, 500.0, paths.n_muscles)
    power = np.einsum("fmq,m,fq->fm", -kin.gradient, F, qd)
    dt = 1e-6
    later = paths.kinematics(model.q_from_joint_angles({j: a + dt * rates[j] for j, a in angles.items()})).length
    earlier = paths.kinematics(model.q_from_joint_angles({j: a - dt * rates[j] for j, a in angles.items()})).length
    rate_fd = (later - earlier) / (2 * dt)
    assert np.max(np.abs(power + F * rate_fd)) < 1e-6 * F.max()
    assert np.max(np.abs(kin.rate - rate_fd)) < 1e-8


def contact_sweeps(model, surface):
    """For each wrapped muscle, the elbow angles [deg] where its path starts or stops touching the surface
    (found on a 0.01° grid: where the wrapped length first exceeds the straight one), and a sweep ±0.5°
    around each in steps of 0.0001°: (muscle, angle, moment arms along it, lengths along it)."""
    wrapped, straight = MusclePaths(model, arm26_set(surface)), MusclePaths(model, arm26_set(surface, ()))
    grid = np.arange(0.0, 130.0, 0.01)
    q = elbow_sweep(model, grid)
    touching = wrapped.kinematics(q).length - straight.kinematics(q).length > 1e-12
    out = []
    for m, name in enumerate(wrapped.names):
        for c in np.flatnonzero(np.diff(touching[:, m].astype(int))):
            fine = elbow_sweep(model, grid[c] + np.arange(-0.5, 0.5, 1e-4))
            kin = wrapped.kinematics(fine)
            out.append((name, grid[c], wrapped.moment_arms(fine, "r_elbow_flex", kin)[:, m], kin.length[:, m]))
    return out


@pytest.mark.parametrize("surface", [TRI, BALL], ids=["cylinder", "sphere"])
def test_no_jump_where_the_paths_start_touching(model, surface):
    """Through each angle where a path starts or stops touching the surface, no step of 1e-4° changes the
    length by more than |r| · step, nor the moment arm by more than 3× the largest change per step half a
    degree away on either side: the length is C¹, only its curvature changes at contact (a jump there would
    be of the order of the wrap's effect, millimetres)."""
    sweeps = contact_sweeps(model, surface)
    assert {name for name, *_ in sweeps} == set(WRAPPED)
    step = np.radians(1e-4)
    for name, angle, arms, lengths in sweeps:
        assert np.abs(np.diff(lengths)).max() <= np.abs(arms).max() * step * 1.001, (name, angle)
        darm = np.abs(np.diff(arms))
        assert darm.max() < 3 * max(darm[:100].max(), darm[-100:].max()), (name, angle)


def test_wrapped_lengths_and_moment_arms_match_opensim(model):
    """arm26 with its TRI cylinder against OpenSim 4.6 (elbow 0–130°): lengths within 0.1 mm and moment arms
    within 0.5 mm for the muscles wrapping over it; BIClong (over an ellipsoid) and BICshort left out."""
    paths = MusclePaths(model, arm26_set(TRI))
    ref = read_table(OPENSIM_EXPECTED / "arm26_paths.csv")
    q = elbow_sweep(model, np.asarray(ref["r_elbow_flex_deg"], float))
    kin = paths.kinematics(q)
    arms = paths.moment_arms(q, "r_elbow_flex", kin)
    for m, name in enumerate(paths.names):
        if name in WRAPPED:
            assert np.max(np.abs(kin.length[:, m] - ref[f"{name}_length"])) < 1e-4, name
            assert np.max(np.abs(arms[:, m] - ref[f"{name}_moment_arm_r_elbow_flex"])) < 5e-4, name


def test_wrap_over_an_undeclared_surface_is_refused():
    data = tomllib.loads((ROBOTS / "arm26" / "muscles.toml").read_text())
    data["muscle"][0]["wraps"] = [{"surface": "TRI"}]
    with pytest.raises(InputError, match="surface 'TRI' is not declared"):
        muscle_set_from_dict(data, "arm26_wrapped.toml")


def test_surface_on_an_unknown_link_is_refused(model):
    with pytest.raises(InputError, match="link 'humerus' is not in arm26.urdf"):
        MusclePaths(model, arm26_set(dict(TRI, link="humerus")))


def test_a_wrapped_path_does_not_depend_on_the_frames_computed_with_it(model):
    """arm26 imported with its four wrap objects: TRIlong's three wraps settle frame by frame, so a frame's
    length is the same alone and in a batch (at shoulder 140°, elbow 10° it was 1.1 mm off beside a frame
    at 50°, 0° whose wraps apply to other segments)."""
    paths = MusclePaths(model, load_muscle_set(ROBOTS / "arm26" / "muscles_wrapped.toml"))
    shoulder, elbow = np.meshgrid(np.radians(np.linspace(-80, 180, 14)), np.radians(np.linspace(0, 130, 8)),
                                  indexing="ij")
    q = model.q_from_joint_angles({"r_shoulder_elev": np.r_[np.radians(140.4348), shoulder.ravel()],
                                   "r_elbow_flex": np.r_[np.radians(10.0), elbow.ravel()]})
    batch = paths.kinematics(q)
    alone = [paths.kinematics(q[i:i + 1]) for i in range(len(q))]
    np.testing.assert_allclose(batch.length, np.concatenate([k.length for k in alone]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch.gradient, np.concatenate([k.gradient for k in alone]), rtol=0, atol=1e-10)
