"""OpenSim's static optimisation reproduced: ``[optimization] semantics = "opensim"`` with Thelen2003 muscle sets
against OpenSim 4.6's StaticOptimization on the same model, frames, loads and floor
(tests/data/opensim/gait2392_walk1_static_optimization_*.csv, computed by static_optimization.py beside them),
the generalized forces of every coordinate against inverse dynamics, and a study without muscles.

- the whole gait2392 (robots/whole_body/walk*.toml: 92 muscles, every joint but the pelvis held by them);
- the right leg's twelve muscles (robots/lower_limb/walk*.toml with the same leg imported as a thelen2003 set).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.io.osim.command import import_files
from pipeline.io.tables import read_table
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.studies import inverse
from pipeline.studies.study_file import load_study
from tests.conftest import GAIT2392, OPENSIM_EXPECTED, ROBOTS
from tests.study_variants import study_variant

WHOLE = ROBOTS / "whole_body"
LEG = ROBOTS / "lower_limb"
STUDY = {True: "walk.toml", False: "walk_nonphysiological.toml"}
PHYSIOLOGY = [pytest.param(True, id="physiology_on"), pytest.param(False, id="physiology_off")]
LEG_MUSCLES = ["bifemlh_r", "bifemsh_r", "semimem_r", "semiten_r", "rect_fem_r", "vas_med_r", "vas_int_r",
               "vas_lat_r", "med_gas_r", "lat_gas_r", "soleus_r", "tib_ant_r"]
RMS_AIM = 0.02
"""The aim: every muscle's activation within 0.02 RMS of OpenSim's."""


def opensim_activations(problem: str, physiological: bool) -> np.ndarray:
    name = f"gait2392_walk1_static_optimization_{problem}_physiology_{'on' if physiological else 'off'}.csv"
    return np.genfromtxt(OPENSIM_EXPECTED / name, delimiter=",", names=True)


@pytest.fixture(scope="module")
def whole_body():
    """physiological → the solved robots/whole_body study."""
    return {p: inverse.solve(inverse.build(load_study(WHOLE / STUDY[p]))) for p in (True, False)}


@pytest.fixture(scope="module")
def thelen_leg(tmp_path_factory):
    """The right leg of robots/lower_limb imported as a thelen2003 set (the import's default)."""
    out = tmp_path_factory.mktemp("leg") / "leg"
    import_files(GAIT2392 / "subject01_simbody.osim", ["pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"],
                 LEG_MUSCLES, out, weld=["subtalar_angle_r", "mtp_angle_r"],
                 motion_path=GAIT2392 / "subject01_walk1_ik.mot")
    return out / "muscles.toml"


@pytest.fixture(scope="module")
def right_leg(thelen_leg):
    """physiological → robots/lower_limb/walk*.toml with the thelen2003 set and OpenSim's semantics, solved."""
    changes = {"muscles": str(thelen_leg), "optimization.semantics": "opensim"}
    return {p: inverse.solve(inverse.build(study_variant(LEG / STUDY[p], changes))) for p in (True, False)}


def activation_rms(run, reference, frames) -> dict[str, float]:
    res = run.result
    return {m: float(np.sqrt(np.mean((res.activation[frames, k] - reference[m][frames]) ** 2)))
            for k, m in enumerate(run.setup.names)}


def solved_by_both(run, reference) -> np.ndarray:
    return (reference["solved"] == 1) & (np.array(run.result.status) == "optimal")


# --------------------------------------------------------------------------- against OpenSim's StaticOptimization

def test_frames_are_opensims(whole_body, right_leg):
    reference = opensim_activations("whole_body", True)
    for run in (*whole_body.values(), *right_leg.values()):
        assert run.kinematics.time == pytest.approx(reference["time"], abs=1e-9)


@pytest.mark.parametrize("physiological", PHYSIOLOGY)
def test_whole_body_activations_are_within_002_rms_of_opensims(whole_body, physiological):
    run, reference = whole_body[physiological], opensim_activations("whole_body", physiological)
    frames = solved_by_both(run, reference)
    assert frames.sum() >= 80                       # of 91: OpenSim's and our unsolved frames left out
    rms = activation_rms(run, reference, frames)
    assert len(rms) == 92
    assert {m: v for m, v in rms.items() if v > RMS_AIM} == {}


@pytest.mark.parametrize("physiological", PHYSIOLOGY)
def test_right_leg_activations_are_within_002_rms_of_opensims_on_every_frame(right_leg, physiological):
    run, reference = right_leg[physiological], opensim_activations("right_leg", physiological)
    rms = activation_rms(run, reference, np.ones(len(reference), bool))
    assert {m: v for m, v in rms.items() if v > RMS_AIM} == {}


@pytest.mark.parametrize("physiological", PHYSIOLOGY)
def test_right_leg_needs_a_reserve_only_where_opensim_fails(right_leg, physiological):
    run, reference = right_leg[physiological], opensim_activations("right_leg", physiological)
    ours = np.array(run.result.status) != "optimal"
    assert not np.any(ours & (reference["solved"] == 1))


@pytest.mark.parametrize("physiological", PHYSIOLOGY)
def test_whole_body_needs_a_reserve_only_where_opensim_fails(whole_body, physiological):
    run, reference = whole_body[physiological], opensim_activations("whole_body", physiological)
    ours = np.array(run.result.status) != "optimal"
    assert not np.any(ours & (reference["solved"] == 1))


def test_a_muscle_at_the_floor_sits_at_thelens_minimum_activation(whole_body):
    run = whole_body[False]
    n = run.result.n_solved
    assert np.all(run.result.activation[:n] >= 0.01 - 1e-9)
    assert np.min(run.result.activation[:n]) == pytest.approx(0.01, abs=1e-8)


# --------------------------------------------------------------------------- generalized forces

@pytest.fixture(scope="module")
def whole_body_without_muscles():
    return inverse.solve(inverse.build(study_variant(WHOLE / STUDY[False], {}, drop=("muscles",))))


def test_net_generalized_forces_of_the_muscle_run_equal_inverse_dynamics(whole_body, whole_body_without_muscles):
    run = whole_body[False]
    n = run.result.n_solved
    net = {c: f.net for c, f in inverse.coordinate_forces(run).items()}
    reference = {c: f.net for c, f in inverse.coordinate_forces(whole_body_without_muscles).items()}
    assert net.keys() == reference.keys() and len(net) == 23
    for c in net:
        assert net[c] == pytest.approx(reference[c][:n], abs=1e-6), c


def test_parts_of_each_generalized_force_add_up(whole_body):
    run = whole_body[True]
    eps = run.setup.options.epsilon
    optimal = np.array(run.result.status) == "optimal"
    for name, f in inverse.coordinate_forces(run).items():
        assert f.net == pytest.approx(f.muscles + f.driver + f.reserve, abs=1e-9), name
        if name.startswith("pelvis"):                     # internal forces: the muscles have no share
            assert np.all(f.muscles == 0) and np.all(f.reserve == 0)
        else:
            assert np.all(np.abs(f.driver) <= eps + 1e-12), name
            # an optimal frame's reserve is the solver's slack at most: 10 × qp_tolerance × the force scale
            # (≈ 3e-6 N·m here) where the least-reserve phase capped it; 0 elsewhere
            assert np.abs(f.reserve[optimal]).max() <= 1e-5, name


COORDINATES = ["pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
               "hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
               "subtalar_angle_r", "mtp_angle_r", "hip_flexion_l", "hip_adduction_l", "hip_rotation_l",
               "knee_angle_l", "ankle_angle_l", "subtalar_angle_l", "mtp_angle_l", "lumbar_extension",
               "lumbar_bending", "lumbar_rotation"]
"""gait2392's 23 coordinates: with the knee as OpenSim's coupled joint the two models are the same."""


@pytest.fixture(scope="module")
def inverse_dynamics_like_opensims():
    """robots/whole_body/walk.toml without muscles on the frames of OpenSim's InverseDynamicsTool setup from
    t ≥ 0.5 s: its setup starts at 0.4 s, on the filter's padding before the IK's first sample, which a
    study refuses (the padding is not data)."""
    study = study_variant(WHOLE / STUDY[True], {"time.start": 0.5, "time.end": 1.6}, drop=("muscles",))
    run = inverse.solve(inverse.build(study))
    reference = np.genfromtxt(OPENSIM_EXPECTED / "gait2392_walk1_inverse_dynamics.csv", delimiter=",", names=True)
    reference = reference[reference["time"] >= 0.5 - 1e-6]
    assert run.kinematics.time == pytest.approx(reference["time"], abs=1e-9)
    return inverse.coordinate_forces(run), reference


def rms_over_peak(compared, coordinate: str) -> float:
    """RMS difference from OpenSim's generalized force of ``coordinate`` over its peak."""
    forces, reference = compared
    f = forces[coordinate]
    column = reference[f"{coordinate}_{'force' if f.unit == 'N' else 'moment'}"]
    return float(np.sqrt(np.mean((f.net - column) ** 2)) / np.abs(column).max())


@pytest.mark.parametrize("coordinate", COORDINATES)
def test_whole_body_generalized_forces_equal_opensims_inverse_dynamics(inverse_dynamics_like_opensims, coordinate):
    assert rms_over_peak(inverse_dynamics_like_opensims, coordinate) < 1e-6


# --------------------------------------------------------------------------- what the studies show

HALF_WINDOW_END = 1.25
"""[s]: the studies of the right leg alone stop here (46 of the 91 frames, the same as the whole study's first)."""


def right_leg_only(hips_free: bool):
    """robots/whole_body/walk_nonphysiological.toml with the right leg's 43 muscles only (those crossing only
    right-leg joints): the other joints' drivers free (no muscle holds them), and the right hip's too if
    ``hips_free``."""
    free = [j for j in load_study(WHOLE / STUDY[False]).drivers if not j.endswith("_r")]
    free += [j for j in ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r") if hips_free]
    changes = {f"drivers.{j}.bounded": False for j in free} | {"time.end": HALF_WINDOW_END}
    setup = inverse.build(study_variant(WHOLE / STUDY[False], changes))
    leg = [m.name for m in setup.muscle_set.muscles
           if all(j.endswith("_r") for j in inverse.crossed_joints(setup.model, m))]
    muscle_set = setup.muscle_set.subset(leg)
    return inverse.solve(dataclasses.replace(setup, muscle_set=muscle_set,
                                             paths=MusclePaths(setup.model, muscle_set)))


def test_one_legs_activations_do_not_depend_on_the_other_leg(whole_body):
    """The pelvis follows its measured pose with a free driver: each leg's problem is its own."""
    alone = right_leg_only(hips_free=False)
    assert len(alone.setup.names) == 43
    run = whole_body[False]
    columns = [run.setup.names.index(m) for m in alone.setup.names]
    n = len(alone.kinematics.time)
    assert alone.kinematics.time == pytest.approx(run.kinematics.time[:n], abs=1e-12)
    assert alone.result.activation == pytest.approx(run.result.activation[:n, columns], abs=1e-6)


def test_with_the_hip_drivers_free_every_hip_muscle_stays_at_its_floor():
    run = right_leg_only(hips_free=True)
    model, n = run.setup.model, run.result.n_solved
    hip = {"hip_flexion_r", "hip_adduction_r", "hip_rotation_r"}
    hip_only = [k for k, m in enumerate(run.setup.muscle_set.muscles)
                if set(inverse.crossed_joints(model, m)) <= hip]
    assert len(hip_only) == 20
    assert run.result.activation[:n, hip_only] == pytest.approx(0.01, abs=1e-7)


# --------------------------------------------------------------------------- the results folder

def test_crossed_joints_follow_the_path(whole_body):
    setup = whole_body[False].setup
    crossed = {m.name: inverse.crossed_joints(setup.model, m) for m in setup.muscle_set.muscles}
    assert crossed["soleus_r"] == ("ankle_angle_r", "subtalar_angle_r")
    assert crossed["rect_fem_l"] == ("hip_flexion_l", "hip_adduction_l", "hip_rotation_l", "knee_angle_l")
    assert crossed["flex_hal_r"] == ("ankle_angle_r", "subtalar_angle_r", "mtp_angle_r")
    assert crossed["ercspn_r"] == ("lumbar_extension", "lumbar_bending", "lumbar_rotation")


@pytest.fixture(scope="module")
def leg_folder(tmp_path_factory, thelen_leg):
    """robots/lower_limb/walk.toml with the thelen2003 set in OpenSim's semantics, run by the CLI."""
    study = tmp_path_factory.mktemp("study") / "walk.toml"
    text = (LEG / "walk.toml").read_text()
    text = text.replace('urdf = "lower_limb.urdf"', f'urdf = "{LEG / "lower_limb.urdf"}"')
    text = text.replace('muscles = "muscles.toml"', f'muscles = "{thelen_leg}"')
    text = text.replace('"../gait2392/', f'"{GAIT2392}/')
    text = text.replace("reserves = true", 'reserves = true\nsemantics = "opensim"')
    study.write_text(text)
    out = study.parent / "out"
    assert main(["-q", "run", str(study), "--out", str(out)]) == 0
    return out


def test_results_give_moment_arms_of_each_crossed_joint_and_tendon_lengths(leg_folder, right_leg):
    arms = read_table(leg_folder / "moment_arms.csv")
    run = right_leg[True]
    assert set(arms.names) - {"time"} == {f"{m.name}.{j}" for m in run.setup.muscle_set.muscles
                                          for j in inverse.crossed_joints(run.setup.model, m)}
    knee = run.setup.paths.moment_arms(run.kinematics.q, "knee_angle_r", run.path_kinematics)
    assert arms["vas_lat_r.knee_angle_r"] == pytest.approx(knee[:, 7], abs=1e-15)
    muscles = read_table(leg_folder / "muscles.csv")
    tendon = run.setup.muscle_set["soleus_r"].parameters.tendon_length
    assert muscles["soleus_r.tendon_length"] == pytest.approx(np.full(91, tendon), abs=1e-12)
    assert muscles["soleus_r.tendon_force"] == pytest.approx(
        muscles["soleus_r.force"] * np.cos(muscles["soleus_r.pennation"]), rel=1e-12)
    assert np.ptp(muscles["soleus_r.pennation"]) > 0.01            # Thelen2003's fixed-width pennation


def test_results_give_each_coordinates_generalized_force_and_opensim_inverse_dynamics_columns(leg_folder):
    moments = read_table(leg_folder / "joint_moments.csv")
    sto = read_table(leg_folder / "inverse_dynamics.sto")
    for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "pelvis_tilt"):
        assert sto[f"{c}_moment"] == pytest.approx(moments[f"{c}.net"], rel=1e-15)
        assert moments[f"{c}.net"] == pytest.approx(moments[f"{c}.muscles"] + moments[f"{c}.driver"]
                                                    + moments[f"{c}.reserve"], abs=1e-9)
    assert sto["pelvis_ty_force"] == pytest.approx(moments["pelvis_ty.net"], rel=1e-15)
    summary = json.loads((leg_folder / "summary.json").read_text())
    assert (summary["semantics"], summary["muscle_model"]) == ("opensim", "thelen2003")


def test_a_study_without_muscles_is_inverse_dynamics(tmp_path):
    study = tmp_path / "walk.toml"
    text = (LEG / "walk.toml").read_text().replace('muscles = "muscles.toml"\n', "")
    text = text.replace('urdf = "lower_limb.urdf"', f'urdf = "{LEG / "lower_limb.urdf"}"')
    text = text.replace('"../gait2392/', f'"{GAIT2392}/')
    study.write_text(text[:text.index("[plots.groups]")])
    out = tmp_path / "out"
    assert main(["-q", "run", str(study), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["infeasible_frames"] == 0 and summary["frames_solved"] == 91
    assert summary["inverse_dynamics_only"] and summary["bounded_drivers"] == []
    moments = read_table(out / "joint_moments.csv")
    reactions = read_table(out / "reactions.csv")
    assert moments["knee_angle_r.net"] == pytest.approx(reactions["knee_angle_r.driver_torque"], rel=1e-15)
    assert np.abs(moments["ankle_angle_r.net"]).max() > 100.0          # the drivers take the joint torques
    assert not (out / "muscles.csv").exists() and not (out / "moment_arms.csv").exists()
