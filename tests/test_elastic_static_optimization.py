"""Static optimisation with Thelen2003's elastic tendons (``tendon = "elastic"``;
pipeline/analyses/elastic_tendon_frames.py): each frame's QP and its fibers' equilibrium iterated to a fixed point.

- the fiber equation: muscles.elastic_tendon.stepped_equilibrium is a backward-Euler step of the forward model's
  fiber velocity;
- at the solution every fiber is in equilibrium with its tendon, and the joint moments are inverse dynamics';
- the closed-form limit: a stiff tendon gives the rigid-tendon activations, the difference in proportion to ε0;
- identification: the activations of an elastic forward run (one muscle, so the QP has one answer) are recovered to
  first order in the frame step, where rigid tendons are off by ten times more;
- the round trip: the excitations solved drive the elastic forward model along the measured motion;
- a frame that does not settle is a solver failure, and so is a strict-mode frame the muscles cannot hold at an
  iterate's fibers; reserves mode settles with the least reserve.
"""

from __future__ import annotations

import dataclasses
import textwrap

import numpy as np
import pytest

import pipeline.analyses.elastic_tendon_frames as frames
from muscles import elastic_tendon
from muscles.thelen2003 import force_velocity
from pipeline.io.muscle_set_toml import muscle_set_toml
from pipeline.io.results_folder import output_folder
from pipeline.io.tables import Table, read_table, write_csv
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.studies import forward, inverse, run_study
from pipeline.studies.study_file import load_study
from tests.conftest import ROBOTS

ARM = ROBOTS / "arm26"
GRAVITY = "[0.0, -9.8066, 0.0]"
"""arm26.osim's gravity [m/s²] (y up)."""

ROUND_TRIP_AIM_DEG = 0.2
"""The elbow round trip's largest angle error [deg] allowed (measured 0.085)."""


@pytest.fixture(scope="module")
def arm26():
    """The arm26 muscle set (thelen2003, six muscles) and its Thelen2003 arrays."""
    muscle_set = load_muscle_set(ARM / "muscles.toml")
    return muscle_set, muscle_set.thelen2003_arrays()


def with_tendon_strain(muscle_set, strain: float):
    """``muscle_set`` with every tendon's FmaxTendonStrain ε0 set to ``strain`` [-]."""
    return dataclasses.replace(muscle_set, muscles=tuple(
        dataclasses.replace(m, thelen2003=dataclasses.replace(m.thelen2003, FmaxTendonStrain=strain))
        for m in muscle_set.muscles))


def study_file(folder, name: str, text: str):
    """A study file ``name`` in ``folder`` (paths in ``text`` absolute or relative to ``folder``)."""
    path = folder / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def elastic_study(folder, name: str, analysis: str, urdf, muscles, tables: str):
    """:func:`study_file` of an arm26 ``analysis`` study with elastic tendons: its limb, muscles, gravity and
    ``tables``."""
    head = f'analysis = "{analysis}"\nurdf = "{urdf}"\nmuscles = "{muscles}"\ngravity = {GRAVITY}\ntendon = "elastic"\n'
    return study_file(folder, name, head + textwrap.dedent(tables))


# --------------------------------------------------------------------------- the fiber equation

@pytest.mark.parametrize("step", [1e-3, 1e-2])
def test_a_stepped_equilibrium_is_a_backward_euler_step_of_the_fiber_velocity(arm26, step):
    _, th = arm26
    rest = th.L0 * np.cos(th.pennation) + th.tendon_length
    for a in (0.01, 0.3, 1.0):
        previous = elastic_tendon.static_equilibrium(th, rest * 1.01, a).fiber_length
        for stretch in (-0.2 * step, 0.0, 0.2 * step):      # the MTU shortens, stays, lengthens at 0.2 m/s [m]
            L = elastic_tendon.stepped_equilibrium(th, rest * 1.01 + stretch, previous, step, a).fiber_length
            v = elastic_tendon.fiber_velocity(th, L, rest * 1.01 + stretch, a)
            assert np.max(np.abs((L - previous) / step - v)) < 1e-9       # [m/s]


