"""Forward dynamics with Thelen2003's elastic tendons (pipeline/analyses/muscle_forward_dynamics.py,
``tendon="elastic"``): the fiber states integrated with the multibody state, and OpenSim 4.6's Manager on arm26.

OpenSim's arm26 wraps TRIlong, TRIlat, TRImed, BIClong and BRA over cylinders and ellipsoids; robots/arm26/muscles.toml
is imported with --drop-wrap, so OpenSim's wrap objects are made inactive here: the check is of the muscle and
multibody dynamics along straight-segment paths, not of wrapping (tests/test_elastic_forward_wrapped.py has the run
with the wrap objects, muscles_wrapped.toml).
"""

import dataclasses

import numpy as np
import pytest

from muscles import elastic_tendon, thelen2003
from pipeline.analyses.muscle_forward_dynamics import (
    ELASTIC_INTEGRATOR,
    ElasticTendonMuscles,
    muscle_forward_dynamics,
)
from pipeline.errors import InputError
from pipeline.io.results_folder import output_folder
from pipeline.io.tables import read_table
from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.loads import Loads
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.activation_sources import ActivationSource
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.studies import run_study
from pipeline.studies.study_file import load_study
from tests.conftest import ROBOTS

GRAVITY = (0.0, -9.8066, 0.0)
"""arm26.osim's gravity [m/s²] (its frames are OpenSim's, y up)."""

DEFAULT_ACTIVATION = 0.05
"""Thelen2003Muscle's default_activation, arm26's default state."""

def arm26_elastic_run(times, settings=ELASTIC_INTEGRATOR):
    """Our arm26 from its default state (shoulder and elbow at 0, at rest, activations 0.05, fibers in
    equilibrium) driven by excitation 0.5 on all six muscles, elastic tendons, reported at ``times`` [s]."""
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(ROBOTS / "arm26" / "muscles.toml"))
    q0 = model.q_from_joint_angles({"r_shoulder_elev": 0.0, "r_elbow_flex": 0.0})
    excitation = ActivationSource(tuple(paths.names), np.array([0.0]), np.full((1, 6), DEFAULT_ACTIVATION),
                                  "excitation", np.full((1, 6), 0.5))
    return muscle_forward_dynamics(ConstraintSet(model, []), paths, excitation, q0, np.zeros_like(q0), times,
                                   loads=Loads(gravity=GRAVITY), settings=settings, tendon="elastic")


def opensim_arm26_run(osim, duration, accuracy):
    """(OpenSim's states table, the fibers of its default state after equilibrateMuscles [m]): arm26 with its wrap
    objects inactive, a PrescribedController holding excitation 0.5 on every muscle, integrated by the Manager."""
    model = osim.Model(str(ROBOTS / "arm26" / "arm26.osim"))
    for b in range(model.getBodySet().getSize()):
        wraps = model.getBodySet().get(b).getWrapObjectSet()
        for k in range(wraps.getSize()):
            wraps.get(k).set_active(False)
    controller = osim.PrescribedController()
    for i in range(model.getMuscles().getSize()):
        controller.addActuator(model.getMuscles().get(i))
        controller.prescribeControlForActuator(model.getMuscles().get(i).getName(), osim.Constant(0.5))
    model.addController(controller)
    state = model.initSystem()
    model.equilibrateMuscles(state)
    start = np.array([model.getMuscles().get(i).getFiberLength(state) for i in range(6)])
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(accuracy)
    state.setTime(0.0)
    manager.initialize(state)
    manager.integrate(duration)
    return manager.getStatesTable(), start


def test_elastic_tendons_refuse_a_thesis_muscle_set():
    model = load_model(ROBOTS / "verification_rig" / "rig.urdf")
    paths = MusclePaths(model, load_muscle_set(ROBOTS / "verification_rig" / "muscles.toml"))
    source = ActivationSource(tuple(paths.names), np.array([0.0]), np.full((1, len(paths.names)), 0.2))
    q0 = model.q_from_joint_angles({})
    with pytest.raises(InputError, match="thelen2003"):
        muscle_forward_dynamics(ConstraintSet(model, []), paths, source, q0, np.zeros_like(q0), [0.0, 0.1],
                                tendon="elastic")


