"""The warnings of `inspect` (pipeline/inspection/checks.py): each fires on a limb built to trigger it
(the guide's two-link arm with one mistake) and on no shipped limb that does not have the property;
what they find on the shipped limbs is pinned here."""

import math
import shutil
from collections import Counter

import numpy as np
import pytest
import trimesh

from pipeline.inspection.checks import FAR_FROM_MESH, KINDS, ZERO_MOMENT_ARM, _sign_changes
from pipeline.inspection.command import inspect_limb
from pipeline.inspection.limb import load_limb
from tests.conftest import ROBOTS

GUIDE = ROBOTS / "two_link_guide"


def _guide_copy(tmp_path, muscles_edit=None, urdf_edit=None):
    folder = tmp_path / "two_link_guide"
    shutil.copytree(GUIDE, folder)
    for name, edit in (("muscles.toml", muscles_edit), ("two_link.urdf", urdf_edit)):
        if edit is not None:
            text = (folder / name).read_text()
            assert edit[0] in text, edit[0]
            (folder / name).write_text(text.replace(edit[0], edit[1], 1))
    return folder


def _kinds(inspection):
    return Counter((w.kind, w.muscle, w.joint) for w in inspection.warnings)


def test_the_guides_limb_has_no_warning():
    assert inspect_limb(load_limb(GUIDE)).warnings == ()


TRICEPS_VIA = '  { link = "upper_arm", xyz = [-0.025, 0.0, -0.28] },    # behind the elbow: the olecranon\'s wrapping\n'
WRIST = """  <joint name="wrist" type="revolute">
    <parent link="forearm"/><child link="hand"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0 0 -0.05"/><mass value="0.4"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0"
      iyz="0"/></inertial>
  </link>
</robot>"""


@pytest.mark.parametrize("kind, muscles_edit, urdf_edit, muscle, joint", [
    ("moment_arm_sign", (TRICEPS_VIA, ""), None, "triceps", "elbow"),           # no olecranon: it flexes when flexed
    ("fiber_too_long", ("L0 = 0.11", "L0 = 0.05"), None, "delt_ant", "shoulder"),
    ("fiber_too_short", ("L0 = 0.08", "L0 = 0.2"), None, "brachialis", "elbow"),
    ("tendon_longer_than_path", ("tendon_length = 0.125", "tendon_length = 0.35"), None, "biceps", "shoulder"),
    ("joint_not_crossed", None, ("</robot>", WRIST), None, "wrist"),
    ("muscle_crosses_no_joint", ('{ link = "forearm", xyz = [0.005, 0.0, -0.03] }',
                                 '{ link = "upper_arm", xyz = [0.005, 0.0, -0.03] }'), None, "brachialis", None),
])
def test_each_warning_fires_on_a_limb_built_to_trigger_it_and_alone(tmp_path, kind, muscles_edit, urdf_edit, muscle,
                                                                     joint):
    inspection = inspect_limb(load_limb(_guide_copy(tmp_path, muscles_edit, urdf_edit)))
    found = _kinds(inspection)
    assert (kind, muscle, joint) in found, found
    assert {k for k, _, _ in found} == {kind}, found


def test_a_tendon_longer_than_the_path_at_both_joints_is_said_at_each_and_not_as_a_short_fiber(tmp_path):
    inspection = inspect_limb(load_limb(_guide_copy(tmp_path, ("tendon_length = 0.125", "tendon_length = 0.35"))))
    assert _kinds(inspection) == Counter({("tendon_longer_than_path", "biceps", "shoulder"): 1,
                                          ("tendon_longer_than_path", "biceps", "elbow"): 1})


def _boxed_upper_arm(tmp_path, insertion_x: float):
    """The guide's arm with a 50 × 50 × 300 mm box mesh drawing the upper arm, and delt_ant's insertion at
    x = ``insertion_x`` (the box's front face at x = 25 mm)."""
    folder = _guide_copy(tmp_path, ("{ link = \"upper_arm\", xyz = [0.02, 0.0, -0.12] }",
                                    f"{{ link = \"upper_arm\", xyz = [{insertion_x}, 0.0, -0.12] }}"),
                         ('<geometry><cylinder radius="0.025" length="0.30"/></geometry>',
                          '<geometry><mesh filename="upper_arm.obj"/></geometry>'))
    trimesh.creation.box(extents=(0.05, 0.05, 0.30)).export(folder / "upper_arm.obj")
    return folder


def test_a_path_point_far_from_its_links_mesh_is_warned_of_with_its_distance(tmp_path):
    far = 0.025 + FAR_FROM_MESH + 0.01
    inspection = inspect_limb(load_limb(_boxed_upper_arm(tmp_path, far)))
    (w,) = [w for w in inspection.warnings if w.kind == "point_off_mesh"]
    assert (w.muscle, w.item) == ("delt_ant", "muscle 'delt_ant': path point 2")
    assert f"lies {1e3 * (far - 0.025):.3g} mm from the meshes of link 'upper_arm'" in w.problem