def test_a_stepped_equilibrium_balances_the_tendon_to_1e_9_newtons(arm26):
    _, th = arm26
    rest = th.L0 * np.cos(th.pennation) + th.tendon_length
    previous = elastic_tendon.static_equilibrium(th, rest, 0.2).fiber_length
    for a in (0.01, 0.2, 1.0):
        ml = rest + 0.003
        L = elastic_tendon.stepped_equilibrium(th, ml, previous, 0.01, a).fiber_length
        fv = force_velocity((L - previous) / 0.01 / th.Ldot0, a, th.Af, th.Flen, th.fv_linear_extrap_threshold)
        assert np.max(np.abs(elastic_tendon.equilibrium_residual(th, L, ml, a, fv))) < 1e-9


def test_the_newton_root_from_a_nearby_guess_is_the_bracketed_root(arm26):
    _, th = arm26
    rest = th.L0 * np.cos(th.pennation) + th.tendon_length
    previous = elastic_tendon.static_equilibrium(th, rest, 0.2).fiber_length
    for a in (0.01, 0.2, 1.0):
        ml = rest + 0.002
        bracketed = elastic_tendon.stepped_equilibrium(th, ml, previous, 0.01, a).fiber_length
        newton = frames._newton_fibers(th, ml, previous, 0.01, np.full(6, a), previous)
        assert np.max(np.abs(newton - bracketed)) < 1e-12       # [m]


# --------------------------------------------------------------------------- arm26 on forward_elastic.toml's motion

@pytest.fixture(scope="module")
def arm26_runs():
    """so_elastic.toml over its first 0.3 s (Modified Static Optimization): elastic, rigid, and without muscles
    (inverse dynamics)."""
    study = load_study(ARM / "so_elastic.toml")
    study = dataclasses.replace(study, time=dataclasses.replace(study.time, end=0.3))
    plain = dataclasses.replace(study.optimization, activation_dynamics=False, initial_activation=None)
    return {name: inverse.solve(inverse.build(dataclasses.replace(study, **changes))) for name, changes in
            (("elastic", {}), ("rigid", {"tendon": "rigid"}),
             ("none", {"tendon": "rigid", "muscles": None, "optimization": plain}))}


def test_at_the_solution_every_fiber_balances_its_tendon_to_1e_9_newtons(arm26_runs, arm26):
    _, th = arm26
    res = arm26_runs["elastic"].result
    assert res.failure is None
    a = np.clip(res.activation, th.minimum_activation, 1.0)
    fv = force_velocity(res.fibers.velocity / th.Ldot0, a, th.Af, th.Flen, th.fv_linear_extrap_threshold)
    residual = elastic_tendon.equilibrium_residual(th, res.fibers.length, res.fibers.path_length, a, fv)
    assert np.max(np.abs(residual)) < 1e-9


def test_the_fiber_velocities_are_the_forward_models_at_the_solution(arm26_runs):
    res = arm26_runs["elastic"].result
    assert np.max(np.abs(res.tendons.fiber_velocity - res.fibers.velocity)) < 1e-9           # [m/s]
    assert np.max(np.abs(res.tendons.tendon_force - res.force * res.fibers.transmission)) < 1e-9     # [N]


def test_the_joint_moments_are_inverse_dynamics_within_the_activation_tolerance(arm26_runs, arm26):
    muscle_set, th = arm26
    run = arm26_runs["elastic"]
    elastic, reference = inverse.coordinate_forces(run), inverse.coordinate_forces(arm26_runs["none"])
    for joint, arms in zip(run.setup.model.moving_joints, inverse._moment_arm_table(run).values()):
        # an activation change of the tolerance moves the moment by at most Σ |r| F0 times it
        bound = frames.ACTIVATION_TOLERANCE * np.max(np.abs(arms) @ th.F0)
        assert np.max(np.abs(elastic[joint].net - reference[joint].net)) < bound


def test_elastic_activations_differ_from_rigid_ones_where_the_tendons_stretch(arm26_runs):
    elastic, rigid = arm26_runs["elastic"].result, arm26_runs["rigid"].result
    rms = np.sqrt(np.mean((elastic.activation - rigid.activation) ** 2, axis=0))
    assert np.max(rms) > 0.01           # a real difference: TRIlong 0.03 RMS over the whole second
    assert np.max(elastic.tendons.tendon_strain) > 0.005