def test_fiber_velocity_reported_is_the_rate_of_the_integrated_fiber_length():
    """The fibers move by the equilibrium velocity at the moving MTU: the reported dL/dt is the time derivative of
    the integrated L (five-point central differences on 0.1 ms frames over the activation's rise, error O(h⁴); the
    integrator held to 1e-10 and to 1 ms steps, so that its interpolation between steps does not dominate)."""
    res = arm26_elastic_run(np.linspace(0.0, 0.05, 501),
                            dataclasses.replace(ELASTIC_INTEGRATOR, rtol=1e-10, atol=1e-12, max_step=1e-3))
    length, velocity, h = res.fibers.length, res.fibers.velocity, res.time[1] - res.time[0]
    difference = (length[:-4] - 8.0 * length[1:-3] + 8.0 * length[3:-1] - length[4:]) / (12.0 * h)
    assert np.ptp(length, axis=0).min() > 1e-3                          # [m]: every fiber moved
    assert np.max(np.abs(difference - velocity[2:-2])) < 1e-4 * np.abs(velocity).max()


def test_tendon_force_balances_the_fiber_force_at_every_frame():
    res = arm26_elastic_run(np.linspace(0.0, 0.2, 21))
    tendons = res.tendons
    along = (tendons.active_fiber_force + tendons.passive_fiber_force) * np.cos(tendons.pennation_angle)
    assert np.max(np.abs(tendons.tendon_force - along)) < 1e-6 * tendons.tendon_force.max()     # [N]
    assert np.all(res.activation[1:, 0] > res.activation[:-1, 0])       # rising from 0.05 towards 0.5


def test_an_excitation_below_the_floor_holds_the_activation_at_the_floor():
    """OpenSim clamps the excitation to [minimum_activation, 1]: u = 0 leaves an activation at the floor there
    (unclamped, it would drive the state below the floor and delay a later rise)."""
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    muscle_set = load_muscle_set(ROBOTS / "arm26" / "muscles.toml")
    thelen = muscle_set.thelen2003_arrays()
    paths = MusclePaths(model, muscle_set)
    rest = ActivationSource(tuple(paths.names), np.array([0.0]), np.zeros((1, 6)), "excitation", np.zeros((1, 6)))
    q0 = model.q_from_joint_angles({"r_shoulder_elev": 0.0, "r_elbow_flex": 0.0})
    muscles = ElasticTendonMuscles(paths, thelen, rest)
    z = muscles.initial_states(0.0, q0, np.zeros_like(q0))
    assert np.array_equal(z[6:], thelen.minimum_activation)             # a(t0) = 0 is read at the floor
    _, rates = muscles.forces(0.0, q0, np.zeros_like(q0), z)
    assert np.array_equal(rates[6:], np.zeros(6))


def test_the_muscle_term_is_the_tendon_force_along_the_paths_and_the_equilibrium_rates():
    """ElasticTendonMuscles.forces (the integrator's right-hand side, muscles.elastic_tendon.FiberRates) against
    the reference functions at a state off equilibrium: g = −Σ ∂Lp/∂q F_T, the equilibrium fiber velocity, and
    Thelen2003's activation rate under the held excitation clamped to [minimum_activation, 1]."""
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    muscle_set = load_muscle_set(ROBOTS / "arm26" / "muscles.toml")
    thelen = muscle_set.thelen2003_arrays()
    paths = MusclePaths(model, muscle_set)
    u = np.array([[0.0, 0.2, 0.5, 0.7, 1.0, 1.2], [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]])
    source = ActivationSource(tuple(paths.names), np.array([0.0, 1.0]), np.full((2, 6), 0.3), "excitation", u)
    muscles = ElasticTendonMuscles(paths, thelen, source)
    q = model.q_from_joint_angles({"r_shoulder_elev": 0.4, "r_elbow_flex": 1.1})
    qd = np.linspace(-1.0, 1.0, model.n_q)
    z = muscles.initial_states(0.0, q, np.zeros_like(q)) * np.concatenate([np.linspace(0.9, 1.1, 6), np.ones(6)])
    g, rates = muscles.forces(0.5, q, qd, z)
    kin = paths.kinematics(q[None])
    velocity, tendon = elastic_tendon.fiber_velocity_and_tendon_force(thelen, z[:6], kin.length[0], z[6:])
    assert np.abs(velocity).min() > 1e-3                                 # [m/s]: off equilibrium
    assert g == pytest.approx(-kin.gradient[0].T @ tendon, rel=1e-13, abs=1e-10)     # [N]
    assert rates[:6] == pytest.approx(velocity, rel=1e-12, abs=0.0)
    held = np.clip(u[0], thelen.minimum_activation, 1.0)
    assert np.array_equal(rates[6:], thelen2003.activation_derivative(z[6:], held, thelen.activation_time_constant,
                                                                      thelen.deactivation_time_constant,
                                                                      thelen.minimum_activation))


