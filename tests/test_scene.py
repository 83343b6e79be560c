"""The 3D scene a study writes: URDF visuals where a link has them, simple bones elsewhere."""

from pathlib import Path

import numpy as np
import pytest

from pipeline.io.scene import Box, Capsule, Cylinder, Mesh, Sphere
from pipeline.multibody.natural_coordinates import load_model
from pipeline.studies.scenes import model_scene, visual_shapes
from tests.conftest import DATA, ROBOTS

VISUALS = """
    <visual><origin xyz="0 0 -0.15" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></visual>
    <visual><origin xyz="0 0 -0.3" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry></visual>
"""
HAND = """
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><box size="0.08 0.02 0.1"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://meshes/hand.stl" scale="2 2 2"/></geometry></visual>
"""


@pytest.fixture()
def arm_with_visuals(tmp_path):
    text = (DATA / "two_link_arm.urdf").read_text()
    text = text.replace('<link name="upper">', '<link name="upper">' + VISUALS, 1)
    text = text.replace('<link name="hand">', '<link name="hand">' + HAND, 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    return path


def test_visual_geometry_becomes_shapes_in_the_link_frame(arm_with_visuals):
    shapes = visual_shapes(load_model(arm_with_visuals))
    cyl, sph = shapes["upper"]
    assert isinstance(cyl, Cylinder) and cyl.radius == pytest.approx(0.03)
    assert np.allclose(cyl.a, (0, 0, -0.3)) and np.allclose(cyl.b, (0, 0, 0.0))
    assert isinstance(sph, Sphere) and np.allclose(sph.center, (0, 0, -0.3))
    box, mesh = shapes["hand"]
    assert isinstance(box, Box) and np.allclose(box.size, (0.08, 0.02, 0.1)) and np.allclose(box.center, (0, 0, -0.05))
    assert isinstance(mesh, Mesh) and mesh.path == str(arm_with_visuals.parent / "meshes" / "hand.stl")
    assert mesh.scale == (2.0, 2.0, 2.0)


def test_links_with_visuals_are_drawn_with_them_and_the_others_as_bones(arm_with_visuals):
    model = load_model(arm_with_visuals)
    q = np.stack([model.q_from_joint_angles({"shoulder": a, "elbow": 0.5}) for a in (0.0, 0.4)])
    bodies, _, _ = model_scene(model, q)
    by_name = {b.name: b for b in bodies}
    upper = by_name["upper"].shape
    assert [type(s) for s in upper] == [Cylinder, Sphere]            # no extra bone on a drawn link
    assert any(isinstance(s, Capsule) for s in by_name["lower"].shape)
    T = np.asarray(by_name["upper"].transforms)
    assert T.shape == (2, 4, 4) and not np.allclose(T[0], T[1])      # it moves with the shoulder


def test_the_imported_leg_is_drawn_with_its_bones_and_no_sticks():
    """robots/lower_limb's links carry OpenSim's bone meshes: the scene draws them, and neither sticks nor
    centre-of-mass spheres, not even on the knee's massless frame link (the tibia's body root)."""
    model = load_model(ROBOTS / "lower_limb" / "lower_limb.urdf")
    bodies, _, _ = model_scene(model, model.q_reference()[None])
    shapes = {b.name: b.shapes for b in bodies}
    assert set(shapes) == {"ground", "pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"}
    assert [Path(s.path).name for s in shapes["tibia_r"]] == ["tibia_r.obj", "fibula.obj"]
    assert all(isinstance(s, Mesh) and Path(s.path).is_absolute() and Path(s.path).is_file()
               for link in shapes.values() for s in link)
