"""A torus in the scene (pipeline.io.scene.Torus): its JSON round trip, the live meshcat view's mesh of it, the
standalone page's three.js torus, and the torus a study's scene draws for a torus surface with the wrapped paths
along their arcs on it."""

import json

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.io.scene import BodyTrack, Torus, read_scene, write_scene
from pipeline.multibody.natural_coordinates import load_model
from pipeline.multibody.rotations import body_fixed_rotation
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.studies.scenes import drawn_path_points, surface_shapes
from pipeline.viewer.meshcat_live import setup_commands, torus_mesh
from tests.conftest import ROBOTS
from tests.synthetic_results import synthetic_scene
from tests.test_wrapped_paths import arm26_set, elbow_sweep
from tests.test_wrapped_paths_torus import INNER, OUTER, TORUS, WRAPPED


def turned_origin():
    origin = np.eye(4)
    origin[:3, :3] = body_fixed_rotation("xyz", [-np.pi / 2, 0.3, 0.0])
    origin[:3, 3] = (-0.0272, -0.2919, -0.0069)
    return origin


def test_torus_radii_and_pose_round_trip_to_rounding(tmp_path):
    origin = turned_origin()
    shape = Torus(INNER, OUTER, origin, color="#4a90d9", opacity=0.35)
    path = write_scene(tmp_path, [0.0, 1.0], [BodyTrack("humerus", shape, np.tile(np.eye(4), (2, 1, 1)))])
    entry = json.loads(path.read_text())["bodies"][0]["shapes"][0]
    assert (entry["type"], entry["inner_radius"], entry["outer_radius"]) == ("torus", INNER, OUTER)
    (back,) = read_scene(tmp_path).bodies[0].shapes
    assert (back.kind, back.inner_radius, back.outer_radius, back.opacity) == ("torus", INNER, OUTER, 0.35)
    np.testing.assert_allclose(back.origin, origin, atol=5e-6)


def test_write_scene_rejects_a_torus_whose_tube_is_not_thinner_than_its_circle(tmp_path):
    body = BodyTrack("humerus", Torus(0.03, 0.03), np.tile(np.eye(4), (2, 1, 1)))
    with pytest.raises(InputError, match=r"bodies\[humerus\].shape: needs 0 < inner_radius < outer_radius"):
        write_scene(tmp_path, [0.0, 1.0], [body])


def test_torus_mesh_lies_on_the_torus_and_closes():
    vertices, faces = torus_mesh(INNER, OUTER)
    tube = np.hypot(np.hypot(vertices[:, 0], vertices[:, 1]) - OUTER, vertices[:, 2])
    assert np.max(np.abs(tube - INNER)) < 1e-15
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()                                    # closed: every edge shared by two triangles
    assert len(vertices) - len(counts) + len(faces) == 0          # Euler characteristic of a torus


def test_live_view_draws_a_torus_as_its_mesh_at_its_pose(tmp_path):
    t, bodies, muscles, arrows = synthetic_scene(5)
    origin = turned_origin()
    forearm = bodies[1]
    bodies[1] = BodyTrack(forearm.name, forearm.shapes + [Torus(INNER, OUTER, origin, opacity=0.35)],
                          forearm.transforms)
    write_scene(tmp_path, t, bodies, muscles, arrows)
    sent = [c.lower() for c in setup_commands(read_scene(tmp_path), tmp_path)]
    path = "/meshcat/natmus/bodies/forearm/2/torus"
    shape = next(c for c in sent if c["type"] == "set_object" and c["path"] == path)
    packed = shape["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]     # float32, msgpack
    vertices = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(vertices, torus_mesh(INNER, OUTER)[0], atol=1e-7)
    pose = next(c for c in sent if c["type"] == "set_transform" and c["path"] == path)
    np.testing.assert_allclose(np.reshape(pose["matrix"], (4, 4)).T, origin, atol=1e-5)


def test_study_scene_draws_the_torus_surface_and_the_paths_along_its_tube():
    """The torus surface becomes a translucent Torus in its link; the triceps' drawn paths pass through their
    tangent points along the helix on OpenSim's cylinder, on the tube, and are as long as the computed paths to
    the polyline's error (8 points per arc)."""
    model = load_model(ROBOTS / "arm26" / "arm26.urdf")
    muscle_set = arm26_set(TORUS, WRAPPED)
    (shape,) = surface_shapes(muscle_set)["r_humerus"]
    assert (shape.kind, shape.inner_radius, shape.outer_radius) == ("torus", INNER, OUTER)
    paths = MusclePaths(model, muscle_set)
    q = elbow_sweep(model, np.array([90.0, 120.0]))
    kin = paths.kinematics(q)
    drawn = drawn_path_points(model, muscle_set, q, kin.points, kin.arcs)
    m = paths.names.index("TRIlat")
    for f in range(len(q)):
        assert len(kin.arcs[m][f]) == 1
        extra = len(drawn[m][f]) - len(kin.points[m][f])
        assert extra == 6                                          # the arc's inner points
        length = np.linalg.norm(np.diff(drawn[m][f], axis=0), axis=1).sum()
        assert abs(length - kin.length[f, m]) < 3e-5
        T = np.asarray(model.link_transform(q[f], "r_humerus")).reshape(4, 4) @ shape.origin    # torus → ground
        i = kin.arcs[m][f][0][0]
        inner = drawn[m][f][i + 1:i + 7]
        local = (np.linalg.inv(T) @ np.c_[inner, np.ones(len(inner))].T).T[:, :3]
        tube = np.hypot(np.hypot(local[:, 0], local[:, 1]) - OUTER, local[:, 2])
        assert np.max(tube) < INNER + 1e-9                         # on or inside the tube (the cylinder is tangent)
