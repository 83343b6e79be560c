"""import-osim with a WrapTorus: arm26 with a torus on the humerus that the triceps pass through (the test surface of
tests/test_wrapped_paths_torus.py), imported as a surface of the muscle set and written back out, and its paths
against OpenSim 4.6 run here (skipped without it)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.io.osim.command import import_files
from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from tests.conftest import ROBOTS
from tests.test_wrapped_paths_torus import INNER, OUTER, TORUS, WRAPPED

ARM = ROBOTS / "arm26" / "arm26.osim"
BODIES = ["base", "r_humerus", "r_ulna_radius_hand"]


def arm26_with_torus(folder, inner=INNER, outer=OUTER):
    """arm26.osim with the WrapTorus TOR on r_humerus, the triceps' PathWraps replaced by one over it: its path."""
    tree = ET.parse(ARM)
    root = tree.getroot()
    humerus = next(b for b in root.iter("Body") if b.get("name") == "r_humerus")
    torus = ET.SubElement(humerus.find("WrapObjectSet/objects"), "WrapTorus", name="TOR")
    for tag, text in (("xyz_body_rotation", " ".join(map(repr, TORUS["rotation"]))),
                      ("translation", " ".join(map(repr, TORUS["xyz"]))), ("quadrant", "all"),
                      ("inner_radius", repr(inner)), ("outer_radius", repr(outer))):
        ET.SubElement(torus, tag).text = text
    for muscle in root.iter("Thelen2003Muscle"):
        if muscle.get("name") in WRAPPED:
            wraps = muscle.find("GeometryPath/PathWrapSet/objects")
            for w in list(wraps):
                wraps.remove(w)
            wrap = ET.SubElement(wraps, "PathWrap", name="torus")
            for tag, text in (("wrap_object", "TOR"), ("method", "hybrid"), ("range", "-1 -1")):
                ET.SubElement(wrap, tag).text = text
    tree.write(folder / "arm26_torus.osim")
    return folder / "arm26_torus.osim"


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("arm26_torus")
    osim_file = arm26_with_torus(folder)
    import_files(osim_file, BODIES, list(WRAPPED), folder / "arm")
    return osim_file, folder / "arm"


def test_wrap_torus_becomes_a_torus_surface_written_back_out(imported):
    _, out = imported
    muscles = load_muscle_set(out / "muscles.toml")
    assert [(s.name, s.kind) for s in muscles.surfaces] == [("TOR", "torus")]
    s = muscles.surfaces[0]
    assert (s.link, s.quadrant) == ("r_humerus", "all")
    assert (s.xyz, s.rotation) == (tuple(TORUS["xyz"]), tuple(TORUS["rotation"]))
    assert (s.inner_radius, s.outer_radius) == (INNER, OUTER)
    assert all([w.surface for w in muscles[name].wraps] == ["TOR"] for name in WRAPPED)
    assert 'kind = "torus"' in (out / "muscles.toml").read_text()


@pytest.mark.parametrize("inner, outer", [(0.03, 0.03), (0.04, 0.03), (0.0, 0.03)])
def test_torus_radii_opensim_refuses_are_refused_naming_the_object(tmp_path, inner, outer):
    with pytest.raises(InputError, match="bodyset/r_humerus/TOR: inner_radius .* are not 0 < inner < outer"):
        import_files(arm26_with_torus(tmp_path, inner, outer), BODIES, list(WRAPPED), tmp_path / "arm")


def test_torus_paths_match_opensim(imported):
    """The triceps through the torus, shoulder 0–90°, elbow 0–130°, against OpenSim 4.6: lengths within 0.1 mm and
    moment arms within 0.5 mm (the issue's aims; measured 0.4 µm and 0.064 mm). OpenSim's computeMomentArm applies
    the tension along the path with the cylinder held still, so it lacks the cylinder's turning that ours holds:
    against OpenSim's own −∂L/∂θ (central differences of its lengths) ours agree within 2 µm."""
    osim = pytest.importorskip("opensim")
    osim_file, out = imported
    om = osim.Model(str(osim_file))
    state = om.initSystem()
    shoulder, elbow = (om.getCoordinateSet().get(c) for c in ("r_shoulder_elev", "r_elbow_flex"))
    grid = np.radians([(s, e) for s in (0, 30, 60, 90) for e in range(0, 131, 2)])
    paths_osim = [om.getMuscles().get(name).getGeometryPath() for name in WRAPPED]
    h = 1e-5

    def lengths(s, e):
        shoulder.setValue(state, s)
        elbow.setValue(state, e)
        om.realizePosition(state)
        return [p.getLength(state) for p in paths_osim]

    expected = []
    for s, e in grid:
        derivative = (np.array(lengths(s, e + h)) - lengths(s, e - h)) / (2 * h)
        here = lengths(s, e)
        expected.append([here, [p.computeMomentArm(state, elbow) for p in paths_osim], -derivative])
    expected = np.array(expected)                                        # (frames, 3, muscles)
    model = load_model(out / "arm.urdf")
    paths = MusclePaths(model, load_muscle_set(out / "muscles.toml"))
    q = model.q_from_joint_angles({"r_shoulder_elev": grid[:, 0], "r_elbow_flex": grid[:, 1]})
    kin = paths.kinematics(q)
    arms = paths.moment_arms(q, "r_elbow_flex", kin)
    length_error = np.abs(kin.length - expected[:, 0]).max()
    arm_error = np.abs(arms - expected[:, 1]).max()
    derivative_error = np.abs(arms - expected[:, 2]).max()
    print(f"torus against OpenSim: length {length_error:.2g} m, moment arm {arm_error:.2g} m, against OpenSim's "
          f"−∂L/∂θ {derivative_error:.2g} m")
    assert length_error < 1e-4 and arm_error < 5e-4
    assert derivative_error < 2e-6
