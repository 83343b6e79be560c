"""The bad-input catalogue (tests/catalogue.py), part "muscles/ boundary and solvers" (issue 11).

- The public functions of ``muscles/`` refuse bad arguments (NaN, negative lengths, activations
  outside [0, 1], Ldot0 = 0, negative time steps, fatigue states that do not sum to the shares or
  have the wrong shape) with an error naming the function and the argument.
- A solver failure is never a result: with reserves the least reserve is always found; a frame
  no solver converges on ends the run with the frames before it written, ``status``
  "solver_failure" in ``summary.json`` and exit code 3; a frame the muscles cannot hold is a
  result (exit 0), found without iterating long even under an absurd load.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from muscles import activation, fatigue, fatigue_exact, hill
from muscles.arguments import ArgumentError
from muscles.parameters import FiberType, MuscleParameters, ParameterError
from pipeline.io.tables import read_table
from pipeline.optimization import proxsuite_solver
from pipeline.optimization.proxsuite_solver import SolverSettings, StaticOptimizer

pytestmark = pytest.mark.catalogue

TR, TF = 0.015, 0.05
TYPES = (FiberType("S", 0.5, 0.01, 0.002, 10, 10), FiberType("FF", 0.5, 0.1, 0.02, 10, 10))
ARRAYS = fatigue.fiber_arrays([MuscleParameters("m", 300.0, 0.1, 0.0, fiber_types=TYPES)])
FRESH = fatigue.fresh_state(ARRAYS)


def _state(MA, MR, MF):
    return fatigue.FatigueState(np.atleast_2d(np.array(MA, float)), np.atleast_2d(np.array(MR, float)),
                                np.atleast_2d(np.array(MF, float)))


# (case, call, function named, argument named)
LIBRARY_CASES = [
    ("hill: NaN activation", lambda: hill.fiber_force(math.nan, 0.1, 0.0, 0.1, 1.0, 300.0), "fiber_force", "a"),
    ("hill: activation 1.5", lambda: hill.contractile_force(1.5, 0.1, 0.0, 0.1, 1.0, 300.0), "contractile_force",
     "a"),
    ("hill: residual capacity -0.2", lambda: hill.fiber_force(0.5, 0.1, 0.0, 0.1, 1.0, 300.0, rc=-0.2),
     "fiber_force", "rc"),
    ("hill: Ldot0 = 0", lambda: hill.force_velocity(-0.1, 0.0, 300.0), "force_velocity", "Ldot0"),
    ("hill: negative fiber length", lambda: hill.force_length(-0.01, 0.1, 300.0), "force_length", "L"),
    ("hill: F0 = 0", lambda: hill.fhat_ce(0.1, 0.0, 0.1, 1.0, 0.0), "fhat_ce", "F0"),
    ("hill: path shorter than the tendon", lambda: hill.fiber_length(0.2, 0.3, 0.0), "fiber_length",
     "path_length"),
    ("hill: pennation pi/2", lambda: hill.fiber_velocity(0.1, math.pi / 2), "fiber_velocity", "pennation"),
    ("hill: shapes that do not broadcast", lambda: hill.fhat_ce(np.ones(3), np.zeros(2), 0.1, 1.0, 300.0),
     "fhat_ce", "L/Ldot/L0/Ldot0/F0"),
    ("activation: negative time step", lambda: activation.activation_step(0.5, 1.0, -1.0, TR, TF),
     "activation_step", "h"),
    ("activation: negative bound step", lambda: activation.activation_bounds(0.3, -0.01, TR, TF),
     "activation_bounds", "dt"),
    ("activation: initial activation 1.2", lambda: activation.integrate_activation([0.0, 0.01], [1.0, 1.0], 1.2,
                                                                                    TR, TF),
     "integrate_activation", "a0"),
    ("activation: NaN excitation", lambda: activation.activation_derivative(0.5, math.nan, TR, TF),
     "activation_derivative", "u"),
    ("activation: tau_fall = 0", lambda: activation.activation_step(0.5, 1.0, 0.01, TR, 0.0), "activation_step",
     "tau_fall"),
    ("fatigue: compartments summing to 1.8", lambda: fatigue.advance(_state([0.4, 0.0], [0.5, 0.5], [0.4, 0.0]),
                                                                     0.3, 0.1, ARRAYS), "advance", "state"),
    ("fatigue: state of the wrong shape", lambda: fatigue.advance(_state([[0.0, 0.0]] * 2, [[0.5, 0.5]] * 2,
                                                                         [[0.0, 0.0]] * 2), 0.3, 0.1, ARRAYS),
     "advance", "state.MA"),
    ("fatigue: NaN compartment", lambda: fatigue.residual_capacity(_state([0.0, 0.0], [0.5, 0.5], [math.nan, 0.0])),
     "residual_capacity", "state.MF"),
    ("fatigue: NaN target load", lambda: fatigue.advance(FRESH, math.nan, 0.1, ARRAYS), "advance", "target_load"),
    ("fatigue: negative step", lambda: fatigue.advance_euler(FRESH, 0.3, -0.1, ARRAYS), "advance_euler", "dt"),
    ("fatigue_exact: MA + MR above the share",
     lambda: fatigue_exact.compartments_after(np.array([0.4]), np.array([0.7]), 0.3, 0.1,
                                              fatigue_exact.TypeRates(*(np.array([v]) for v in (1.0, 0.01, 0.002,
                                                                                               10.0, 10.0))),
                                              "share"), "compartments_after", "MA + MR"),
    ("fatigue_exact: negative step", lambda: fatigue_exact.one_type_compartments_after(0.1, 0.9, 0.3, -1.0, 0.01,
                                                                                      0.002, 10.0, 10.0),
     "one_type_compartments_after", "dt"),
]


@pytest.mark.parametrize("case, call, function, argument", LIBRARY_CASES, ids=[c[0] for c in LIBRARY_CASES])
def test_a_bad_argument_of_a_muscles_function_is_refused_naming_it(case, call, function, argument):
    with pytest.raises(ArgumentError) as err:
        call()
    assert err.value.function == function and err.value.argument == argument
    assert str(err.value).startswith(f"{function}: {argument} ")


def test_a_muscle_parameter_that_is_not_a_number_is_refused_naming_muscle_and_field():
    with pytest.raises(ParameterError) as err:
        MuscleParameters("BIClong", "624.3", 0.1157, 0.2723)
    assert (err.value.muscle, err.value.field) == ("BIClong", "F0") and "must be a number" in str(err.value)


# -- solvers, through the command line ----------------------------------------------

def _summary(folder):
    return json.loads((folder / "summary.json").read_text(encoding="utf-8"))


def _hold(workspace, load="-150.0", end="100.0", reserves=False):
    study = workspace.robot("upper_limb") / "hold_150N.toml"
    workspace.edit(study, "force = [0.0, 0.0, -150.0]", f"force = [0.0, 0.0, {load}]")
    workspace.edit(study, "end = 100.0", f"end = {end}")
    if reserves:
        workspace.edit(study, "reserves = false", "reserves = true")
    return study


def test_an_absurd_load_ends_the_hold_as_cannot_hold_at_the_first_frame(workspace):
    study = _hold(workspace, load="-1e9")
    result = workspace.run("run", study, "--out", workspace.root / "out")
    assert result.code == 0 and result.err == ""
    summary = _summary(workspace.root / "out")
    assert summary["status"] == "cannot_hold" and summary["failure_time_s"] == 0.0
    assert summary["failure_reason"] == "the muscles cannot hold elbow within ε = 0.001 N·m"
    workspace.unchanged("out")


def test_an_absurd_load_with_reserves_is_solved_every_frame_without_long_iterations(workspace):
    """1e9 N, 0.30 m from the elbow: the least reserve is 3e8 N·m less what the muscles give (< 1 kN·m);
    each frame takes the cost QP's iterations only (it took ~10,700 a frame before)."""
    study = _hold(workspace, load="-1e9", end="1.0", reserves=True)
    result = workspace.run("run", study, "--out", workspace.root / "out")
    assert result.code == 0 and result.err == ""
    summary = _summary(workspace.root / "out")
    assert summary["status"] == "completed" and summary["frames_solved"] == summary["infeasible_frames"] == 101
    assert 3e8 - 1e3 < summary["max_reserve_Nm"] < 3e8
    assert summary["qp_iterations_mean"] < 20
    workspace.unchanged("out")