def test_points_on_or_inside_a_mesh_are_not_warned_of(tmp_path):
    inspection = inspect_limb(load_limb(_boxed_upper_arm(tmp_path, 0.02)))
    assert not [w for w in inspection.warnings if w.kind == "point_off_mesh"]


def test_a_sign_change_is_placed_where_the_moment_arm_crosses_zero():
    angle = np.linspace(0.0, 1.0, 101)
    r = 0.02 * np.sin(angle - 0.3037)
    r[np.abs(r) <= ZERO_MOMENT_ARM] = 0.0                   # the samples counted as zero are skipped over
    assert _sign_changes(angle, r) == pytest.approx([0.3037], abs=2e-3)
    assert _sign_changes(angle, np.full(101, 0.5 * ZERO_MOMENT_ARM) * np.sign(angle - 0.5)).size == 0


# --------------------------------------------------------------------------- the shipped limbs

def _by_kind(inspection):
    return {k: sorted({(w.muscle, w.joint) for w in inspection.warnings if w.kind == k}) for k in KINDS}


def test_the_upper_limb_warns_of_bra_at_full_extension_and_of_three_short_fibers():
    """BRA is a straight line passing 1.5 mm behind the elbow's axis at 0° (thesis Table 4.4); TRIlat's row
    as printed repeats BRD's (the slip docs/upper_limb_hold.md describes): its fiber stays below 0.44 L0."""
    found = _by_kind(inspect_limb(load_limb(ROBOTS / "upper_limb")))
    assert found["moment_arm_sign"] == [("BRA", "elbow")]
    assert found["fiber_too_short"] == [("BICshort", "elbow"), ("BRD", "elbow"), ("TRIlat", "elbow")]
    assert sum(map(len, found.values())) == 4


def test_the_corrected_upper_limb_keeps_the_trilat_fiber_within_its_range():
    found = _by_kind(inspect_limb(load_limb(ROBOTS / "upper_limb", muscles=ROBOTS / "upper_limb" /
                                            "muscles_corrected.toml")))
    assert ("TRIlat", "elbow") not in found["fiber_too_short"]


def test_the_lower_limbs_quadriceps_insert_off_the_tibia_where_the_patella_would_be():
    """gait2392 has no patella: the quadriceps' moving insertions lie 65–68 mm in front of the tibia."""
    inspection = inspect_limb(load_limb(ROBOTS / "lower_limb"))
    off = sorted((w.muscle, w.item.rsplit(" ", 1)[-1]) for w in inspection.warnings if w.kind == "point_off_mesh")
    assert off == [("rect_fem_r", "3"), ("vas_int_r", "4"), ("vas_lat_r", "5"), ("vas_med_r", "5")]
    assert all(60 < float(w.problem.split("lies ")[1].split(" mm")[0]) < 70
               for w in inspection.warnings if w.kind == "point_off_mesh")


@pytest.mark.parametrize("limb_name, counts", [
    ("upper_limb", {"moment_arm_sign": 1, "fiber_too_short": 3}),
    ("lower_limb", {"moment_arm_sign": 17, "fiber_too_long": 16, "fiber_too_short": 4, "tendon_longer_than_path": 2,
                    "point_off_mesh": 4}),
    ("arm26", {"moment_arm_sign": 4, "fiber_too_long": 1, "fiber_too_short": 1}),
    ("verification_rig", {"moment_arm_sign": 2, "fiber_too_long": 1, "fiber_too_short": 2}),
    ("two_link_guide", {}),
])
def test_the_shipped_limbs_warn_only_of_what_they_have_over_their_urdf_ranges(limb_name, counts):
    """Every joint over its whole <limit> (gait2392's hip: ±120° in each of its three axes), the others at 0;
    no shipped limb has a joint without muscles or a muscle that crosses none."""
    inspection = inspect_limb(load_limb(ROBOTS / limb_name))
    assert dict(Counter(w.kind for w in inspection.warnings)) == counts


def test_narrowing_the_sweep_to_a_stride_leaves_the_lower_limb_with_fewer_warnings():
    """Over the ranges of a walking stride (subject01_walk1) most warnings of the whole <limit> go."""
    stride = {"hip_flexion_r": (-20, 40), "hip_adduction_r": (-10, 10), "hip_rotation_r": (-10, 10),
              "knee_angle_r": (-70, 0), "ankle_angle_r": (-20, 15)}
    whole = inspect_limb(load_limb(ROBOTS / "lower_limb"))
    narrow = inspect_limb(load_limb(ROBOTS / "lower_limb"), ranges=stride)
    assert len(narrow.warnings) < len(whole.warnings) / 2
    assert math.isclose(narrow.ranges["knee_angle_r"][0], math.radians(-70))
