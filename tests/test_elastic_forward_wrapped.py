"""arm26's forward run of tests/test_elastic_forward.py with OpenSim's wrap objects active on both sides: our
muscles_wrapped.toml (import-osim without --drop-wrap: cylinders TRI and TRIlongglen, ellipsoids TRIlonghh and
BIClonghh) against OpenSim 4.6's Manager on arm26.osim as it is; 1 s from the default state, constant excitation 0.5
on all six muscles, Thelen2003's elastic tendons (issue 15).

The issue's aim (1e-3 rad, 0.1 mm) is not met with every wrap, through brachialis (BRA) over the TRI cylinder
(quadrant "all"), its only wrap. Its path is OpenSim's to 1e-12 m (the single-wrap tangent points of WrapCylinder,
docs/osim_import.md), but its moment arm is −∂L/∂θ of that length, while OpenSim's dynamics applies the tension
along its tangent points held fixed on the cylinder (what its computeMomentArm gives): 0.154 mm (1 %) more near 0°.
The excitation starts the arm from a near balance of flexors and extensors, so that 1 % is a large part of the
small net elbow moment. Below −1.95° of elbow flexion (outside the coordinate's 0–130°, which the forward run does
not clamp) BRA's path passes to the cylinder's other side in both models, its moment arm jumping from +15.3 to
−19.9 mm: BRA becomes an extensor and throws the elbow to −30° within 60 ms. Reached with the small lead above, the
jump turns it into 0.09 rad at 0.12 s (0.12 rad with the geodesic before); the runs then settle towards the same
motion. Measured with OpenSim's fixed tangent points as the force's direction instead (not −∂L/∂q): 4.1e-3 rad at
most. With BRA's wrap left out on both sides (the three other wrap objects active), the aim is met: 6e-4 rad over
the second.
"""

import dataclasses

import numpy as np
import pytest

from pipeline.analyses.muscle_forward_dynamics import ELASTIC_INTEGRATOR, muscle_forward_dynamics
from pipeline.io.tables import read_table
from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.loads import Loads
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.activation_sources import ActivationSource
from pipeline.musculoskeletal.muscle_set import MuscleSet, load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.studies.study_file import load_study
from tests.conftest import ROBOTS
from tests.test_elastic_forward import DEFAULT_ACTIVATION, GRAVITY

ARM26 = ROBOTS / "arm26"
JOINTS = (("r_shoulder", "r_shoulder_elev"), ("r_elbow", "r_elbow_flex"))
TIMES = np.linspace(0.0, 1.0, 201)
"""The frames compared [s]: every 5 ms."""
REPORTED = (0.1, 0.25, 0.5, 1.0)
"""The times of the issue's table [s]."""
SETTINGS = dataclasses.replace(ELASTIC_INTEGRATOR, method="DOP853", rtol=1e-8, atol=1e-10)
"""Ours: DOP853 as in forward_elastic_wrapped.toml (at rtol 1e-7 and 1e-9 the errors below agree to 3 digits)."""


def wrapped_set(unwrapped=()) -> MuscleSet:
    """muscles_wrapped.toml with the muscles named in ``unwrapped`` along straight segments."""
    muscle_set = load_muscle_set(ARM26 / "muscles_wrapped.toml")
    muscles = tuple(dataclasses.replace(m, wraps=()) if m.name in unwrapped else m for m in muscle_set.muscles)
    return dataclasses.replace(muscle_set, muscles=muscles)


def our_run(muscle_set):
    """(angles (n, 2) [rad], fibers (n, 6) [m]) at :data:`TIMES`, from the default state at excitation 0.5."""
    model = load_model(ARM26 / "arm26.urdf")
    paths = MusclePaths(model, muscle_set)
    q0 = model.q_from_joint_angles({c: 0.0 for _, c in JOINTS})
    excitation = ActivationSource(tuple(paths.names), np.array([0.0]), np.full((1, 6), DEFAULT_ACTIVATION),
                                  "excitation", np.full((1, 6), 0.5))
    res = muscle_forward_dynamics(ConstraintSet(model, []), paths, excitation, q0, np.zeros_like(q0), TIMES,
                                  loads=Loads(gravity=GRAVITY), settings=SETTINGS, tendon="elastic")
    return np.column_stack([res.angles[c] for _, c in JOINTS]), res.fibers.length


