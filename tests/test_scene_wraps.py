"""The scene of a study whose muscles wrap (pipeline.studies.scenes): the wrapping surfaces drawn translucent in
their links, each wrapped path drawn along its arcs on them; a muscle set without surfaces draws as before."""

import json

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.io.scene import BONE_COLOR, read_scene
from pipeline.io.tables import read_table
from pipeline.multibody.rotations import body_fixed_rotation, matrices_from_quaternions
from pipeline.musculoskeletal.muscle_set import load_muscle_set
from pipeline.musculoskeletal.wrapping import nearest_on_ellipsoid
from pipeline.studies.inverse import build, solve
from pipeline.studies.scenes import SURFACE_OPACITY, drawn_path_points, surface_shapes, write_model_scene
from pipeline.studies.study_file import load_study
from tests.conftest import ROBOTS

ARM26 = ROBOTS / "arm26"
ROUNDING = 1e-5                      # [m] scene.json's lengths


def short_study(folder, name: str, end: float = 0.05):
    """``robots/arm26/<name>.toml`` ending at ``end`` [s], written into ``folder`` with its files' absolute paths."""
    text = (ARM26 / f"{name}.toml").read_text().replace("end = 100.0", f"end = {end}")
    for key in ("urdf", "muscles"):
        line = next(x for x in text.splitlines() if x.startswith(f"{key} = "))
        text = text.replace(line, f'{key} = "{ARM26 / line.split(chr(34))[1]}"')
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def wrapped_hold(tmp_path_factory):
    folder = tmp_path_factory.mktemp("wrapped_hold")
    assert main(["-q", "run", str(short_study(folder, "hold_150N_wrapped")), "--out", str(folder / "out"),
                 "--plots", "none"]) == 0
    return folder / "out"


def test_scene_draws_each_wrapping_surface_translucent_in_its_link(wrapped_hold):
    doc = json.loads((wrapped_hold / "scene.json").read_text())
    shapes = {b["name"]: [s for s in b["shapes"] if s["opacity"] < 1] for b in doc["bodies"]}
    surfaces = load_muscle_set(ARM26 / "muscles_hold_wrapped.toml").surfaces
    assert {s.name: s.kind for s in surfaces} == {"TRI": "cylinder", "TRIlonghh": "ellipsoid",
                                                  "TRIlongglen": "cylinder", "BIClonghh": "ellipsoid"}
    assert sorted(s["type"] for s in shapes["r_humerus"]) == ["cylinder", "ellipsoid", "ellipsoid"]
    assert [s["type"] for s in shapes["base"]] == ["cylinder"]
    for s in surfaces:
        R = body_fixed_rotation("xyz", s.rotation)
        drawn = [d for d in shapes[s.link] if d["type"] == s.kind and
                 np.allclose(0.5 * (np.add(d["a"], d["b"])) if s.kind == "cylinder" else d["position"], s.xyz,
                             atol=ROUNDING)]
        assert len(drawn) == 1, s.name
        d = drawn[0]
        assert d["opacity"] == SURFACE_OPACITY and d["color"] != BONE_COLOR
        if s.kind == "cylinder":
            axis = np.subtract(d["b"], d["a"])
            assert np.linalg.norm(axis) == pytest.approx(s.length, abs=2 * ROUNDING)
            np.testing.assert_allclose(axis / np.linalg.norm(axis), R[:, 2], atol=1e-3)
            assert d["radius"] == pytest.approx(s.radius, abs=ROUNDING)
        else:
            np.testing.assert_allclose(d["semi_axes"], s.dimensions, atol=ROUNDING)
            np.testing.assert_allclose(matrices_from_quaternions(np.array(d["quaternion"]))[0], R, atol=1e-5)


def test_wrapped_paths_are_drawn_as_long_as_the_paths_are(wrapped_hold):
    """The drawn polyline of every muscle is its path length to the scene's rounding (10 µm a point): with the
    arcs drawn as chords BIClong's would be 0.7 mm short, the triceps' 0.04–0.05 mm."""
    scene = read_scene(wrapped_hold)
    table = read_table(wrapped_hold / "muscles.csv")
    for m in scene.muscles:
        drawn = np.array([np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in m.points])
        assert np.abs(drawn - np.asarray(table[f"{m.name}.path_length"])).max() < 3e-5, m.name


def test_arc_points_lie_on_their_surface_between_the_tangent_points(wrapped_hold):
    """In the humerus's frame, BIClong's drawn path holds 8 consecutive points on BIClonghh's ellipsoid (its arc,
    tangent points included) and the triceps' 8 on the TRI cylinder, to the scene's rounding."""
    scene = read_scene(wrapped_hold)
    humerus = next(b for b in scene.bodies if b.name == "r_humerus").transforms[0]
    surfaces = {s.name: s for s in load_muscle_set(ARM26 / "muscles_hold_wrapped.toml").surfaces}
    for muscle, name in (("BIClong", "BIClonghh"), ("TRIlong", "TRI"), ("TRIlat", "TRI"), ("TRImed", "TRI")):
        s = surfaces[name]
        points = next(m for m in scene.muscles if m.name == muscle).points[0]
        R = body_fixed_rotation("xyz", s.rotation)
        local = (points - humerus[:3, 3]) @ humerus[:3, :3] @ R - np.asarray(s.xyz) @ R   # the surface's frame
        if s.kind == "cylinder":
            gap = np.abs(np.hypot(local[:, 0], local[:, 1]) - s.radius)
        else:
            gap = np.linalg.norm(nearest_on_ellipsoid(local, np.asarray(s.dimensions)) - local, axis=1)
        on = np.flatnonzero(gap < 3 * ROUNDING)
        assert len(on) == 8 and np.all(np.diff(on) == 1), (muscle, gap)


def test_a_muscle_set_without_surfaces_draws_the_scene_it_drew_before(tmp_path):
    """The via-point hold: passing its muscle set (no surfaces) changes no byte of scene.json."""
    setup = build(load_study(short_study(tmp_path, "hold_150N")))
    assert not setup.muscle_set.surfaces and surface_shapes(setup.muscle_set) == {}
    run = solve(setup)
    points = run.path_kinematics.points
    assert drawn_path_points(setup.model, setup.muscle_set, run.kinematics.q, points) is points
    written = []
    for k, muscle_set in enumerate((None, setup.muscle_set)):
        out = tmp_path / str(k)
        out.mkdir()
        write_model_scene(out, "hold", setup.model, run.kinematics.time, run.kinematics.q, setup.loads, setup.names,
                          points, muscle_set=muscle_set)
        written.append((out / "scene.json").read_bytes())
    assert written[0] == written[1]
