"""OpenSim's static optimisation with Millard2012EquilibriumMuscles reproduced: the right leg of gait2392 with its
twelve muscles made Millard2012EquilibriumMuscles (tests/data/opensim/millard2012_model.py), imported by
``import-osim`` as a ``millard2012`` set and solved with ``[optimization] semantics = "opensim"``, against OpenSim 4.6's
StaticOptimization on the same file, frames, loads and floor
(tests/data/opensim/gait2392_walk1_static_optimization_right_leg_millard2012_*.csv, from static_optimization.py)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.inspection.limb import load_limb
from pipeline.io.osim.command import import_files
from pipeline.musculoskeletal.curves import joint_curves
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.studies import inverse
from tests.conftest import GAIT2392, OPENSIM_EXPECTED
from tests.data.opensim.millard2012_model import millard2012_model
from tests.study_variants import study_variant
from tests.test_opensim_static_optimization import LEG, LEG_MUSCLES, PHYSIOLOGY, RMS_AIM, STUDY  # the same aim


def opensim_activations(physiological: bool) -> np.ndarray:
    name = f"gait2392_walk1_static_optimization_right_leg_millard2012_physiology_{'on' if physiological else 'off'}.csv"
    return np.genfromtxt(OPENSIM_EXPECTED / name, delimiter=",", names=True)


@pytest.fixture(scope="module")
def millard_leg(tmp_path_factory):
    """The right leg of the Millard2012 variant of subject01, imported (its muscle set's model by default)."""
    work = tmp_path_factory.mktemp("millard_leg")
    model = millard2012_model(GAIT2392 / "subject01_simbody.osim", work / "subject01_millard2012.osim")
    out = work / "leg"
    import_files(model, ["pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"], LEG_MUSCLES, out,
                 weld=["subtalar_angle_r", "mtp_angle_r"], motion_path=GAIT2392 / "subject01_walk1_ik.mot",
                 geometry=[GAIT2392 / "Geometry"])
    return out / "muscles.toml"


@pytest.fixture(scope="module")
def solved(millard_leg):
    """physiological → robots/lower_limb/walk*.toml with the millard2012 set and OpenSim's semantics, solved."""
    changes = {"muscles": str(millard_leg), "optimization.semantics": "opensim"}
    return {p: inverse.solve(inverse.build(study_variant(LEG / STUDY[p], changes))) for p in (True, False)}


def activation_rms(run, reference) -> dict[str, float]:
    res = run.result
    return {m: float(np.sqrt(np.mean((res.activation[:, k] - reference[m]) ** 2))) for k, m in
            enumerate(run.setup.names)}


def test_the_import_makes_a_millard2012_set_with_opensims_defaults_and_floor(millard_leg):
    muscle_set = load_muscle_set(millard_leg)
    assert muscle_set.model == "millard2012"
    soleus = muscle_set["soleus_r"]
    assert soleus.millard2012.ignore_tendon_compliance and soleus.millard2012.fiber_damping == 0.1
    assert (soleus.parameters.F0, soleus.parameters.L0, soleus.parameters.a_min) == (3549.0, 0.05, 0.01)


@pytest.mark.parametrize("physiological", PHYSIOLOGY)
def test_right_leg_activations_are_within_002_rms_of_opensims_millard2012_static_optimization(solved, physiological):
    run, reference = solved[physiological], opensim_activations(physiological)
    assert run.kinematics.time == pytest.approx(reference["time"], abs=1e-9)
    rms = activation_rms(run, reference)
    assert len(rms) == 12
    assert {m: v for m, v in rms.items() if v > RMS_AIM} == {}


@pytest.mark.parametrize("physiological", PHYSIOLOGY)
def test_right_leg_needs_a_reserve_only_where_opensim_fails(solved, physiological):
    run, reference = solved[physiological], opensim_activations(physiological)
    ours = np.array(run.result.status) != "optimal"
    assert not np.any(ours & (reference["solved"] == 1))


def test_joint_curves_of_a_millard2012_set_use_its_curves(millard_leg):
    limb = load_limb(millard_leg.parent)
    curves = joint_curves(limb.paths, "knee_angle_r", np.linspace(-1.5, 0.0, 7), muscles=["vas_lat_r"])
    arrays = limb.muscle_set.subset(["vas_lat_r"]).millard2012_arrays()
    assert curves.fhat_ce == pytest.approx(arrays.active_force(curves.fiber_length, 0.0), rel=1e-14)
    assert curves.f_pe == pytest.approx(arrays.passive_force(curves.fiber_length), rel=1e-14)
