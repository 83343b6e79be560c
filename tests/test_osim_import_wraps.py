"""import-osim with wrap objects: arm26's cylinders and ellipsoids imported as surfaces of the muscle set,
the written files against OpenSim 4.6 (arm26_paths.csv, and OpenSim itself over the shoulder's range), and
the wrap objects it refuses."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pipeline.io.osim.command import import_files
from pipeline.io.osim.limb import import_limb
from pipeline.io.osim.reader import read_osim
from pipeline.io.tables import read_table
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from tests.conftest import OPENSIM_EXPECTED, ROBOTS

ARM = ROBOTS / "arm26" / "arm26.osim"
BODIES = ["base", "r_humerus", "r_ulna_radius_hand"]
MUSCLES = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    out = tmp_path_factory.mktemp("arm26_wrapped") / "arm26"
    import_files(ARM, BODIES, MUSCLES, out)
    return out


def test_wrap_objects_become_surfaces_of_the_muscle_set(imported):
    muscles = load_muscle_set(imported / "muscles.toml")
    assert [(s.name, s.kind) for s in muscles.surfaces] == [("TRI", "cylinder"), ("TRIlonghh", "ellipsoid"),
                                                            ("TRIlongglen", "cylinder"), ("BIClonghh", "ellipsoid")]
    tri, hh = muscles.surfaces[:2]
    assert (hh.dimensions, hh.quadrant, hh.link) == ((0.035, 0.02, 0.02), "z", "r_humerus")
    assert [w.surface for w in muscles["TRIlong"].wraps] == ["TRI", "TRIlonghh", "TRIlongglen"]
    assert muscles["BIClong"].wraps[0].range == (2, 3)
    assert (tri.name, tri.kind, tri.link, tri.quadrant) == ("TRI", "cylinder", "r_humerus", "all")
    assert tri.xyz == (0.0028, -0.2919, -0.0069) and (tri.radius, tri.length) == (0.016, 0.05)
    assert tri.rotation == (-0.14015, -0.0062831900000000001, 0.15498500000000001)
    assert [w.surface for w in muscles["BRA"].wraps] == ["TRI"] and muscles["BRA"].wraps[0].range is None
    assert muscles["BICshort"].wraps == ()


def test_imported_wrapped_paths_match_opensim(imported):
    """Lengths within 0.1 mm and elbow moment arms within 0.5 mm of OpenSim 4.6 over 0–130°."""
    model = load_model(imported / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(imported / "muscles.toml"))
    ref = read_table(OPENSIM_EXPECTED / "arm26_paths.csv")
    q = np.stack([model.q_from_joint_angles({"r_shoulder_elev": s, "r_elbow_flex": e})
                  for s, e in zip(ref["r_shoulder_elev_rad"], ref["r_elbow_flex_rad"])])
    kin = paths.kinematics(q)
    arms = paths.moment_arms(q, "r_elbow_flex", kin)
    for m, name in enumerate(paths.names):
        assert np.max(np.abs(kin.length[:, m] - ref[f"{name}_length"])) < 1e-4, name
        assert np.max(np.abs(arms[:, m] - ref[f"{name}_moment_arm_r_elbow_flex"])) < 5e-4, name


SINGLE_WRAPS = ["TRIlat", "TRImed", "BRA"]
"""The muscles whose only wrap is the TRI cylinder (OpenSim's single-wrap tangent points)."""


def test_single_wrap_lengths_are_opensims(imported):
    """BRA, TRIlat and TRImed over elbow 0–130°: lengths within 1e-9 m of arm26_paths.csv (measured 3e-13 m; the
    geodesic was 0.024 mm off)."""
    model = load_model(imported / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(imported / "muscles.toml").subset(SINGLE_WRAPS))
    ref = read_table(OPENSIM_EXPECTED / "arm26_paths.csv")
    q = model.q_from_joint_angles({"r_shoulder_elev": ref["r_shoulder_elev_rad"],
                                   "r_elbow_flex": ref["r_elbow_flex_rad"]})
    length = paths.kinematics(q).length
    for m, name in enumerate(paths.names):
        assert np.max(np.abs(length[:, m] - ref[f"{name}_length"])) < 1e-9, name


def test_single_wrap_moment_arms_are_minus_the_derivative_of_opensims_length(imported):
    """Over elbow 0–130° in 5° steps, ours within 1e-8 m of −∂L/∂θ of OpenSim's own length (central differences of
    1e-6 rad run here). OpenSim's computeMomentArm holds its tangent points fixed on the cylinder, which is not
    −∂L/∂θ since its tangent points are not stationary: 0.154 mm off for BRA at 0°, as the test measures."""
    osim = pytest.importorskip("opensim")
    om = osim.Model(str(ARM))
    state = om.initSystem()
    elbow = om.getCoordinateSet().get("r_elbow_flex")
    degrees = np.arange(0.0, 131.0, 5.0)
    h = 1e-6

    def length(name, angle):
        elbow.setValue(state, angle)
        om.realizePosition(state)
        return om.getMuscles().get(name).getGeometryPath().getLength(state)

    model = load_model(imported / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(imported / "muscles.toml").subset(SINGLE_WRAPS))
    q = model.q_from_joint_angles({"r_shoulder_elev": np.zeros(len(degrees)), "r_elbow_flex": np.radians(degrees)})
    arms = paths.moment_arms(q, "r_elbow_flex")
    inconsistency = 0.0
    for m, name in enumerate(paths.names):
        derivative, reported = [], []
        for e in np.radians(degrees):
            derivative.append(-(length(name, e + h) - length(name, e - h)) / (2 * h))
            length(name, e)
            reported.append(om.getMuscles().get(name).getGeometryPath().computeMomentArm(state, elbow))
        assert np.max(np.abs(arms[:, m] - derivative)) < 1e-8, name
        inconsistency = max(inconsistency, np.max(np.abs(np.array(reported) - derivative)))
    assert inconsistency == pytest.approx(1.54e-4, abs=5e-6)


def test_brachialis_changes_side_of_the_tri_cylinder_once():
    """Elbow −1.9531…−1.9529° in 1e-8° steps, where BRA's segment passes the cylinder's axis and its single wrap
    changes side: the moment arm changes sign once, from −19.85 to +15.27 mm, and stays within 0.7 mm of those
    (measured 0.17 mm; OpenSim's apex plane is degenerate there, and the exact derivative of its heights reached
    24 m and changed sign 11 times)."""
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(ROBOTS / "arm26" / "muscles_wrapped.toml").subset(["BRA"]))
    degrees = np.linspace(-1.9531, -1.9529, 20001)
    q = model.q_from_joint_angles({"r_shoulder_elev": np.zeros(len(degrees)), "r_elbow_flex": np.radians(degrees)})
    arms = paths.moment_arms(q, "r_elbow_flex")[:, 0]
    assert np.count_nonzero(np.diff(np.sign(arms))) == 1
    assert -0.0205 < arms.min() and arms.max() < 0.0160                   # [m]