def opensim_model(osim, unwrapped=()):
    """arm26.osim with its wrap objects active (the PathWraps of the muscles in ``unwrapped`` removed)."""
    model = osim.Model(str(ARM26 / "arm26.osim"))
    for name in unwrapped:
        wraps = osim.Muscle.safeDownCast(model.getMuscles().get(name)).updGeometryPath().updWrapSet()
        while wraps.getSize():
            wraps.remove(0)
    return model


def opensim_run(osim, unwrapped=()):
    """OpenSim's (angles (n, 2) [rad], fibers (n, 6) [m]) at :data:`TIMES`: a PrescribedController holding
    excitation 0.5 on every muscle, the fibers equilibrated, the Manager at accuracy 1e-10 interval by interval."""
    model = opensim_model(osim, unwrapped)
    controller = osim.PrescribedController()
    muscles = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    for muscle in muscles:
        controller.addActuator(muscle)
        controller.prescribeControlForActuator(muscle.getName(), osim.Constant(0.5))
    model.addController(controller)
    state = model.initSystem()
    model.equilibrateMuscles(state)
    coordinates = [model.getCoordinateSet().get(c) for _, c in JOINTS]
    angles = [[c.getValue(state) for c in coordinates]]
    fibers = [[m.getFiberLength(state) for m in muscles]]
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-10)
    state.setTime(0.0)
    manager.initialize(state)
    for t in TIMES[1:]:
        state = manager.integrate(t)
        angles.append([c.getValue(state) for c in coordinates])
        fibers.append([m.getFiberLength(state) for m in muscles])
    return np.array(angles), np.array(fibers)


def errors(ours, theirs):
    """|ours − OpenSim's| of the angles (n, 2) [rad] and fibers (n, 6) [m]."""
    return np.abs(ours[0] - theirs[0]), np.abs(ours[1] - theirs[1])


@pytest.fixture(scope="module")
def wrapped():
    """The errors of the run with every wrap object active."""
    osim = pytest.importorskip("opensim")
    return errors(our_run(wrapped_set()), opensim_run(osim))


@pytest.fixture(scope="module")
def brachialis_unwrapped():
    """The errors of the run with BRA's wrap over TRI left out on both sides (TRIlong's three wraps, TRIlat's,
    TRImed's and BIClong's active)."""
    osim = pytest.importorskip("opensim")
    return errors(our_run(wrapped_set(("BRA",))), opensim_run(osim, ("BRA",)))


def test_brachialis_passes_to_the_other_side_of_the_tri_cylinder_at_the_same_elbow_angle():
    """Below about −2° of elbow flexion BRA's moment arm jumps from +15.3 to −19.9 mm in both models, between the same
    two angles of a 0.01° grid; above, ours (−∂L/∂θ of OpenSim's length) is 0.166 mm smaller than OpenSim's
    computeMomentArm (its tangent points held fixed, module docstring)."""
    osim = pytest.importorskip("opensim")
    model = opensim_model(osim)
    state = model.initSystem()
    elbow = model.getCoordinateSet().get("r_elbow_flex")
    bra = model.getMuscles().get("BRA")
    ours = load_model(ARM26 / "arm26.urdf")
    paths = MusclePaths(ours, wrapped_set())
    degrees = np.arange(-3.0, -1.0, 0.01)
    theirs = []
    for e in np.radians(degrees):
        elbow.setValue(state, e)
        theirs.append(bra.computeMomentArm(state, elbow))
    q = ours.q_from_joint_angles({"r_shoulder_elev": np.zeros_like(degrees), "r_elbow_flex": np.radians(degrees)})
    arms = paths.moment_arms(q, "r_elbow_flex", paths.kinematics(q))[:, paths.names.index("BRA")]
    theirs = np.array(theirs)
    assert np.array_equal(arms > 0.0, theirs > 0.0)                     # the jump between the same two angles
    assert np.min(arms) < -0.019 and np.max(arms) > 0.015               # [m]
    above = arms > 0.0
    assert np.max(np.abs(arms[above] - theirs[above])) == pytest.approx(1.66e-4, abs=1e-5)  # [m]