LEG43 = ("glut_med1_r glut_med2_r glut_med3_r glut_min1_r glut_min2_r glut_min3_r semimem_r semiten_r bifemlh_r "
         "bifemsh_r sar_r add_long_r add_brev_r add_mag1_r add_mag2_r add_mag3_r tfl_r pect_r grac_r glut_max1_r "
         "glut_max2_r glut_max3_r iliacus_r psoas_r quad_fem_r gem_r peri_r rect_fem_r vas_med_r vas_int_r vas_lat_r "
         "med_gas_r lat_gas_r soleus_r tib_post_r flex_dig_r flex_hal_r tib_ant_r per_brev_r per_long_r per_tert_r "
         "ext_dig_r ext_hal_r").split()


def test_the_43_muscle_leg_with_reserves_and_minmax_solves_every_frame_the_same_way_twice(workspace):
    """The reported case's kind: all 43 right-leg muscles of gait2392, every leg joint bounded, reserves on.
    On the whole walk ProxSuite declared a feasible least-reserve QP infeasible (the run stopped, exit 0,
    at 1.633 s in one of three identical runs); on this window its stalled phase 2 returned least-reserve
    points whose activations differed by 0.16 between identical runs, and by up to 1.0 from the optimum."""
    gait = workspace.robot("lower_limb").parent / "gait2392"
    imported = workspace.run("import-osim", gait / "subject01_simbody.osim", "--bodies", "pelvis", "femur_r", "tibia_r",
                             "talus_r", "calcn_r", "toes_r", "--muscles", *LEG43, "--motion",
                             gait / "subject01_walk1_ik.mot", "--weld", "subtalar_angle_r", "mtp_angle_r", "--out",
                             workspace.root / "robots" / "leg43")
    assert imported.code == 0, imported.err
    walk = (workspace.root / "robots" / "lower_limb" / "walk.toml").read_text(encoding="utf-8")
    walk = walk.replace('urdf = "lower_limb.urdf"', 'urdf = "leg43.urdf"').replace("start = 0.5 ", "start = 1.4 ")
    walk = walk.replace("end = 2.0", "end = 1.8").replace('cost = "activation2"', 'cost = "minmax"')
    for joint in ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r"):
        walk = walk.replace(f"[drivers.{joint}]\n", f"[drivers.{joint}]\nbounded = true\n")
    study = workspace.root / "robots" / "leg43" / "walk43.toml"
    study.write_text(walk[:walk.index("[plots.groups]")], encoding="utf-8")
    runs = []
    for out in ("first", "second"):
        result = workspace.run("run", study, "--out", workspace.root / out)
        assert result.code == 0 and result.err == ""
        summary = _summary(workspace.root / out)
        assert summary["status"] == "completed" and summary["frames_solved"] == summary["frames"] == 25
        assert summary["infeasible_frames"] > 0
        workspace.unchanged(out)
        runs.append(read_table(workspace.root / out / "muscles.csv"))
    for name in runs[0].names:
        if name.endswith(".activation"):
            np.testing.assert_allclose(runs[0].columns[name], runs[1].columns[name], rtol=0, atol=1e-8)