def test_trilong_length_has_no_step_where_the_glenoid_cylinder_starts_wrapping():
    """Shoulder 46.3–47.3° in 0.001° steps (elbow 0°): OpenSim's end rule applies to its tangent points before
    its tangency iterations, so no step there (ours had 1.94 mm at 46.81° from applying it to the geodesic's);
    measured 5e-7 m, the steps elsewhere, as OpenSim's."""
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(ROBOTS / "arm26" / "muscles_wrapped.toml").subset(["TRIlong"]))
    degrees = np.arange(46.3, 47.3, 0.001)
    q = model.q_from_joint_angles({"r_shoulder_elev": np.radians(degrees), "r_elbow_flex": np.zeros(len(degrees))})
    steps = np.abs(np.diff(paths.kinematics(q).length[:, 0]))
    assert steps.max() < 2 * np.median(steps)


def edited_arm26(folder, edit):
    """arm26.osim with ``edit`` applied to its XML tree, written into ``folder``: the imported limb's reader."""
    tree = ET.parse(ARM)
    edit(tree.getroot())
    tree.write(folder / "arm26.osim")
    return read_osim(folder / "arm26.osim")


def test_path_wrap_range_is_renumbered_on_the_imported_points(tmp_path):
    """The TRI wraps' range set to [1, 2]: the first segment of TRIlat's five points, BRA's whole two-point path."""
    def first_segment(root):
        for w in root.iter("PathWrap"):
            if w.findtext("wrap_object") == "TRI":
                w.find("range").text = "1 2"

    limb = import_limb(edited_arm26(tmp_path, first_segment), BODIES, ["TRIlat", "BRA"])
    assert limb.muscle_set["TRIlat"].wraps[0].range == (1, 2)
    assert limb.muscle_set["BRA"].wraps[0].range is None


