"""The viewer without a browser: a results folder's tables, the meshcat commands of live
playback, and the standalone page's export."""

from __future__ import annotations

import dataclasses
import json
import os

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.io.osim.geometry import read_vtp
from pipeline.io.scene import BodyTrack, Ellipsoid, read_scene, write_scene
from pipeline.io.tables import read_table
from pipeline.multibody.natural_coordinates import load_model
from pipeline.studies.scenes import model_scene
from pipeline.viewer.meshcat_live import (
    arrow_matrices,
    camera_commands,
    frame_commands,
    play,
    scene_bounds,
    segment_matrices,
    setup_commands,
    value_color,
)
from pipeline.viewer.page import export_html, page_data
from pipeline.viewer.results import muscle_values, result_tables
from tests.conftest import GAIT2392, ROBOTS
from tests.synthetic_results import FORE, UPPER, synthetic_results, synthetic_scene, timeseries_results


class Recorder:
    """A meshcat window stand-in: keeps the lowered commands."""

    def __init__(self):
        self.sent = []

    def send(self, command):
        self.sent.append(command.lower())


# --------------------------------------------------------------------------- tables

def test_result_tables_return_columns_and_units_of_write_csv(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=21)
    tab = result_tables(folder)["muscles"]
    t = np.linspace(0, 2, 21)
    np.testing.assert_allclose(tab["time"], t, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tab.columns["BIC.activation"], 0.5 - 0.45 * np.cos(np.pi * t), atol=1e-15)
    assert tab.units["BIC.force"] == "N" and tab.units["TRI.velocity"] == "m/s"


def test_muscle_values_interpolates_table_onto_scene_frames(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=21)
    scene = dataclasses.replace(read_scene(folder), time=np.linspace(0.05, 1.95, 7))   # between table rows
    tab = read_table(folder / "muscles.csv")
    vals = muscle_values(scene, [tab], "TRI")      # no such quantity
    assert np.isnan(vals).all()
    vals = muscle_values(scene, [tab], "activation")
    np.testing.assert_allclose(vals[:, 1], 0.05 + 0.2 * scene.time, atol=1e-12)   # linear: exact


def test_value_color_maps_activation_blue_to_red_and_rc_red_to_green():
    c = value_color([0.0, 1.0, np.nan])
    assert c[0, 2] > 0.9 > c[0, 0] and c[1, 0] > 0.9 > c[1, 2]
    np.testing.assert_allclose(c[2], 0.6)
    r = value_color([0.0, 1.0], "RC")
    assert r[0, 0] > 0.8 > r[0, 1] and r[1, 1] > 0.7 > r[1, 0]


# --------------------------------------------------------------------------- meshcat scene

def test_segment_matrices_map_unit_cylinder_ends_onto_segment_with_radius():
    rng = np.random.default_rng(1)
    p, q = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    T = segment_matrices(p, q, 0.004)
    ends = T @ np.array([[0, -0.5, 0, 1], [0, 0.5, 0, 1]]).T          # (20, 4, 2)
    np.testing.assert_allclose(ends[:, :3, 0], p, atol=1e-12)
    np.testing.assert_allclose(ends[:, :3, 1], q, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(T[:, :3, 0], axis=1), 0.004, rtol=1e-12)
    np.testing.assert_allclose(np.einsum("ni,ni->n", T[:, :3, 0], T[:, :3, 1]), 0, atol=1e-12)


def test_arrow_tip_lands_at_origin_plus_scaled_vector():
    o, v = np.array([[0.1, 0.2, 0.3]]), np.array([[0.0, 3.0, -4.0]])
    shaft, head = arrow_matrices(o, v, 0.01, 0.004)
    tip = head[0] @ [0, 0.5, 0, 1]
    np.testing.assert_allclose(tip[:3], o[0] + 0.01 * v[0], atol=1e-12)
    np.testing.assert_allclose(shaft[0] @ [0, -0.5, 0, 1], [*o[0], 1], atol=1e-12)


