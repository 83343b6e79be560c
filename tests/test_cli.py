"""The command line: every command has --help; bad input is one line and leaves no folder."""

import subprocess
import sys

import pytest

from pipeline.cli import main
from pipeline.io.results_folder import RESULTS_MARKER
from tests.conftest import ROBOTS

COMMANDS = ["run", "compare", "view", "export-html", "import-osim"]


def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    assert all(c in text for c in COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as done:
        main([command, "--help"])
    assert done.value.code == 0 and "usage:" in capsys.readouterr().out


def test_python_dash_m_pipeline_runs():
    out = subprocess.run([sys.executable, "-m", "pipeline", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith("natmus")


def test_a_negative_f0_in_a_muscle_set_is_one_line_naming_file_muscle_and_field(tmp_path, capsys):
    limb = tmp_path / "limb"
    limb.mkdir()
    (limb / "upper_limb.urdf").write_text((ROBOTS / "upper_limb" / "upper_limb.urdf").read_text())
    text = (ROBOTS / "upper_limb" / "muscles.toml").read_text().replace("F0 = 987.26", "F0 = -987.26")
    (limb / "muscles.toml").write_text(text)
    study = (ROBOTS / "upper_limb" / "hold_150N.toml").read_text().replace("end = 100.0", "end = 0.1")
    (limb / "hold.toml").write_text(study)
    out = tmp_path / "out"
    assert main(["-q", "run", str(limb / "hold.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "muscles.toml" in err and "'BRA'" in err and "F0" in err
    assert not out.exists() and not any(p.name.startswith(".out") for p in tmp_path.iterdir())


def test_a_muscle_on_a_link_that_does_not_exist_names_the_link(tmp_path, capsys):
    limb = tmp_path / "limb"
    limb.mkdir()
    (limb / "upper_limb.urdf").write_text((ROBOTS / "upper_limb" / "upper_limb.urdf").read_text())
    text = (ROBOTS / "upper_limb" / "muscles.toml").read_text().replace('link = "forearm", xyz = [-0.0032',
                                                                          'link = "radius", xyz = [-0.0032')
    (limb / "muscles.toml").write_text(text)
    (limb / "hold.toml").write_text((ROBOTS / "upper_limb" / "hold_150N.toml").read_text())
    assert main(["-q", "run", str(limb / "hold.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "'BRA'" in err and "radius" in err and "forearm" in err   # the fix lists the known links


def test_a_short_hold_writes_every_output_file(tmp_path):
    limb = tmp_path / "limb"
    limb.mkdir()
    for f in ("upper_limb.urdf", "muscles.toml"):
        (limb / f).write_text((ROBOTS / "upper_limb" / f).read_text())
    (limb / "hold.toml").write_text((ROBOTS / "upper_limb" / "hold_150N.toml").read_text()
                                    .replace("end = 100.0", "end = 0.5"))
    out = tmp_path / "out"
    assert main(["-q", "run", str(limb / "hold.toml"), "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "muscles.csv", "muscles.sto", "reactions.csv", "coordinates.csv",
            "forces.png", "scene.json"} <= names


def test_an_existing_output_folder_is_not_overwritten_without_asking(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["-q", "run", str(ROBOTS / "single_muscle" / "fatigue_cycles.toml"), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err and (out / "keep.txt").exists()


def short_hold(tmp_path, edit=lambda text: text):
    """A 0.05 s copy of the upper-limb hold in ``tmp_path/limb``, its study text passed through ``edit``."""
    limb = tmp_path / "limb"
    limb.mkdir(exist_ok=True)
    for f in ("upper_limb.urdf", "muscles.toml"):
        (limb / f).write_text((ROBOTS / "upper_limb" / f).read_text())
    text = (ROBOTS / "upper_limb" / "hold_150N.toml").read_text().replace("end = 100.0", "end = 0.05")
    (limb / "hold.toml").write_text(edit(text))
    return limb / "hold.toml"


@pytest.mark.parametrize("edit, item", [
    (lambda t: t.replace('cost = "activation2"', 'cost = activation2'), "line 27"),                # bare string
    (lambda t: t.replace('cost = "activation2"', 'cost = "activation3"'), "optimization.cost"),
    (lambda t: t.replace("[drivers.elbow]", "[drivers.elbo]"), "unknown joint(s) elbo"),
    (lambda t: t.replace("bounded = true", 'bounded = "false"'), "drivers.elbow.bounded"),        # truthy string
    (lambda t: t.replace('urdf = "upper_limb.urdf"\n', 'urdf = "upper_limb.urdf"\noptimization = 3\n')
     .replace("[optimization]", "[unused]"), "optimization"),                                   # silently ignored
    (lambda t: t.replace('urdf = "upper_limb.urdf"\n', 'urdf = "upper_limb.urdf"\nload = [3]\n')
     .replace("[[load]]", "[[unused]]"), "load[1]"),                                            # was AttributeError
    (lambda t: t.replace("[drivers.elbow]\nangle_deg = 90.0\nbounded = true", "[drivers]\nelbow = 3"),
     "drivers.elbow"),                                                                          # was TypeError
])
def test_bad_inverse_study_is_one_line_naming_the_study_and_the_item(tmp_path, capsys, edit, item):
    study = short_hold(tmp_path, edit)
    out = tmp_path / "out"
    assert main(["-q", "run", str(study), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"error: {study}: ") and item in err
    assert not out.exists() and not any(p.name.startswith(".out") for p in tmp_path.iterdir())


def test_a_study_file_that_is_not_text_is_one_line(tmp_path, capsys):
    study = tmp_path / "hold.toml"
    study.write_bytes(b"\xff\xfe\x00 not toml")
    assert main(["-q", "run", str(study), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "UTF-8" in err and str(study) in err


def test_a_load_the_muscles_cannot_hold_on_the_first_frame_is_a_reported_result(tmp_path):
    import json

    study = short_hold(tmp_path, lambda t: t.replace("-150.0]", "-15000.0]"))
    out = tmp_path / "out"
    assert main(["-q", "run", str(study), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames_solved"] == 0 and summary["failure_time_s"] == 0.0
    assert "elbow" in summary["failure_reason"]
    assert (out / "muscles.csv").exists() and not (out / "scene.json").exists()   # nothing to play back


def test_a_results_folder_is_readable_by_others_as_the_umask_allows(tmp_path):
    import os
    import stat

    out = tmp_path / "out"
    old = os.umask(0o022)
    try:
        assert main(["-q", "run", str(ROBOTS / "single_muscle" / "fatigue_cycles.toml"), "--out", str(out)]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o755


@pytest.mark.parametrize("change, key", [("end = 100.0", "end = inf"), ("step = 0.01", "step = 1e-300")])
def test_an_endless_or_endlessly_fine_frame_grid_is_refused(tmp_path, capsys, change, key):
    limb = tmp_path / "limb"
    limb.mkdir()
    for f in ("upper_limb.urdf", "muscles.toml"):
        (limb / f).write_text((ROBOTS / "upper_limb" / f).read_text())
    (limb / "hold.toml").write_text((ROBOTS / "upper_limb" / "hold_150N.toml").read_text().replace(change, key))
    assert main(["-q", "run", str(limb / "hold.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "hold.toml: time" in err and not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def two_holds(tmp_path_factory):
    """Two finished runs of a 0.05 s hold: as printed and with 10 % more load."""
    tmp = tmp_path_factory.mktemp("holds")
    folders = []
    for name, edit in (("printed", lambda t: t), ("heavier", lambda t: t.replace("-150.0]", "-165.0]"))):
        (tmp / name).mkdir()
        study = short_hold(tmp / name, edit)
        assert main(["-q", "run", str(study), "--out", str(tmp / name / "out")]) == 0
        folders.append(tmp / name / "out")
    return folders


def test_compare_draws_each_muscle_of_two_finished_runs(two_holds, tmp_path, capsys):
    out = tmp_path / "compare"
    assert main(["compare", *map(str, two_holds), "--muscles", "BRA", "BIClong", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [RESULTS_MARKER, "compare_BIClong.png", "compare_BRA.png"]
    assert "compare_BRA.png" in capsys.readouterr().out


@pytest.mark.parametrize("args, words", [
    (lambda a, b, tmp: [str(tmp), str(b), "--muscles", "BRA"], "no summary.json: not a results folder"),
    (lambda a, b, tmp: [str(a), str(b), "--muscles", "BRX"], "no muscle 'BRX' in muscles.csv (use one of: BIClong"),
])
def test_compare_refuses_what_run_did_not_write_in_one_line(two_holds, tmp_path, capsys, args, words):
    out = tmp_path / "compare"
    assert main(["-q", "compare", *args(*two_holds, tmp_path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and words in err
    assert not out.exists() and not any(p.name.startswith(".compare") for p in tmp_path.iterdir())


def test_compare_does_not_replace_a_folder_without_asking(two_holds, tmp_path, capsys):
    out = tmp_path / "compare"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["-q", "compare", *map(str, two_holds), "--muscles", "BRA", "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err and (out / "keep.txt").exists()


def test_run_with_plots_none_writes_the_tables_and_no_figure_and_loads_no_matplotlib(tmp_path):
    limb = tmp_path / "limb"
    limb.mkdir()
    for name in ("upper_limb.urdf", "muscles.toml"):
        (limb / name).write_text((ROBOTS / "upper_limb" / name).read_text())
    study = (ROBOTS / "upper_limb" / "hold_150N.toml").read_text().replace("end = 100.0", "end = 0.1")
    (limb / "hold.toml").write_text(study)
    out = tmp_path / "out"
    script = ("import sys; from pipeline.cli import main; code = main(sys.argv[1:]); "
              "assert 'matplotlib' not in sys.modules, 'matplotlib was imported'; sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", script, "-q", "run", str(limb / "hold.toml"), "--out", str(out),
                           "--plots", "none"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (out / "muscles.csv").is_file() and (out / "summary.json").is_file() and (out / "scene.json").is_file()
    assert not list(out.glob("*.png"))
