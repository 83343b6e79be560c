"""`python -m pipeline inspect`: what it prints, the results folder it writes, and the pose in meshcat."""

import json
import math
import shutil

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.inspection.command import inspect_limb
from pipeline.inspection.limb import load_limb
from pipeline.inspection.pose_scene import pose_scene
from pipeline.inspection.pose_view import PoseView
from pipeline.inspection.tables import CURVE_QUANTITIES, curves_table
from pipeline.io.results_folder import RESULTS_MARKER
from pipeline.io.scene import read_scene
from pipeline.io.tables import read_table
from pipeline.viewer import meshcat_live
from pipeline.viewer.page import export_html
from tests.conftest import ROBOTS
from tests.test_viewer import Recorder

GUIDE = ROBOTS / "two_link_guide"


@pytest.fixture(scope="module")
def guide_folder(tmp_path_factory):
    """The results folder of ``inspect robots/two_link_guide --pose shoulder=30 elbow=90``."""
    out = tmp_path_factory.mktemp("inspect") / "guide"
    assert main(["-q", "inspect", str(GUIDE), "--pose", "shoulder=30", "elbow=90", "--out", str(out)]) == 0
    return out


def test_inspect_writes_the_curves_figures_report_and_scene_of_every_crossed_joint(guide_folder):
    files = sorted(p.name for p in guide_folder.iterdir())
    assert files == [RESULTS_MARKER, "curves_elbow.csv", "curves_elbow.png", "curves_shoulder.csv",
                     "curves_shoulder.png", "report.txt", "scene.json", "summary.json", "warnings.txt"]
    summary = json.loads((guide_folder / "summary.json").read_text())
    assert summary["analysis"] == "inspect" and summary["muscle_model"] == "thesis"
    assert summary["pose_deg"] == pytest.approx({"shoulder": 30.0, "elbow": 90.0})
    assert summary["ranges_deg"]["elbow"] == pytest.approx([0.0, 140.0], abs=1e-6)
    assert summary["crossings"]["biceps"] == ["shoulder", "elbow"] and summary["warnings"] == []


def test_a_curves_table_has_the_joint_angle_then_every_quantity_of_every_crossing_muscle_with_units(guide_folder):
    table = read_table(guide_folder / "curves_elbow.csv")
    assert table.units["elbow"] == "rad" and "shoulder 30°" in table.descriptions["elbow"]
    assert table.names[1:] == [f"{m}.{q}" for m in ("biceps", "brachialis", "triceps") for q in CURVE_QUANTITIES]
    assert table.units["biceps.torque_capacity"] == "N*m" and table.units["triceps.moment_arm"] == "m"
    assert table["elbow"][[0, -1]].tolist() == pytest.approx([0.0, 2.44346095])


def test_the_written_curves_are_the_computed_ones_to_the_bit(guide_folder):
    inspection = inspect_limb(load_limb(GUIDE), {"shoulder": 30.0, "elbow": 90.0})
    computed = curves_table(inspection.curves["shoulder"], "")
    written = read_table(guide_folder / "curves_shoulder.csv")
    assert written.names == computed.names
    for name in computed.names:
        np.testing.assert_array_equal(written[name], computed[name])


def test_the_scene_holds_the_limb_at_the_pose(guide_folder):
    scene = read_scene(guide_folder)
    limb = load_limb(GUIDE)
    q = limb.model.q_from_joint_angles({"shoulder": math.radians(30), "elbow": math.radians(90)})
    forearm = next(b for b in scene.bodies if b.name == "forearm")
    np.testing.assert_allclose(forearm.transforms[0], limb.model.link_transform(q, "forearm"), atol=1e-5)
    assert [m.name for m in scene.muscles] == limb.muscle_names


def test_export_html_makes_a_page_of_an_inspect_folder(guide_folder, tmp_path):
    copy = tmp_path / "guide"
    shutil.copytree(guide_folder, copy)
    assert export_html(copy).read_text().count("natmus.scene") >= 1


def test_the_report_gives_every_link_joint_and_muscle_and_the_curves_extremes(capsys):
    assert main(["inspect", str(GUIDE)]) == 0
    out, err = capsys.readouterr()
    assert "upper_arm  upper_arm  2" in out and "(0, 0, -0.15)" in out               # mass, centre of mass
    assert "elbow     revolute  upper_arm -> forearm  (0, -1, 0)  [0, 140]" in out
    assert "biceps      600     0.18    0.125" in out and "shoulder, elbow" in out
    assert "joint elbow: 141 angles over [0, 140] deg" in out
    assert out.rstrip().endswith("0 warnings") and err == ""


def test_without_out_inspect_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["-q", "inspect", str(GUIDE)]) == 0
    assert list(tmp_path.iterdir()) == []


def test_each_warning_is_one_line_on_stderr_even_when_quiet(tmp_path, capsys):
    limb = tmp_path / "limb"
    shutil.copytree(GUIDE, limb)
    text = (limb / "muscles.toml").read_text().replace("L0 = 0.08", "L0 = 0.2")
    (limb / "muscles.toml").write_text(text)
    assert main(["-q", "inspect", str(limb)]) == 0
    out, err = capsys.readouterr()
    assert out == ""
    (line,) = err.splitlines()
    assert line.startswith(f"warning: {limb / 'muscles.toml'}: muscle 'brachialis': its fiber falls to 0.261 L0 at "
                           "elbow = 140°")
    assert line.endswith("(below 0.5 L0: check L0 and tendon_length against the path length)")


