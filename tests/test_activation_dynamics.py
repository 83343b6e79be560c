"""Activation dynamics inside static optimisation (Modified Static Optimization, thesis §5.2, Eq. 5.1):
the per-frame bounds against a fine-step integration of Eq. 2.1 and of Thelen2003's model, the exact
Thelen2003 step and its inverse, and the bounded inverse dynamics with its excitations."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from muscles import activation as raasch
from muscles import thelen2003 as th
from pipeline.analyses.muscle_inverse_dynamics import MuscleIDOptions, muscle_inverse_dynamics
from pipeline.io.tables import read_table
from pipeline.multibody.constraints import AngleDriver, ConstraintSet
from pipeline.multibody.kinematics import DriverMotion, solve_kinematics
from pipeline.multibody.loads import Loads, PointLoad
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.activation_dynamics import ActivationDynamics, muscle_set_dynamics
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from tests.conftest import ROBOTS

TR, TF = 0.015, 0.05                 # Eq. 2.1's time constants [s]
TA, TD, FLOOR = 0.015, 0.05, 0.01    # Thelen2003Muscle's defaults
finite = dict(allow_nan=False, allow_infinity=False)
EXCITATIONS = np.linspace(0.0, 1.0, 11)
PREVIOUS = np.array([0.0, 0.01, 0.2, 0.5, 0.8, 1.0])
STEPS = (1 / 60, 0.01, 0.05)


def fine(rate, a0, h):
    """The state after h seconds of da/dt = rate(a), by an adaptive integration at rtol 1e-11."""
    sol = solve_ivp(lambda _, y: rate(y), (0.0, h), [a0], method="DOP853", rtol=1e-11, atol=1e-13)
    return float(sol.y[0, -1])


@pytest.mark.parametrize("h", STEPS)
def test_thesis_bounds_hold_every_constant_excitation_and_are_reached_at_0_and_1(h):
    for a0 in PREVIOUS:
        lo, hi = raasch.activation_bounds(a0, h, TR, TF)
        reached = [fine(lambda a, u=u: raasch.activation_derivative(a, u, TR, TF), a0, h) for u in EXCITATIONS]
        assert np.all(np.array(reached) >= lo - 1e-10) and np.all(np.array(reached) <= hi + 1e-10)
        assert reached[0] == pytest.approx(lo, abs=1e-10)
        assert reached[-1] == pytest.approx(hi, abs=1e-10)


@pytest.mark.parametrize("h", STEPS)
def test_thelen2003_bounds_hold_every_constant_excitation_and_are_reached_at_0_and_1(h):
    # the model's activation is its state clamped to [FLOOR, 1] (OpenSim's clamp)
    for a0 in PREVIOUS[PREVIOUS >= FLOOR]:
        lo, hi = th.activation_bounds(a0, h, TA, TD, FLOOR)
        reached = np.clip([fine(lambda a, u=u: th.activation_derivative(a, u, TA, TD, FLOOR), a0, h)
                           for u in EXCITATIONS], FLOOR, 1.0)
        assert np.all(reached >= lo - 1e-10) and np.all(reached <= hi + 1e-10)
        assert reached[0] == pytest.approx(lo, abs=1e-10)
        assert reached[-1] == pytest.approx(hi, abs=1e-10)


@settings(max_examples=150, deadline=None)
@given(st.floats(FLOOR, 1.0, **finite), st.floats(-0.5, 1.5, **finite), st.floats(1e-4, 0.2, **finite))
def test_thelen2003_step_is_the_exact_solution_of_its_activation_derivative(a0, u, h):
    exact = th.activation_step(a0, u, h, TA, TD, FLOOR)
    ode = np.clip(fine(lambda a: th.activation_derivative(a, u, TA, TD, FLOOR), a0, h), FLOOR, 1.0)
    assert exact == pytest.approx(ode, abs=1e-9)


def test_thelen2003_step_holds_the_activation_when_the_excitation_equals_it():
    a = np.array([0.01, 0.3, 1.0])
    np.testing.assert_allclose(th.activation_step(a, a, 0.05, TA, TD, FLOOR), a, rtol=0, atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 1.0, **finite), min_size=3, max_size=12), st.floats(0.05, 1.0, **finite))
def test_thelen2003_excitation_from_activation_inverts_the_step(us, a0):
    t = np.arange(len(us)) / 60.0
    a = [a0]
    for u in us[:-1]:
        a.append(float(th.activation_step(a[-1], u, 1 / 60, TA, TD, FLOOR)))
    a = np.array(a)
    back = th.excitation_from_activation(t, a, TA, TD, FLOOR)
    # the activation each recovered excitation reaches is the one given (a step that ends at the floor is made by
    # every excitation low enough, so the excitations themselves are compared only where the floor is not hit)
    np.testing.assert_allclose(th.activation_step(a[:-1], back, 1 / 60, TA, TD, FLOOR), a[1:], atol=1e-12)
    off_floor = a[1:] > FLOOR + 1e-9
    np.testing.assert_allclose(back[off_floor], np.array(us[:-1])[off_floor], atol=1e-8)


def test_activation_dynamics_of_a_thesis_set_take_the_studys_time_constants():
    ms = load_muscle_set(ROBOTS / "upper_limb" / "muscles.toml")
    dyn = muscle_set_dynamics(ms, 0.02, 0.06)
    lo, hi = dyn.bounds(np.full(len(ms), 0.4), 0.01)
    ref = raasch.activation_bounds(0.4, 0.01, 0.02, 0.06)
    np.testing.assert_allclose(lo, ref[0], rtol=1e-15)
    np.testing.assert_allclose(hi, ref[1], rtol=1e-15)


def test_activation_dynamics_of_a_thelen2003_set_are_each_muscles_own():
    ms = load_muscle_set(ROBOTS / "arm26" / "muscles.toml")
    dyn = muscle_set_dynamics(ms)
    arrays = ms.thelen2003_arrays()
    assert dyn.model == "thelen2003"
    np.testing.assert_array_equal(dyn.tau_rise, arrays.activation_time_constant)
    np.testing.assert_array_equal(dyn.minimum_activation, arrays.minimum_activation)
    with pytest.raises(ValueError, match="own activation time constants"):
        muscle_set_dynamics(ms, 0.02, None)


def test_excitations_carry_each_frame_to_the_next_and_the_last_repeats():
    dyn = ActivationDynamics("thesis", np.full(2, TR), np.full(2, TF), np.zeros(2))
    t = np.linspace(0.0, 0.1, 7)
    a = np.column_stack([0.3 + 0.2 * np.sin(30 * t), 0.5 - 0.3 * t])
    u = dyn.excitations(t, a)
    assert u.shape == a.shape
    np.testing.assert_allclose(raasch.activation_step(a[:-1], u[:-1], np.diff(t)[:, None], TR, TF), a[1:],
                               atol=1e-12)
    np.testing.assert_array_equal(u[-1], u[-2])


UPPER = ROBOTS / "upper_limb"
LOAD = PointLoad("forearm", (0.0, 0.0, -0.118521), np.array([0.0, 0.0, -50.0]))


@pytest.fixture(scope="module")
def fast_curl():
    """The upper limb holding 50 N through a fast curl (1 rad in 0.25 s, then back), at 100 Hz."""
    model = load_model(UPPER / "upper_limb.urdf")
    cs = ConstraintSet(model, [AngleDriver("elbow")])
    t = np.arange(0.0, 0.5, 0.01)
    w = 2 * np.pi / 0.5
    th_ = (1.0 + 0.5 * (1 - np.cos(w * t)), 0.5 * w * np.sin(w * t), 0.5 * w * w * np.cos(w * t))
    kin = solve_kinematics(cs, DriverMotion(t, angles={"elbow": th_}))
    paths = MusclePaths(model, load_muscle_set(UPPER / "muscles.toml"))
    dyn = muscle_set_dynamics(paths.muscle_set)
    runs = {}
    for bounded in (False, True):
        opts = MuscleIDOptions(bounded=("elbow",), rate_bounds=bounded)
        runs[bounded] = muscle_inverse_dynamics(cs, kin, Loads(point_loads=(LOAD,)), paths, opts)
    return kin.time, dyn, runs


def test_mso_activations_stay_within_what_activation_dynamics_reach_from_the_previous_frame(fast_curl):
    t, dyn, runs = fast_curl
    res = runs[True]
    assert res.n_solved == len(t)
    a = res.activation
    lo, hi = dyn.bounds(a[:-1], 0.01)
    assert np.all(a[1:] >= lo - 1e-7) and np.all(a[1:] <= hi + 1e-7)
    np.testing.assert_allclose(res.a_lower[1:], np.clip(lo, 0.0, 1.0), rtol=0, atol=1e-7)
    np.testing.assert_allclose(res.a_upper[1:], np.clip(hi, 0.0, 1.0), rtol=0, atol=1e-7)
    np.testing.assert_array_equal(res.a_lower[0], 0.0)     # the first frame is free


def test_mso_excitations_are_physiological_and_reproduce_the_activations(fast_curl):
    t, dyn, runs = fast_curl
    res = runs[True]
    u = res.excitation
    assert np.all(u >= -1e-6) and np.all(u <= 1 + 1e-6)
    a = raasch.integrate_activation(t, np.clip(u, 0, 1), np.clip(res.activation[0], 0, 1), TR, TF)
    np.testing.assert_allclose(a, res.activation, atol=1e-5)


def test_plain_so_activations_of_the_fast_curl_need_unphysiological_excitations(fast_curl):
    # the check that the MSO test above can fail: without the bounds the same motion asks for u outside [0, 1]
    _, _, runs = fast_curl
    # (the elbow flexors must relax faster than u = 0 allows as the curl turns back)
    u = runs[False].excitation
    assert np.nanmin(u) < -0.02
    assert np.max(np.abs(runs[False].activation - runs[True].activation)) > 1e-3


def test_an_inverse_study_with_activation_dynamics_writes_bounded_activations_and_their_excitations(workspace):
    study = workspace.robot("upper_limb") / "hold_150N.toml"
    workspace.edit(study, "end = 100.0", "end = 0.5")
    workspace.edit(study, "[optimization]\n", "[optimization]\nactivation_dynamics = true\ntau_rise = 0.02\n")
    result = workspace.run("run", study, "--out", workspace.root / "out")
    assert result.code == 0, result.err
    table = read_table(workspace.root / "out" / "muscles.csv")
    names = load_muscle_set(UPPER / "muscles.toml").names
    t = table["time"]
    a = np.column_stack([table[f"{m}.activation"] for m in names])
    u = np.column_stack([table[f"{m}.excitation"] for m in names])
    assert table.units["BIClong.excitation"] == "-"
    np.testing.assert_allclose(raasch.activation_step(a[:-1], u[:-1], np.diff(t)[:, None], 0.02, TF), a[1:],
                               atol=1e-6)                    # the CSV's rounding
    lo, hi = raasch.activation_bounds(np.clip(a[:-1], 0, 1), np.diff(t)[:, None], 0.02, TF)
    assert np.all(a[1:] >= lo - 1e-6) and np.all(a[1:] <= hi + 1e-6)
    summary = json.loads((workspace.root / "out" / "summary.json").read_text())
    assert summary["activation_dynamics"] is True and summary["infeasible_frames"] == 0


ARM26_ELBOW_AT_90 = """analysis = "inverse"
urdf = "arm26.urdf"
muscles = "muscles.toml"
[time]
start = 0.0
end = 0.1
step = 0.01
[drivers.r_shoulder_elev]
angle_deg = 0.0
[drivers.r_elbow_flex]
angle_deg = 90.0
bounded = true
"""
"""An arm26 inverse study of 0.1 s holding the shoulder at 0° and the elbow at 90° (the tables below complete it)."""

ARM26_CURL = ARM26_ELBOW_AT_90 + """[[load]]
link = "r_ulna_radius_hand"
xyz = [0.0, -0.25, 0.0]
force = [0.0, -40.0, 0.0]
[optimization]
activation_dynamics = true
initial_activation = 0.01
"""


def test_an_mso_study_of_a_thelen2003_set_bounds_each_muscle_with_its_own_time_constants(workspace):
    # arm26 holding 40 N, every muscle at its floor 10 ms before the first frame: each frame's activations are
    # reachable with u in [0, 1] through Thelen2003's model, and its excitations reproduce them through that model
    folder = workspace.robot("arm26")
    (folder / "curl.toml").write_text(ARM26_CURL)
    result = workspace.run("run", folder / "curl.toml", "--out", workspace.root / "out")
    assert result.code == 0, result.err
    ms = load_muscle_set(folder / "muscles.toml")
    arrays = ms.thelen2003_arrays()
    table = read_table(workspace.root / "out" / "muscles.csv")
    a = np.column_stack([table[f"{m}.activation"] for m in ms.names])
    u = np.column_stack([table[f"{m}.excitation"] for m in ms.names])
    floor = arrays.minimum_activation
    args = (arrays.activation_time_constant, arrays.deactivation_time_constant, floor)
    a_prev = np.vstack([np.full(len(ms), 0.01), a[:-1]])
    lo, hi = th.activation_bounds(np.maximum(a_prev, floor), 0.01, *args)
    assert np.all(a >= lo - 1e-6) and np.all(a <= hi + 1e-6)
    assert np.max(a[0]) > 0.1 and np.all(hi[0] < 1.0)           # the flexors rise from the floor within the bound
    summary = json.loads((workspace.root / "out" / "summary.json").read_text())
    assert summary["activation_dynamics"] is True and summary["activation_time_constants_s"] is None
    assert np.all(u >= -1e-6) and np.all(u <= 1 + 1e-6)
    np.testing.assert_allclose(th.activation_step(np.maximum(a[:-1], floor), u[:-1], 0.01, *args),
                               np.maximum(a[1:], floor), atol=1e-6)
