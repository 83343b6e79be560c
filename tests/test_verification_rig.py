"""The muscle-model verification study (thesis §4.1) on robots/verification_rig/.

One run of the study (module fixture) serves every test; the Pinocchio cross-check integrates the
same rig independently: joint space, ABA, muscle paths from Pinocchio's frame placements and
Jacobians, τ = Σ r_m(θ) · F_path,m, the same integrator and tolerances.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from muscles import hill
from pipeline.io.activations import read_activation_table
from pipeline.io.results_folder import output_folder
from pipeline.io.scene import read_scene
from pipeline.io.tables import read_table
from pipeline.multibody.pinocchio_bridge import pinocchio_forward_dynamics
from pipeline.musculoskeletal.activation_sources import ActivationSource
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.studies import run_study
from pipeline.studies.study_file import load_study

RIG = Path(__file__).resolve().parents[1] / "robots" / "verification_rig"


@pytest.fixture(scope="module")
def rig_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rig") / "out"
    with output_folder(out) as tmp:
        run_study(load_study(RIG / "cardioid.toml"), tmp)
    summary = json.loads((out / "summary.json").read_text())
    return out, summary


def pinocchio_angles(t_eval):
    """θ(t) of the rig from Pinocchio's ABA with the muscles' tensions along paths through Pinocchio's
    frame placements (:func:`pipeline.multibody.pinocchio_bridge.pinocchio_forward_dynamics`), the Hill
    model read straight from :mod:`muscles.hill`, and the study's activations, start and integrator."""
    study = load_study(RIG / "cardioid.toml")
    muscles = load_muscle_set(RIG / "muscles.toml")
    t, values = read_activation_table(RIG / "activations.act", muscles.names)
    activation = ActivationSource(tuple(muscles.names), t, values, study.activations.interpolation)
    arrays = hill.muscle_arrays(muscles.parameters)

    def tension(time, length, rate):               # F·cos α along each path [N] (Eq. 2.4)
        L, Ld = arrays.fiber_length(length), arrays.fiber_velocity(rate)
        F = hill.fiber_force(activation(time), L, Ld, arrays.L0, arrays.Ldot0, arrays.F0)
        return hill.path_force(F, arrays.pennation)

    paths = [[(p.link, p.xyz) for p in m.path] for m in muscles.muscles]
    q = pinocchio_forward_dynamics(RIG / "rig.urdf", [study.initial.angles["hinge"]], [0.0], t_eval,
                                   paths=paths, tension=tension, gravity=study.gravity, settings=study.integrator)
    return q[:, 0]


def test_joint_angle_agrees_with_pinocchio_over_the_whole_run(rig_run):
    out, _ = rig_run
    coords = read_table(out / "coordinates.csv")
    theta = pinocchio_angles(coords["time"])
    err = np.abs(coords["hinge"] - theta)
    assert err.max() < 1e-5, f"max |θ_natural − θ_pinocchio| = {err.max():.3e} rad"


def test_mX_lengthens_then_shortens_faster_and_returns_to_rest(rig_run):
    out, summary = rig_run
    tab = read_table(out / "muscles.csv")
    t, v = tab["time"], tab["mX.velocity"]
    k_ecc, k_con = int(np.argmax(v)), int(np.argmin(v))
    assert v[k_ecc] > 0 > v[k_con] and t[k_ecc] < t[k_con]     # eccentric phase first
    assert -v[k_con] > 2 * v[k_ecc]                              # concentric phase is the fast one
    assert summary["loop_closure_length_m"] < 1e-6               # back where it started …
    assert abs(summary["hinge_final_rate_rad_s"]) < 1e-5         # … and at rest
    assert np.all(tab["mX.activation"] == 1.0)


def test_mX_sweeps_a_useful_part_of_its_force_length_velocity_range(rig_run):
    _, summary = rig_run
    lo, hi = summary["loop_length_range_L0"]
    vlo, vhi = summary["loop_velocity_range_Ldot0"]
    assert lo < 0.8 and hi > 1.2           # both limbs of F_L around its peak at 0.95 L0
    assert vlo < -0.4 and 0.1 < vhi < 0.2  # deep concentric, eccentric below the plateau at 0.2


def test_loop_forces_from_the_equations_of_motion_lie_on_the_surface(rig_run):
    _, summary = rig_run
    assert summary["cardioid_force_source"] == "recovered from the equations of motion"
    assert summary["loop_surface_distance_max_N"] < 1e-6


def test_constraint_drift_stays_negligible(rig_run):
    _, summary = rig_run
    assert summary["drift_position_max"] < 1e-9
    assert summary["drift_velocity_max"] < 1e-6


def test_rig_study_writes_every_output(rig_run):
    out, _ = rig_run
    for name in ("muscles.csv", "muscles.sto", "coordinates.csv", "summary.json", "cardioid.png",
                 "motion.png", "scene.json"):
        assert (out / name).is_file(), name
    sto = read_table(out / "muscles.sto")
    quantities = ("length", "velocity", "activation", "force", "fhat_ce", "f_ce", "f_pe", "MA", "MR", "MF", "RC")
    assert [f"mX.{q}" for q in quantities] == sto.names[1:12]
    assert len(read_scene(out / "scene.json").time) == len(sto)