def test_an_inspect_folder_is_replaced_only_with_overwrite(guide_folder, tmp_path, capsys):
    out = tmp_path / "again"
    shutil.copytree(guide_folder, out)
    assert main(["-q", "inspect", str(GUIDE), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["-q", "inspect", str(GUIDE), "--joints", "elbow", "--out", str(out), "--overwrite"]) == 0
    assert not (out / "curves_shoulder.csv").exists() and (out / "curves_elbow.csv").exists()


def test_a_thelen2003_set_shows_the_parameters_it_changes_from_opensims_defaults(capsys):
    assert main(["inspect", str(ROBOTS / "arm26"), "--joints", "r_elbow_flex"]) == 0
    out = capsys.readouterr().out
    assert "muscles (6, model thelen2003):" in out and "thelen2003 parameters" in out


# --------------------------------------------------------------------------- the pose in meshcat

def _matrices(window, path):
    return [np.array(c["matrix"]).reshape(4, 4).T for c in window.sent if c["path"] == path and "matrix" in c]


def test_the_pose_view_moves_the_bodies_where_the_model_puts_them():
    limb = load_limb(GUIDE)
    window = Recorder()
    view = PoseView(limb, window, {"shoulder": 0.0, "elbow": 0.0})
    view.show({"shoulder": 0.5, "elbow": 1.0})
    q = limb.model.q_from_joint_angles({"shoulder": 0.5, "elbow": 1.0})
    np.testing.assert_allclose(_matrices(window, "/meshcat/natmus/bodies/forearm")[-1],
                               limb.model.link_transform(q, "forearm"), atol=1e-12)
    (last,) = pose_scene(limb, {"shoulder": 0.5, "elbow": 1.0}).muscles[2].points      # biceps: 4 points
    segment = _matrices(window, "/meshcat/natmus/muscles/biceps/2")[-1]
    np.testing.assert_allclose((segment @ [0, 0.5, 0, 1])[:3], last[3], atol=1e-12)


def test_the_pose_view_hides_the_segment_of_a_conditional_point_absent_at_the_pose():
    limb = load_limb(ROBOTS / "lower_limb")
    muscle = next(m for m in limb.muscle_set.muscles if any(p.active for p in m.path))
    k = next(k for k, p in enumerate(muscle.path) if p.active)
    joint, lo, hi = muscle.path[k].active
    inside, outside = {joint: 0.5 * (lo + hi)}, {joint: hi + 0.05}
    window = Recorder()
    view = PoseView(limb, window, inside, up="y")
    last = f"/meshcat/natmus/muscles/{muscle.name}/{len(muscle.path) - 2}"
    assert np.abs(_matrices(window, last)[-1][:3, :3]).max() > 0            # every point present: drawn
    view.show(outside)
    np.testing.assert_array_equal(_matrices(window, last)[-1][:3, :3], 0)   # one point fewer: the last one hidden


class FakeVisualizer:
    """meshcat.Visualizer without a server: records what is sent; its server process records its end."""

    made = []

    def __init__(self):
        self.window = Recorder()
        self.window.server_proc = self
        self.terminated = False
        FakeVisualizer.made.append(self)

    def url(self):
        return "http://127.0.0.1:7000/static/"

    def open(self):
        raise AssertionError("--no-browser opens no browser")

    def wait(self):
        pass

    def terminate(self):
        self.terminated = True


def test_view_shows_the_limb_at_the_pose_until_ctrl_c_and_stops_its_server(monkeypatch, capsys):
    monkeypatch.setattr(meshcat_live.meshcat, "Visualizer", FakeVisualizer)

    def interrupt(seconds):
        raise KeyboardInterrupt

    monkeypatch.setattr(meshcat_live._time, "sleep", interrupt)
    assert main(["-q", "inspect", str(GUIDE), "--pose", "elbow=90", "--view", "--no-browser"]) == 0
    vis = FakeVisualizer.made[-1]
    assert vis.terminated and "http://127.0.0.1:7000/static/" in capsys.readouterr().out
    limb = load_limb(GUIDE)
    q = limb.model.q_from_joint_angles({"shoulder": 0.0, "elbow": math.radians(90)})
    np.testing.assert_allclose(_matrices(vis.window, "/meshcat/natmus/bodies/forearm")[-1],
                               limb.model.link_transform(q, "forearm"), atol=1e-12)


class FakeWidgets:
    """ipywidgets' FloatSlider and interactive, recorded."""

    def __init__(self):
        self.sliders, self.update = {}, None

    def FloatSlider(self, **kwargs):                      # ipywidgets' name
        self.sliders[kwargs["description"]] = kwargs
        return kwargs

    def interactive(self, update, **sliders):
        self.update = update
        return sliders


def test_the_notebooks_sliders_span_each_joints_range_and_move_the_limb(monkeypatch):
    notebook = pytest.importorskip("pipeline.notebook")
    widgets = FakeWidgets()
    monkeypatch.setattr(notebook, "ipywidgets", widgets)
    monkeypatch.setattr(notebook.meshcat, "Visualizer", type("Vis", (FakeVisualizer,), {"jupyter_cell": lambda s: ""}))
    monkeypatch.setattr(notebook, "display", lambda *a: None)
    limb = load_limb(GUIDE)
    assert notebook.pose_sliders(limb, {"elbow": 90.0}) is None                     # not in CI unless asked
    view = notebook.pose_sliders(limb, {"elbow": 90.0}, force=True)
    assert widgets.sliders["elbow"]["value"] == pytest.approx(90.0)
    assert (widgets.sliders["shoulder"]["min"], widgets.sliders["shoulder"]["max"]) == pytest.approx((-30.0, 90.0))
    widgets.update(shoulder=45.0, elbow=20.0)
    q = limb.model.q_from_joint_angles({"shoulder": math.radians(45), "elbow": math.radians(20)})
    np.testing.assert_allclose(_matrices(view.window, "/meshcat/natmus/bodies/forearm")[-1],
                               limb.model.link_transform(q, "forearm"), atol=1e-12)
