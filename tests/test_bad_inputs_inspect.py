"""Bad input to `inspect`: one line naming the file (or the argument), the item and the fix; nothing
written (tests/catalogue.py)."""

import pytest

pytestmark = pytest.mark.catalogue


@pytest.mark.parametrize("args, fragments", [
    (["--pose", "knee=30"], ("two_link.urdf", "--pose knee=30", "no joint 'knee'", "use one of: shoulder, elbow")),
    (["--pose", "elbow=150"], ("two_link.urdf", "--pose elbow=150", "150° is outside the range of joint 'elbow'",
                               "[0, 140]°", "<limit>")),
    (["--pose", "elbow90"], ("--pose elbow90", "is not JOINT=", "elbow=90")),
    (["--pose", "elbow=ninety"], ("--pose elbow=ninety", "'ninety' is not a number of degrees")),
    (["--pose", "elbow=nan"], ("two_link.urdf", "--pose elbow=nan", "not a finite number of degrees")),
    (["--pose", "elbow=90", "elbow=80"], ("--pose elbow=80", "given twice")),
    (["--range", "elbow=90:10"], ("two_link.urdf", "--range elbow=90.0:10.0", "is empty", "LOWER < UPPER")),
    (["--range", "elbow=0:170"], ("two_link.urdf", "--range elbow=0.0:170.0", "170° is outside the range")),
    (["--range", "elbow=90"], ("--range elbow=90", "is not LOWER:UPPER", "0:120")),
    (["--joints", "wrist"], ("two_link.urdf", "--joints wrist", "no joint 'wrist'", "use one of")),
    (["--step", "0"], ("--step", "not a step in (0, 90] degrees")),
])
def test_a_bad_pose_range_joint_or_step_is_one_line(workspace, args, fragments):
    limb = workspace.robot("two_link_guide")
    result = workspace.run("inspect", limb, *args, "--out", workspace.root / "out")
    result.refused(2, *fragments)
    workspace.unchanged()


def test_a_fixed_joint_has_no_angle_to_pose(workspace):
    limb = workspace.robot("upper_limb")
    result = workspace.run("inspect", limb, "--pose", "shoulder=10")
    result.refused(2, "upper_limb.urdf", "--pose shoulder=10", "'shoulder' is a fixed joint: it has no angle",
                   "use one of: elbow")
    workspace.unchanged()


def test_a_folder_without_a_urdf_is_refused(workspace):
    (workspace.root / "empty").mkdir()
    result = workspace.run("inspect", workspace.root / "empty")
    result.refused(2, "empty", "LIMB", "holds no .urdf file", "--urdf FILE")
    workspace.unchanged()


def test_a_folder_with_two_urdfs_asks_which(workspace):
    limb = workspace.robot("two_link_guide")
    (limb / "copy.urdf").write_text((limb / "two_link.urdf").read_text())
    result = workspace.run("inspect", limb)
    result.refused(2, "two_link_guide", "holds 2 URDF files (copy.urdf, two_link.urdf)", "--urdf")
    workspace.unchanged()


def test_no_limb_at_all_is_refused(workspace):
    result = workspace.run("inspect")
    result.refused(2, "LIMB", "no limb given", "--urdf FILE")
    workspace.unchanged()


def test_a_missing_limb_folder_is_refused(workspace):
    result = workspace.run("inspect", workspace.root / "robots" / "nowhere")
    result.refused(2, "nowhere", "limb folder not found")
    workspace.unchanged()


def test_a_bad_muscle_set_names_its_file_muscle_and_field(workspace):
    limb = workspace.robot("two_link_guide")
    workspace.edit(limb / "muscles.toml", "F0 = 900.0", "F0 = -900.0")
    result = workspace.run("inspect", limb, "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "muscle 'brachialis'", "F0 = -900.0 must be > 0")
    workspace.unchanged()


def test_a_path_point_on_a_link_the_urdf_lacks_is_refused(workspace):
    limb = workspace.robot("two_link_guide")
    workspace.edit(limb / "muscles.toml", '{ link = "forearm", xyz = [0.005, 0.0, -0.03] }',
                   '{ link = "fore_arm", xyz = [0.005, 0.0, -0.03] }')
    result = workspace.run("inspect", limb)
    result.refused(2, "muscles.toml", "muscle 'brachialis': path point 2", "link 'fore_arm' is not in two_link.urdf",
                   "use one of")
    workspace.unchanged()


def test_a_missing_mesh_names_the_urdf_and_the_link(workspace):
    limb = workspace.robot("two_link_guide")
    workspace.edit(limb / "two_link.urdf", '<geometry><cylinder radius="0.025" length="0.30"/></geometry>',
                   '<geometry><mesh filename="upper_arm.stl"/></geometry>')
    result = workspace.run("inspect", limb, "--out", workspace.root / "out")
    result.refused(2, "two_link.urdf", "link 'upper_arm' <mesh>", "mesh file not found")
    workspace.unchanged()


def test_an_out_folder_natmus_did_not_write_is_not_replaced(workspace):
    limb = workspace.robot("two_link_guide")
    (workspace.root / "notes").mkdir()
    (workspace.root / "notes" / "mine.txt").write_text("my notes")
    result = workspace.run("inspect", limb, "--out", workspace.root / "notes", "--overwrite")
    result.refused(2, "notes", "not a results folder natmus wrote")
    workspace.unchanged()


def test_an_out_folder_holding_the_limb_is_refused(workspace):
    limb = workspace.robot("two_link_guide")
    result = workspace.run("inspect", limb, "--out", workspace.root / "robots")
    result.refused(2, "--out", "an input of this command")
    workspace.unchanged()