def test_inactive_wrap_object_is_left_out_with_a_note(tmp_path):
    def inactive(root):
        next(el for el in root.iter("WrapCylinder") if el.get("name") == "TRI").find("active").text = "false"

    limb = import_limb(edited_arm26(tmp_path, inactive), BODIES, ["BRA"])
    assert limb.muscle_set["BRA"].wraps == () and limb.muscle_set.surfaces == ()
    assert "BRA: wrap over TRI left out (inactive in the model)" in limb.notes


JOINTS = ("r_shoulder_elev", "r_elbow_flex")


def ours_and_opensims(imported, muscle, grid):
    """(our lengths and moment arms about :data:`JOINTS`, OpenSim's: getLength and computeMomentArm), (n, 3) each
    [m], of ``muscle`` at the (shoulder, elbow) angles ``grid`` (n, 2) [rad]; OpenSim 4.6 run here on arm26.osim."""
    osim = pytest.importorskip("opensim")
    om = osim.Model(str(ARM))
    state = om.initSystem()
    coordinates = [om.getCoordinateSet().get(c) for c in JOINTS]
    path = om.getMuscles().get(muscle).getGeometryPath()
    expected = []
    for values in grid:
        for c, v in zip(coordinates, values):
            c.setValue(state, v)
        om.realizePosition(state)
        expected.append([path.getLength(state)] + [path.computeMomentArm(state, c) for c in coordinates])
    model = load_model(imported / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(imported / "muscles.toml").subset([muscle]))
    q = model.q_from_joint_angles({JOINTS[0]: grid[:, 0], JOINTS[1]: grid[:, 1]})
    kin = paths.kinematics(q)
    ours = np.column_stack([kin.length[:, 0]] + [paths.moment_arms(q, joint, kin)[:, 0] for joint in JOINTS])
    return ours, np.array(expected)


def test_shoulder_ellipsoid_matches_opensim_over_the_shoulder_range(imported):
    """BIClong over its humeral-head ellipsoid (quadrant −y), shoulder −85…180°, elbow 0–130°, against OpenSim
    4.6 run here: length within 0.1 mm, shoulder and elbow moment arms within 0.5 mm."""
    grid = np.radians([(s, e) for s in range(-85, 181, 5) for e in (0, 65, 130)])
    ours, opensim = ours_and_opensims(imported, "BIClong", grid)
    assert np.max(np.abs(ours[:, 0] - opensim[:, 0])) < 1e-4
    for k, joint in enumerate(JOINTS):
        assert np.max(np.abs(ours[:, 1 + k] - opensim[:, 1 + k])) < 5e-4, joint


def test_trilong_matches_opensim_below_45_degrees_of_elevation(imported):
    """TRIlong's three wraps, shoulder −85…40°, elbow 0–130°, against OpenSim 4.6 run here: length within 1e-7 m
    and moment arms within 1e-5 m (measured 1.1e-8 and 8.8e-7 m). Above 45° its two shoulder wraps act on one
    segment and OpenSim's getLength adds its straight parts to stale tangent points (docs/osim_import.md): up
    to 4.4 mm there, not reproduced."""
    grid = np.radians([(s, e) for s in range(-85, 41, 5) for e in (0, 65, 130)])
    ours, opensim = ours_and_opensims(imported, "TRIlong", grid)
    assert np.max(np.abs(ours[:, 0] - opensim[:, 0])) < 1e-7
    for k, joint in enumerate(JOINTS):
        assert np.max(np.abs(ours[:, 1 + k] - opensim[:, 1 + k])) < 1e-5, joint


def test_committed_wrapped_arm26_muscle_set_is_what_the_command_writes(imported):
    """robots/arm26/muscles_wrapped.toml (robots/arm26/README.md gives the command; its URDF is arm26.urdf's)."""
    assert (ROBOTS / "arm26" / "muscles_wrapped.toml").read_text() == (imported / "muscles.toml").read_text()
