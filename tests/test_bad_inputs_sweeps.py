"""Bad-input catalogue of ``python -m pipeline sweep`` (tests/catalogue.py): a sweep file or command line that
cannot run is refused before any cluster starts, in one line naming the file, the item and the fix, and
nothing is written."""

import json

import pytest

from pipeline.sweeps import command

pytestmark = pytest.mark.catalogue


def sweep_in(workspace, text: str):
    workspace.robot("upper_limb")
    path = workspace.root / "sweep.toml"
    path.write_text('study = "robots/upper_limb/hold_150N.toml"\n' + text, encoding="utf-8")
    return path


CASES = {
    "a misspelt key": ("gridd = 1\n", ("sweep.toml", "gridd", "did you mean 'grid'")),
    "a dotted name without its quotes": ('[grid]\ntime.step = [0.1]\n', ("sweep.toml", "grid.time", "quoted")),
    "a study key that does not exist": ('[grid]\n"time.stepp" = [0.1]\n', ("sweep.toml", "time.stepp", "'step'")),
    "a muscle the set does not have": ('[grid]\n"muscles.BIClng.F0" = [1.0]\n', ("sweep.toml", "BIClng", "'BIClong'")),
    "a muscle field the set does not give": ('[grid]\n"muscles.BRA.fatigue.G" = [1.0]\n',
                                             ("sweep.toml", "muscles.BRA.fatigue.G", "F, R, LD, LR")),
    "an index beyond the array": ('[grid]\n"load[2].force[3]" = [-1.0]\n', ("sweep.toml", "load[2]", "from 1 to 1")),
    "a sampled string": ('[sample]\ncount = 3\nseed = 1\n[sample.uniform]\n"optimization.cost" = [0, 1]\n',
                         ("sweep.toml", "sample.optimization.cost", "only numbers")),
    "a factor of no scale group": ('[grid]\n"scale.flexors" = [0.9]\n', ("sweep.toml", "scale.flexors", "[[scale]]")),
    "a parameter on two axes": ('[changes]\n"time.step" = 0.1\n[grid]\n"time.step" = [0.2]\n',
                                ("sweep.toml", "changes.time.step", "remove one")),
    "a sample without a seed": ('[sample]\ncount = 3\n[sample.uniform]\n"time.step" = [0.1, 0.2]\n',
                                ("sweep.toml", "sample.seed", "missing")),
    "changes that make the study invalid": ('[changes]\n"time.step" = -0.1\n',
                                            ("sweep.toml", "changes", "time.step", "> 0")),
    "a range of no values": ('[grid]\n"time.step" = { start = 0.1, stop = 0.2, count = 0 }\n',
                             ("sweep.toml", "grid.time.step", "count")),
}


@pytest.mark.parametrize("text, fragments", CASES.values(), ids=CASES.keys())
def test_a_bad_sweep_file_is_refused_in_one_line_and_nothing_is_written(workspace, text, fragments):
    path = sweep_in(workspace, text)
    result = workspace.run("sweep", path, "--out", workspace.root / "out")
    result.refused(2, *fragments)
    workspace.unchanged()


def test_workers_and_a_scheduler_together_are_refused(workspace):
    path = sweep_in(workspace, "")
    result = workspace.run("sweep", path, "--out", workspace.root / "out", "--workers", "2",
                           "--scheduler", "tcp://127.0.0.1:1")
    result.refused(2, "--workers", "not both")
    workspace.unchanged()


def test_no_workers_is_refused(workspace):
    path = sweep_in(workspace, "")
    result = workspace.run("sweep", path, "--out", workspace.root / "out", "--workers", "0")
    result.refused(2, "--workers", "at least 1")
    workspace.unchanged()


def test_a_scheduler_that_does_not_answer_is_refused(workspace, monkeypatch):
    monkeypatch.setattr(command, "CONNECT_TIMEOUT_S", 1.0)
    path = sweep_in(workspace, '[grid]\n"time.step" = [0.5]\n')
    result = workspace.run("sweep", path, "--out", workspace.root / "out", "--scheduler", "tcp://127.0.0.1:9")
    result.refused(2, "--scheduler", "no Dask scheduler answers", "tcp://127.0.0.1:9")
    workspace.unchanged()


def test_an_out_folder_holding_the_study_is_refused(workspace):
    path = sweep_in(workspace, '[grid]\n"time.step" = [0.5]\n')
    result = workspace.run("sweep", path, "--out", workspace.root / "robots")
    result.refused(2, "robots", "--out", "an input of this command")
    workspace.unchanged()


def test_the_folder_of_another_sweep_is_refused_without_overwrite(workspace):
    path = sweep_in(workspace, '[grid]\n"time.step" = [0.5]\n')
    other = workspace.root / "out"
    other.mkdir()
    (other / "variants.csv").write_text("variant\n", encoding="utf-8")
    (other / ".natmus-results").write_text(json.dumps({"format": "natmus.results", "files": ["variants.csv"],
                                                       "sweep": "another"}), encoding="utf-8")
    result = workspace.run("sweep", path, "--out", other)
    result.refused(2, "out", "another sweep", "--overwrite")
    workspace.unchanged()


def test_a_folder_natmus_did_not_write_is_refused_even_with_overwrite(workspace):
    path = sweep_in(workspace, '[grid]\n"time.step" = [0.5]\n')
    mine = workspace.root / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine", encoding="utf-8")
    result = workspace.run("sweep", path, "--out", mine, "--overwrite")
    result.refused(2, "mine", "not a results folder natmus wrote")
    workspace.unchanged()
