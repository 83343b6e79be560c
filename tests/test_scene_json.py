"""The scene.json contract (pipeline.io.scene): what a study writes, what the viewer reads."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.io.scene import BodyTrack, Box, Ellipsoid, Mesh, Sphere, read_scene, write_scene
from pipeline.multibody.rotations import body_fixed_rotation
from tests.synthetic_results import synthetic_results, synthetic_scene


def test_scene_round_trip_keeps_poses_points_and_arrows_to_rounding(tmp_path):
    t, bodies, muscles, arrows = synthetic_scene()
    write_scene(tmp_path, t, bodies, muscles, arrows, title="x", up="z")
    scene = read_scene(tmp_path)
    assert scene.title == "x" and scene.up == "z" and scene.n_frames == len(t)
    np.testing.assert_allclose(scene.time, t, atol=5e-7)
    for b0, b1 in zip(bodies, scene.bodies):
        np.testing.assert_allclose(b1.transforms[:, :3, 3], b0.transforms[:, :3, 3], atol=5e-6)
        np.testing.assert_allclose(b1.transforms[:, :3, :3], b0.transforms[:, :3, :3], atol=3e-6)
        assert [s.kind for s in b1.shapes] == [s.kind for s in b0.shapes]
    for m0, m1 in zip(muscles, scene.muscles):
        assert [len(p) for p in m1.points] == [len(p) for p in m0.points]
        for p0, p1 in zip(m0.points, m1.points):
            np.testing.assert_allclose(p1, p0, atol=5e-6)
    np.testing.assert_allclose(scene.arrows[0].origin, arrows[0].origin, atol=5e-6)
    np.testing.assert_allclose(scene.arrows[0].vector, arrows[0].vector, atol=5e-5)
    assert scene.arrows[0].scale == 0.005


def test_scene_json_varies_muscle_point_count_when_via_point_drops_out(tmp_path):
    t, bodies, muscles, arrows = synthetic_scene()
    doc = json.loads(write_scene(tmp_path, t, bodies, muscles, arrows).read_text())
    counts = {len(p) // 3 for p in doc["muscles"][0]["points"]}
    assert counts == {2, 3}


def test_scene_json_is_compact_rounded_to_ten_micrometres(tmp_path):
    t, bodies, muscles, arrows = synthetic_scene()
    doc = json.loads(write_scene(tmp_path, t, bodies, muscles, arrows).read_text())
    pos = np.array(doc["bodies"][1]["position"])
    np.testing.assert_allclose(pos * 1e5, np.round(pos * 1e5), atol=1e-6)
    # poses as position + quaternion: 7 numbers a frame, not 16
    assert len(doc["bodies"][1]["quaternion"]) == 4 * len(t)


def test_write_scene_rejects_transforms_of_wrong_shape_naming_the_body(tmp_path):
    t, bodies, muscles, arrows = synthetic_scene()
    bodies[1] = dataclasses.replace(bodies[1], transforms=bodies[1].transforms[:-1])
    with pytest.raises(InputError, match=r"bodies\[forearm\]\.transforms"):
        write_scene(tmp_path, t, bodies, muscles, arrows)


def test_read_scene_reports_missing_and_foreign_files(tmp_path):
    with pytest.raises(InputError, match="no scene.json"):
        read_scene(tmp_path)
    (tmp_path / "scene.json").write_text('{"format": "something else"}')
    with pytest.raises(InputError, match="not a natmus scene"):
        read_scene(tmp_path)


def test_read_scene_applies_the_writer_checks_to_shapes(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=11)
    doc = json.loads((folder / "scene.json").read_text())
    doc["bodies"][0]["shapes"][0]["a"] = [0.0, 0.0]
    (folder / "scene.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"scene.json: bodies\[arm\].shape.a: expected 3 finite numbers"):
        read_scene(folder)


def test_mesh_origin_and_shape_colors_round_trip(tmp_path):
    origin = np.eye(4)
    origin[:3, :3] = body_fixed_rotation("zxy", [0.3, -0.2, 1.1])
    origin[:3, 3] = (0.01, -0.02, 0.3)
    shapes = [Mesh("bone.stl", (2.0, 2.0, 2.0), origin, color=(1.0, 0.5, 0.0)),
              Box((0.1, 0.2, 0.3), color="tab:red", opacity=0.5), Sphere(0.02, color="#AABBCC")]
    write_scene(tmp_path, [0.0, 1.0], [BodyTrack("hand", shapes, np.tile(np.eye(4), (2, 1, 1)))])
    mesh, box, sphere = read_scene(tmp_path).bodies[0].shapes
    np.testing.assert_allclose(mesh.origin, origin, atol=1e-15)
    assert (mesh.path, mesh.scale) == ("bone.stl", (2.0, 2.0, 2.0))
    assert (mesh.color, box.color, box.opacity, sphere.color) == ("#ff8000", "#d62728", 0.5, "#aabbcc")


def test_ellipsoid_semi_axes_and_pose_round_trip_to_rounding(tmp_path):
    origin = np.eye(4)
    origin[:3, :3] = body_fixed_rotation("xyz", [3.00162, -0.853466, 2.57419])
    origin[:3, 3] = (-0.0078, -0.0041, -0.0014)
    shape = Ellipsoid((0.035, 0.02, 0.02), origin, color="#4a90d9", opacity=0.35)
    path = write_scene(tmp_path, [0.0, 1.0], [BodyTrack("humerus", shape, np.tile(np.eye(4), (2, 1, 1)))])
    entry = json.loads(path.read_text())["bodies"][0]["shapes"][0]
    assert entry["type"] == "ellipsoid" and entry["semi_axes"] == [0.035, 0.02, 0.02]
    (back,) = read_scene(tmp_path).bodies[0].shapes
    assert back.kind == "ellipsoid" and back.semi_axes == (0.035, 0.02, 0.02)
    assert (back.color, back.opacity) == ("#4a90d9", 0.35)
    np.testing.assert_allclose(back.origin[:3, 3], origin[:3, 3], atol=5e-6)
    np.testing.assert_allclose(back.origin[:3, :3], origin[:3, :3], atol=3e-6)


def test_write_scene_rejects_an_ellipsoid_without_positive_semi_axes(tmp_path):
    body = BodyTrack("humerus", Ellipsoid((0.03, 0.0, 0.02)), np.tile(np.eye(4), (2, 1, 1)))
    with pytest.raises(InputError, match=r"bodies\[humerus\].shape: semi-axes must be > 0"):
        write_scene(tmp_path, [0.0, 1.0], [body])


def test_write_scene_rejects_a_color_naming_the_problem(tmp_path):
    body = BodyTrack("hand", Sphere(0.02, color="no such colour"), np.tile(np.eye(4), (2, 1, 1)))
    with pytest.raises(InputError, match="colour 'no such colour' not understood"):
        write_scene(tmp_path, [0.0, 1.0], [body])