def test_plain_and_accelerated_iterations_reach_the_same_fixed_point(arm26_runs, monkeypatch):
    monkeypatch.setattr(frames, "ANDERSON_DEPTH", 0)
    run = arm26_runs["elastic"]
    plain = inverse.solve(run.setup, run.kinematics, run.path_kinematics).result
    assert np.max(np.abs(plain.activation - run.result.activation)) < 10 * frames.ACTIVATION_TOLERANCE
    assert np.sum(plain.tendon_iterations) > np.sum(run.result.tendon_iterations)


def test_a_frame_that_does_not_settle_is_a_solver_failure(arm26_runs, monkeypatch):
    monkeypatch.setattr(frames, "TENDON_ITERATIONS", 2)
    run = arm26_runs["elastic"]
    res = inverse.solve(run.setup, run.kinematics, run.path_kinematics).result
    assert res.solver_failed and inverse.run_status(res) == "solver_failure"
    assert "did not settle in 2 iterations" in res.failure.message


# --------------------------------------------------------------------------- holds: the stiff-tendon limit, reserves

def hold(folder, load_N: float, reserves: bool = False):
    """arm26's elbow (shoulder welded) at 90° holding ``load_N`` [N] in the hand for three frames, elastic tendons."""
    return load_study(elastic_study(folder, "hold.toml", "inverse", ARM / "arm26_shoulder_welded.urdf",
                                    ARM / "muscles.toml", f"""
        [time]
        start = 0.0
        end = 0.02
        step = 0.01
        [drivers.r_elbow_flex]
        angle_deg = 90.0
        bounded = true
        [[load]]
        link = "r_ulna_radius_hand"
        xyz = [0.0, -0.30, 0.0]
        force = [0.0, {-load_N}, 0.0]
        [optimization]
        reserves = {str(reserves).lower()}
        """))


def test_a_stiff_tendon_gives_the_rigid_tendon_activations_in_proportion_to_its_strain(tmp_path, arm26):
    muscle_set, _ = arm26
    study = hold(tmp_path, 60.0)
    rigid = inverse.solve(inverse.build(dataclasses.replace(study, tendon="rigid"))).result.activation
    gaps = []
    for strain in (1e-4, 1e-5, 1e-6):       # at rest the fibers do not move: f_V = 1 in both
        stiff = dataclasses.replace(study, muscle_set=with_tendon_strain(muscle_set, strain))
        gaps.append(np.max(np.abs(inverse.solve(inverse.build(stiff)).result.activation - rigid)))
    assert gaps[-1] < 1e-6
    assert np.allclose(np.array(gaps[:-1]) / np.array(gaps[1:]), 10.0, rtol=0.02)     # first order in ε0


def test_a_load_beyond_the_muscles_settles_with_the_least_reserve_in_reserves_mode(tmp_path):
    res = inverse.solve(inverse.build(hold(tmp_path, 600.0, reserves=True))).result
    assert res.failure is None and set(res.status) == {"reserve"}
    assert np.all(res.reserve > 100.0)          # N·m: 118 with elastic tendons, 116 with rigid ones
    assert np.all(res.tendon_iterations <= 3)


def test_a_load_beyond_the_muscles_in_strict_mode_is_a_solver_failure_not_a_result(tmp_path):
    res = inverse.solve(inverse.build(hold(tmp_path, 600.0))).result
    assert res.solver_failed and inverse.run_status(res) == "solver_failure"
    assert "could not hold r_elbow_flex" in res.failure.message and "not decided" in res.failure.message


# --------------------------------------------------------------------------- identification and the round trip