def test_wrapped_arm26_initial_fibers_differ_from_opensims_by_the_path_length_differences(wrapped):
    """Equilibrium from the same state: the fibers take up the path length differences at 0° (BIClong 0.004 mm, the
    others below 1e-9 m: BRA's path is OpenSim's since its single wrap is)."""
    _, fibers = wrapped
    assert np.all(fibers[0, [0, 1, 2, 4, 5]] < 1e-9)                    # [m]: TRIlong, TRIlat, TRImed, BICshort, BRA
    assert fibers[0, 3] < 1e-5                                          # [m]: BIClong


def test_wrapped_arm26_follows_opensims_motion_through_the_brachialis_jump(wrapped):
    """Measured: 0.031 rad (shoulder) and 0.092 rad (elbow) at most, at 0.115–0.12 s, where the elbow passes −1.95°;
    1.7e-3 and 2.7e-4 rad at 0.5 s, 4.4e-5 and 6.1e-4 at 1 s; fibers 1.8 mm at most (BRA), 0.049 mm at 0.5 s, 0.012
    mm at 1 s. The tolerances keep the measured motion, BRA's jump into hyperextension included (the elbow reaches
    −38°, 0.67 rad), with margins of 20–60 % (2× at 1 s); the aim's 1e-3 rad fails by the 0.154 mm between BRA's
    moment arm and OpenSim's force direction (module docstring)."""
    angles, fibers = wrapped
    half, end = np.searchsorted(TIMES, 0.5), len(TIMES) - 1
    assert np.all(np.max(angles, axis=0) < [0.04, 0.11])                # [rad]: shoulder, elbow
    assert np.all(angles[half] < [2.5e-3, 5e-4]) and np.all(angles[end] < [1e-4, 1.2e-3])    # [rad]
    assert np.max(fibers) < 2.5e-3 and np.max(fibers[half]) < 7e-5 and np.max(fibers[end]) < 2.5e-5     # [m]


def test_without_the_brachialis_wrap_arm26_angles_follow_opensim_within_1e_3_rad(brachialis_unwrapped):
    """Measured 5.6e-4 rad (shoulder) and 1.2e-4 rad (elbow) over the second."""
    angles, fibers = brachialis_unwrapped
    assert np.all(np.max(angles, axis=0) < [1e-3, 3e-4])                # [rad]
    assert np.max(fibers) < 1e-4                                        # [m]


def test_the_wrapped_arm26_study_is_the_run_of_this_module():
    """robots/arm26/forward_elastic_wrapped.toml: the wrapped set, elastic tendons, excitation 0.5 from the default
    activation, these integrator settings and OpenSim's gravity."""
    study = load_study(ARM26 / "forward_elastic_wrapped.toml")
    assert (study.urdf, study.muscles) == (ARM26 / "arm26.urdf", ARM26 / "muscles_wrapped.toml")
    assert study.tendon == "elastic" and study.integrator == SETTINGS
    assert tuple(study.gravity) == GRAVITY and (study.time.start, study.time.end) == (0.0, 1.0)
    assert study.activations.kind == "excitation" and study.activations.initial == DEFAULT_ACTIVATION
    assert np.all(read_table(study.activations.file)["BRA"] == 0.5)


if __name__ == "__main__":      # the table of errors over time: python -m tests.test_elastic_forward_wrapped
    import opensim

    for name, unwrapped in (("every wrap", ()), ("BRA unwrapped", ("BRA",))):
        angles, fibers = errors(our_run(wrapped_set(unwrapped)), opensim_run(opensim, unwrapped))
        print(f"{name}: t [s] | shoulder [rad] | elbow [rad] | fibers max [mm] (muscle)")
        names = wrapped_set().names
        for t in REPORTED:
            k = np.searchsorted(TIMES, t)
            m = int(np.argmax(fibers[k]))
            print(f"  {t:g} | {angles[k, 0]:.2e} | {angles[k, 1]:.2e} | {1e3 * fibers[k, m]:.4f} ({names[m]})")
        k0, k1 = np.argmax(angles, axis=0)
        i, m = np.unravel_index(np.argmax(fibers), fibers.shape)
        print(f"  max | {angles[k0, 0]:.2e} at {TIMES[k0]:g} s | {angles[k1, 1]:.2e} at {TIMES[k1]:g} s | "
              f"{1e3 * fibers[i, m]:.4f} ({names[m]}, {TIMES[i]:g} s)")