@pytest.fixture()
def solver_fails_from(monkeypatch):
    """``solver_fails_from(k)``: every StaticOptimizer solve from the (k+1)-th on reports a failure."""
    def install(k: int):
        calls = []
        original = StaticOptimizer.solve

        def failing(self):
            solution = original(self)
            calls.append(1)
            if len(calls) > k:
                return dataclasses.replace(solution, status="failed",
                                           message="injected: ProxSuite and quadprog did not converge")
            return solution

        monkeypatch.setattr(StaticOptimizer, "solve", failing)
    return install


def test_a_solver_failure_writes_the_frames_before_it_and_exits_3(workspace, solver_fails_from):
    study = _hold(workspace, end="0.1")
    solver_fails_from(5)
    result = workspace.run("run", study, "--out", workspace.root / "out")
    result.refused(3, "solver failure", "hold_150N.toml", "t = 0.05 s", "injected: ProxSuite and quadprog",
                   "the 5 frames before it are in")
    summary = _summary(workspace.root / "out")
    assert summary["status"] == "solver_failure" and summary["frames_solved"] == 5
    assert summary["failure_time_s"] == pytest.approx(0.05)
    assert summary["failure_reason"] == "injected: ProxSuite and quadprog did not converge"
    assert len(read_table(workspace.root / "out" / "muscles.csv")) == 5
    workspace.unchanged("out")


def test_a_solver_failure_at_the_first_frame_writes_an_empty_result_and_exits_3(workspace, solver_fails_from):
    study = _hold(workspace, end="0.1")
    solver_fails_from(0)
    result = workspace.run("run", study, "--out", workspace.root / "out")
    result.refused(3, "solver failure", "t = 0 s", "the 0 frames before it")
    summary = _summary(workspace.root / "out")
    assert summary["status"] == "solver_failure" and summary["frames_solved"] == 0
    workspace.unchanged("out")


def test_a_study_is_solved_by_the_fallbacks_when_proxsuite_converges_on_nothing(workspace, monkeypatch):
    """Every ProxSuite solve capped at one iteration: the walk with reserves is solved by BVLS and quadprog,
    to the activations of the ProxSuite run (1e-5)."""
    study = workspace.robot("lower_limb") / "walk.toml"
    workspace.edit(study, "end = 2.0", "end = 1.0")
    assert workspace.run("run", study, "--out", workspace.root / "proxsuite").code == 0
    capped = SolverSettings(qp_max_iter=1)
    monkeypatch.setattr(proxsuite_solver.StaticOptimizer.__init__, "__defaults__", (capped,))
    result = workspace.run("run", study, "--out", workspace.root / "fallbacks")
    assert result.code == 0 and result.err == ""
    ours, theirs = read_table(workspace.root / "fallbacks" / "muscles.csv"), read_table(
        workspace.root / "proxsuite" / "muscles.csv")
    assert _summary(workspace.root / "fallbacks")["status"] == "completed"
    for name in ours.names:
        if name.endswith(".activation"):
            np.testing.assert_allclose(ours.columns[name], theirs.columns[name], atol=1e-5)
    workspace.unchanged("fallbacks")