def test_setup_commands_build_every_shape_segment_and_arrow(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=21)
    window = Recorder()
    for cmd in setup_commands(read_scene(folder), folder):
        window.send(cmd)
    objects = {c["path"] for c in window.sent if c["type"] == "set_object"}
    assert "/meshcat/natmus/bodies/arm/0/shaft" in objects
    assert {"/meshcat/natmus/bodies/forearm/0/end_b", "/meshcat/natmus/bodies/forearm/1/sphere"} <= objects
    assert {"/meshcat/natmus/muscles/BIC/0", "/meshcat/natmus/muscles/BIC/1"} <= objects   # max 3 points
    assert "/meshcat/natmus/muscles/TRI/1" not in objects
    assert {"/meshcat/natmus/arrows/load/shaft", "/meshcat/natmus/arrows/load/head"} <= objects
    shaft = next(c for c in window.sent if c["type"] == "set_object"
                 and c["path"].endswith("arm/0/shaft"))
    assert shaft["object"]["geometries"][0]["height"] == pytest.approx(UPPER)


def test_live_view_draws_an_ellipsoid_as_the_scaled_sphere_at_its_pose(tmp_path):
    t, bodies, muscles, arrows = synthetic_scene(5)
    origin = np.eye(4)
    origin[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    origin[:3, 3] = (0.0, 0.0, -0.1)
    forearm = bodies[1]
    bodies[1] = BodyTrack(forearm.name, forearm.shapes + [Ellipsoid((0.05, 0.02, 0.03), origin, opacity=0.35)],
                          forearm.transforms)
    write_scene(tmp_path, t, bodies, muscles, arrows)
    sent = [c.lower() for c in setup_commands(read_scene(tmp_path), tmp_path)]
    path = "/meshcat/natmus/bodies/forearm/2/ellipsoid"
    shape = next(c for c in sent if c["type"] == "set_object" and c["path"] == path)
    np.testing.assert_allclose(np.reshape(shape["object"]["object"]["matrix"], (4, 4)),
                               np.diag([0.05, 0.02, 0.03, 1.0]), atol=1e-12)
    assert shape["object"]["materials"][0]["opacity"] == 0.35
    pose = next(c for c in sent if c["type"] == "set_transform" and c["path"] == path)
    np.testing.assert_allclose(np.reshape(pose["matrix"], (4, 4)).T, origin, atol=1e-6)


def test_frame_commands_pose_bodies_and_lay_segments_on_via_points(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=41)
    scene = read_scene(folder)
    i = 20                                          # t = 1 s, q = 2 rad: BIC lost its via point
    assert len(scene.muscles[0].points[i]) == 2
    window = Recorder()
    colors = value_color(muscle_values(scene, result_tables(folder).values(), "activation"))
    for cmd in frame_commands(scene, i, colors[i]):
        window.send(cmd)
    by_path = {}
    for c in window.sent:
        by_path.setdefault(c["path"], []).append(c)
    fore = np.array(by_path["/meshcat/natmus/bodies/forearm"][0]["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(fore, scene.bodies[1].transforms[i], atol=1e-12)
    seg0 = np.array(by_path["/meshcat/natmus/muscles/BIC/0"][0]["matrix"]).reshape(4, 4).T
    pts = scene.muscles[0].points[i]
    np.testing.assert_allclose((seg0 @ [0, 0.5, 0, 1])[:3], pts[1], atol=1e-12)
    seg1 = np.array(by_path["/meshcat/natmus/muscles/BIC/1"][0]["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(seg1[:3, :3], 0)                                # hidden
    color = by_path["/meshcat/natmus/muscles/BIC"][0]
    assert color["property"] == "color"
    np.testing.assert_allclose(color["value"][:3], colors[i, 0])


def test_play_sends_every_frame_once_and_ends_on_the_last(tmp_path):
    scene = read_scene(synthetic_results(tmp_path / "r", n=11))
    window, naps = Recorder(), []
    assert play(window, scene, sleep=naps.append, speed=1e6) == 11
    last = Recorder()
    for cmd in frame_commands(scene, 10):
        last.send(cmd)
    assert window.sent[-len(last.sent):] == last.sent


# --------------------------------------------------------------------------- page export

def test_export_html_inlines_everything_and_needs_no_network(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=21)
    assert main(["-q", "export-html", str(folder)]) == 0
    html = (folder / "viewer.html").read_text()
    assert "MeshCat" in html and "natmus-data" in html
    assert "<script src" not in html.lower() and "<link" not in html.lower()
    data = json.loads(html.split('id="natmus-data">')[1].split("</script>")[0])
    assert data["scene"]["muscles"][1]["name"] == "TRI"
    assert data["tables"][0]["items"] == ["BIC", "TRI"] and "RC" in data["tables"][0]["quantities"]


def test_page_and_live_view_draw_the_imported_legs_bones(tmp_path):
    """robots/lower_limb's bone meshes reach the page (vertices scaled by the model's factors, in the body
    frame) and meshcat (one triangle mesh per bone)."""
    model = load_model(ROBOTS / "lower_limb" / "lower_limb.urdf")
    q = model.q_from_joint_angles({"knee_angle_r": np.linspace(-1.0, 0.0, 3)})
    bodies, _, _ = model_scene(model, q)
    write_scene(tmp_path, np.arange(3.0), bodies, [], [], title="leg", up="y")
    meshes = page_data(tmp_path)["meshes"]
    assert sorted(meshes) == ["calcn_r/0", "femur_r/0", "ground/0", "pelvis/0", "pelvis/1", "pelvis/2", "talus_r/0",
                              "tibia_r/0", "tibia_r/1", "toes_r/0"]
    vertices, triangles = read_vtp(GAIT2392 / "Geometry" / "tibia_r.vtp")
    page_vertices = np.reshape(meshes["tibia_r/0"]["vertices"], (-1, 3))            # rounded to 1e-5 m
    assert np.abs(page_vertices - 0.988523 * vertices).max() <= 0.5e-5
    assert meshes["tibia_r/0"]["faces"] == triangles.reshape(-1).tolist()
    objects = [c.lower() for c in setup_commands(read_scene(tmp_path), tmp_path) if c.lower()["type"] == "set_object"]
    assert sum(o["object"]["geometries"][0]["type"] == "BufferGeometry" for o in objects) == 10


def test_timeseries_only_folder_gets_a_page_without_3d(tmp_path):
    folder = timeseries_results(tmp_path / "iso")
    data = page_data(folder)
    assert data["scene"] is None
    assert data["tables"][0]["items"] == ["activation", "MA", "RC"]
    out = export_html(folder, tmp_path / "page.html")
    assert len(out.read_text()) < 200_000                           # meshcat's bundle left out


def test_export_html_of_empty_folder_is_an_input_error(tmp_path, capsys):
    assert main(["export-html", str(tmp_path)]) == 2
    assert "nothing to show" in capsys.readouterr().err


def test_export_html_of_a_corrupted_scene_is_one_line_and_writes_no_page(tmp_path, capsys):
    folder = synthetic_results(tmp_path / "r", n=11)
    text = (folder / "scene.json").read_text()
    (folder / "scene.json").write_text(text[:200])
    assert main(["export-html", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scene.json: invalid JSON" in err
    assert sorted(p.name for p in folder.iterdir()) == ["muscles.csv", "scene.json", "summary.json"]


def test_export_html_to_a_folder_is_refused_and_leaves_nothing(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=11)
    target = tmp_path / "pages"
    target.mkdir()
    with pytest.raises(InputError, match="is a folder"):
        export_html(folder, target)
    assert list(target.iterdir()) == [] and not list(tmp_path.glob(".*partial"))


def test_exported_page_is_readable_by_others_under_the_usual_umask(tmp_path):
    folder = synthetic_results(tmp_path / "r", n=11)
    old = os.umask(0o022)
    try:
        out = export_html(folder)
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o644
    assert not list(folder.glob(".*partial"))


def test_play_sends_a_muscle_color_only_when_it_changes(tmp_path):
    scene = read_scene(synthetic_results(tmp_path / "r", n=11))
    window = Recorder()
    colors = np.tile(value_color([0.2, 0.7]), (11, 1, 1))        # constant over time
    play(window, scene, colors, sleep=lambda s: None, speed=1e6)
    props = [c["path"] for c in window.sent if c["type"] == "set_property"]
    assert sorted(props) == ["/meshcat/natmus/muscles/BIC", "/meshcat/natmus/muscles/TRI"]


def test_camera_commands_move_the_scene_center_to_the_orbit_origin(tmp_path):
    scene = read_scene(synthetic_results(tmp_path / "r", n=21))
    lo, hi = scene_bounds(scene)
    pts = np.concatenate([np.concatenate(m.points) for m in scene.muscles])
    assert np.all(pts >= lo - 1e-12) and np.all(pts <= hi + 1e-12)
    assert lo[2] == pytest.approx(-(UPPER + FORE + 0.06), abs=1e-4)   # hanging hand sphere
    root = next(c.lower() for c in camera_commands(scene) if c.lower()["path"] == "/meshcat/natmus")
    T = np.array(root["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(T @ [*(0.5 * (lo + hi)), 1], [0, 0, 0, 1], atol=1e-12)