@pytest.fixture(scope="module")
def arm26_against_opensim():
    """(OpenSim's angles (n, 2) [rad] and fibers (n, 6) [m] at its output times, its initial fibers [m], our run
    at those times) over 1 s."""
    osim = pytest.importorskip("opensim")
    table, start = opensim_arm26_run(osim, 1.0, 1e-10)
    column = table.getDependentColumn
    angles = np.column_stack([column(f"/jointset/{j}/{c}/value").to_numpy()
                              for j, c in (("r_shoulder", "r_shoulder_elev"), ("r_elbow", "r_elbow_flex"))])
    ours = arm26_elastic_run(np.array(table.getIndependentColumn()),
                             dataclasses.replace(ELASTIC_INTEGRATOR, rtol=1e-9, atol=1e-11))
    fibers = np.column_stack([column(f"/forceset/{m}/fiber_length").to_numpy() for m in ours.names])
    return angles, fibers, start, ours


def test_initial_fibers_are_opensims_equilibrated_default_state(arm26_against_opensim):
    _, _, start, ours = arm26_against_opensim
    assert ours.fibers.length[0] == pytest.approx(start, abs=1e-9)      # [m]


def test_arm26_angles_follow_opensim_within_1e_6_rad_over_one_second(arm26_against_opensim):
    """The aim is 1e-3 rad (benchmarks/forward_rig.py prints the errors over time)."""
    angles, _, _, ours = arm26_against_opensim
    assert np.ptp(angles[:, 0]) > 0.3 and np.ptp(angles[:, 1]) > 0.3    # [rad]: both joints swing
    for k, joint in enumerate(("r_shoulder_elev", "r_elbow_flex")):
        assert np.max(np.abs(ours.angles[joint] - angles[:, k])) < 1e-6, joint


def test_arm26_fibers_follow_opensim_within_1e_7_m_over_one_second(arm26_against_opensim):
    """The aim is 1e-4 m."""
    _, fibers, _, ours = arm26_against_opensim
    assert np.max(np.abs(ours.fibers.length - fibers)) < 1e-7


def test_the_arm26_study_runs_the_elastic_tendons_and_writes_the_tendon_strain(tmp_path):
    """robots/arm26/forward_elastic.toml: the run of this module through a study file, its muscles table holding
    the MuscleAnalysis quantities (tendon strain among them)."""
    study = load_study(ROBOTS / "arm26" / "forward_elastic.toml")
    with output_folder(tmp_path / "out") as folder:
        summary = run_study(study, folder)
    table = read_table(tmp_path / "out" / "muscles.csv")
    ours = arm26_elastic_run(np.linspace(0.0, 1.0, 101), study.integrator)
    assert summary["tendon"] == "elastic"
    for joint in ("r_shoulder_elev", "r_elbow_flex"):
        assert summary[f"{joint}_final_rad"] == pytest.approx(ours.angles[joint][-1], abs=1e-12)
    for m, name in enumerate(ours.names):
        assert np.allclose(table[f"{name}.tendon_strain"], ours.tendons.tendon_strain[:, m], rtol=0, atol=1e-12)
        assert np.allclose(table[f"{name}.length"], ours.tendons.fiber_length[:, m], rtol=0, atol=1e-12)
    assert np.min([table[f"{name}.tendon_strain"].max() for name in ours.names]) > 0.0     # every tendon stretched