@pytest.fixture(scope="module")
def elbow(tmp_path_factory):
    """arm26's elbow (shoulder welded) moved by BICshort alone with an elastic tendon under a sinusoidal excitation
    for 0.5 s (forward run, output every 1 ms), and the inverse study of that motion: (folder, forward result)."""
    folder = tmp_path_factory.mktemp("elbow")
    t = np.arange(0.0, 0.5 + 1e-9, 0.01)
    write_csv(folder / "excitation.csv", Table({"time": t, "BICshort": 0.12 + 0.06 * np.sin(2 * np.pi * t)},
                                               {"time": "s", "BICshort": "-"}, {"time": "time", "BICshort": "u"}))
    (folder / "bicshort.toml").write_text(muscle_set_toml(load_muscle_set(ARM / "muscles.toml").subset(["BICshort"])),
                                          encoding="utf-8")
    urdf = ARM / "arm26_shoulder_welded.urdf"
    study = load_study(elastic_study(folder, "forward.toml", "forward", urdf, "bicshort.toml", """
        [time]
        start = 0.0
        end = 0.5
        step = 0.001
        [activations]
        file = "excitation.csv"
        kind = "excitation"
        initial = 0.12
        [initial]
        angles_deg = { r_elbow_flex = 90.0 }
        [integrator]
        method = "LSODA"
        rtol = 1e-7
        atol = 1e-9
        """))
    res = forward.solve(study, forward.build(study))
    write_csv(folder / "motion.csv", Table({"time": res.time, "r_elbow_flex": res.angles["r_elbow_flex"]},
                                           {"time": "s", "r_elbow_flex": "rad"}, {"time": "time", "r_elbow_flex": "q"}))
    elastic_study(folder, "inverse.toml", "inverse", urdf, "bicshort.toml", """
        [time]
        start = 0.0
        end = 0.5
        step = 0.01
        [motion]
        file = "motion.csv"
        lowpass_hz = 0.0
        [drivers.r_elbow_flex]
        bounded = true
        [optimization]
        epsilon = 1e-6
        """)
    return folder, res


def elbow_activation_error(elbow, step: float, tendon: str) -> float:
    """RMS [-] of the inverse study's BICshort activations at frame ``step`` [s] less the forward run's."""
    folder, res = elbow
    study = load_study(folder / "inverse.toml")
    study = dataclasses.replace(study, tendon=tendon, time=dataclasses.replace(study.time, step=step))
    solved = inverse.solve(inverse.build(study)).result
    assert solved.failure is None
    return float(np.sqrt(np.mean((solved.activation[:, 0] - np.interp(solved.time, res.time,
                                                                       res.activation[:, 0])) ** 2)))


def test_elastic_so_recovers_an_elastic_forward_runs_activations_to_first_order_in_the_frame_step(elbow):
    coarse, fine = elbow_activation_error(elbow, 0.01, "elastic"), elbow_activation_error(elbow, 0.005, "elastic")
    assert coarse < 2e-3                       # backward Euler's O(Δt)
    assert 1.6 < coarse / fine < 2.4           # halving the step halves the error


def test_rigid_so_of_the_same_motion_is_ten_times_further_from_its_activations(elbow):
    assert elbow_activation_error(elbow, 0.01, "rigid") > 10 * elbow_activation_error(elbow, 0.01, "elastic")


@pytest.fixture(scope="module")
def elbow_round_trip(elbow):
    """The inverse study of the elbow run and its round trip, run into results folders: (inverse summary, round trip
    summary, muscles.csv of the inverse run)."""
    folder, _ = elbow
    with output_folder(folder / "inverse_out") as out:
        summary = run_study(load_study(folder / "inverse.toml"), out)
    trip = study_file(folder, "trip.toml", """
        analysis = "forward"
        [inverse]
        study = "inverse.toml"
        results = "inverse_out"
        use = "excitation"
        [integrator]
        method = "LSODA"
        rtol = 1e-7
        atol = 1e-9
        """)
    with output_folder(folder / "trip_out") as out:
        trip_summary = run_study(load_study(trip), out)
    return summary, trip_summary, read_table(folder / "inverse_out" / "muscles.csv")


def test_an_elastic_round_trip_follows_the_motion(elbow_round_trip):
    _, trip, _ = elbow_round_trip
    assert trip["tendon"] == "elastic"
    assert trip["round_trip_max_error_deg_all"] < ROUND_TRIP_AIM_DEG


def test_an_elastic_inverse_run_writes_the_muscle_analysis_columns_with_units(elbow_round_trip):
    summary, _, table = elbow_round_trip
    assert summary["tendon"] == "elastic" and summary["tendon_iterations_max"] <= frames.TENDON_ITERATIONS
    units = {"length": "m", "tendon_length": "m", "tendon_strain": "-", "velocity": "m/s", "f_ce": "N", "f_pe": "N",
             "tendon_force": "N"}
    for quantity, unit in units.items():
        assert table.units[f"BICshort.{quantity}"] == unit
    slack = load_muscle_set(ARM / "muscles.toml")["BICshort"].parameters.tendon_length
    assert np.allclose(table["BICshort.tendon_strain"], table["BICshort.tendon_length"] / slack - 1.0, rtol=0,
                       atol=1e-12)
