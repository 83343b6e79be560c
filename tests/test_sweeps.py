"""``python -m pipeline sweep`` on a real Dask cluster of two worker processes: the table equals running
each variant with ``run``, a bad value fails alone with its message, a rerun skips the variants done, and
an interrupted sweep leaves a consistent table that the same command completes."""

import csv
import json
import logging
import os
import signal
import subprocess
import sys
import time

import numpy as np
import psutil
import pyarrow.parquet as pq
import pytest
import tomli_w

from pipeline import progress
from pipeline.cli import main
from pipeline.io.tables import read_table
from pipeline.sweeps.command import NO_DASHBOARD
from pipeline.sweeps.sweep_file import load_sweep
from pipeline.sweeps.table import CSV_FILE, PARQUET_FILE
from pipeline.sweeps.variants import plan_sweep, variant_documents
from tests.conftest import REPO, ROBOTS

distributed = pytest.importorskip("distributed")

HOLD = ROBOTS / "upper_limb" / "hold_150N.toml"
TIME_LIMIT_S = 300
"""A test of this module that takes longer fails (SIGALRM), so that a cluster that hangs cannot hang CI."""


class TimeLimit(Exception):
    pass


@pytest.fixture(autouse=True)
def time_limit():
    """Fail the test after :data:`TIME_LIMIT_S` (the clusters are closed by their context managers)."""
    def expire(signum, frame):
        raise TimeLimit(f"over {TIME_LIMIT_S} s")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(TIME_LIMIT_S)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def descendants() -> set[int]:
    return {p.pid for p in psutil.Process().children(recursive=True)}


@pytest.fixture(scope="module")
def scheduler():
    """The address of a local cluster of two worker processes, one thread each."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, silence_logs=logging.ERROR,
                                  **NO_DASHBOARD) as cluster:
        yield cluster.scheduler_address


def write_sweep(folder, text):
    path = folder / "sweep.toml"
    path.write_text(f'study = "{HOLD}"\n[changes]\n"time.step" = 0.5\n' + text, encoding="utf-8")
    return path


def sweep(path, out, scheduler, *more):
    code = main(["-q", "sweep", str(path), "--out", str(out), "--scheduler", scheduler, *more])
    return code, json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None


def rows_of(out):
    return {r["variant"]: r for r in pq.read_table(out / PARQUET_FILE).to_pylist()}


def csv_rows(out):
    """The rows of variants.csv, as text (its ``#`` lines skipped, as pandas.read_csv(comment="#") does)."""
    lines = (out / CSV_FILE).read_text(encoding="utf-8").splitlines()
    return list(csv.DictReader(line for line in lines if not line.startswith("#")))


def run_variant_with_run(plan, variant, folder):
    """Write the variant as a study file and a muscle set, run them with ``run``; the summary and muscles.csv."""
    document, _, muscles = variant_documents(plan.base, variant)
    folder.mkdir()
    (folder / "muscles.toml").write_text(tomli_w.dumps(muscles), encoding="utf-8")
    document = dict(document, urdf=str(HOLD.parent / document["urdf"]), muscles="muscles.toml")
    (folder / "study.toml").write_text(tomli_w.dumps(document), encoding="utf-8")
    assert main(["-q", "run", str(folder / "study.toml"), "--out", str(folder / "out")]) == 0
    return json.loads((folder / "out" / "summary.json").read_text()), read_table(folder / "out" / "muscles.csv")


def test_a_small_sweeps_table_equals_running_each_variant_with_run(tmp_path, scheduler):
    path = write_sweep(tmp_path, """
[[scale]]
name = "flexors"
muscles = ["BIClong", "BICshort", "BRA", "BRD"]
[grid]
"muscles.defaults.fatigue.F" = [0.02, 0.04]
"scale.flexors" = [0.8, 1.0]
""")
    code, summary = sweep(path, tmp_path / "out", scheduler)
    assert code == 0 and summary["status"] == {"done": 4} and summary["workers"] == 2
    rows = rows_of(tmp_path / "out")
    plan = plan_sweep(load_sweep(path))
    for variant in plan.variants:
        row = rows[variant.id]
        assert (row["muscles.defaults.fatigue.F"], row["scale.flexors"]) == \
            (variant.values["muscles.defaults.fatigue.F"], variant.values["scale.flexors"])
        expected, muscles = run_variant_with_run(plan, variant, tmp_path / variant.id)
        for figure in ("failure_time_s", "frames", "frames_solved", "infeasible_frames"):
            assert row[figure] == expected[figure], figure
        for name, full in expected["full_activation_time_s"].items():
            # the workers have one BLAS thread, this process more: sums in another order, round-off apart
            assert row[f"full_activation_time_s.{name}"] == full
            assert row[f"peak_activation.{name}"] == pytest.approx(np.max(muscles[f"{name}.activation"]),
                                                                   rel=1e-12, abs=1e-15)
            assert row[f"final_RC.{name}"] == pytest.approx(muscles[f"{name}.RC"][-1], rel=1e-12)
    ordered = sorted(rows.values(), key=lambda r: r["index"])
    for text, row in zip(csv_rows(tmp_path / "out"), ordered, strict=True):
        assert text["variant"] == row["variant"] and text["status"] == row["status"]
        assert float(text["failure_time_s"]) == row["failure_time_s"]
        assert float(text["peak_activation.BIClong"]) == row["peak_activation.BIClong"]
        assert text["full_activation_time_s.BRD"] == ("" if row["full_activation_time_s.BRD"] is None
                                                      else repr(row["full_activation_time_s.BRD"]))
    assert (tmp_path / "out" / "failure_time_s.png").stat().st_size > 10_000


def test_a_variant_with_a_bad_value_fails_alone_with_its_message(tmp_path, scheduler):
    path = write_sweep(tmp_path, '[grid]\n"muscles.BIClong.F0" = [-10.0, 624.3, 700.0]\n')
    code, summary = sweep(path, tmp_path / "out", scheduler)
    assert code == 0 and summary["status"] == {"bad_input": 1, "done": 2}
    rows = sorted(rows_of(tmp_path / "out").values(), key=lambda r: r["index"])
    assert rows[0]["status"] == "bad_input" and rows[0]["failure_time_s"] is None
    assert rows[0]["error"] == f"{ROBOTS / 'upper_limb' / 'muscles.toml'}: muscle 'BIClong': F0 = -10.0 must be > 0 [N]"
    assert [r["status"] for r in rows[1:]] == ["done", "done"] and rows[1]["failure_time_s"] == 76.5
    assert rows[1]["error"] is None


def test_rerunning_a_sweep_skips_the_variants_done_and_runs_the_new_ones(tmp_path, scheduler):
    path = write_sweep(tmp_path, '[grid]\n"muscles.defaults.fatigue.F" = [0.02, 0.03]\n')
    out = tmp_path / "out"
    assert sweep(path, out, scheduler)[1]["ran"] == 2
    first = rows_of(out)
    code, summary = sweep(path, out, scheduler)
    assert code == 0 and (summary["ran"], summary["skipped_as_done_before"]) == (0, 2)
    write_sweep(tmp_path, '[grid]\n"muscles.defaults.fatigue.F" = [0.02, 0.03, 0.04]\n')
    code, summary = sweep(path, out, scheduler)
    assert (summary["ran"], summary["skipped_as_done_before"], summary["variants"]) == (1, 2, 3)
    now = rows_of(out)
    assert all(now[v] == first[v] for v in first)           # same wall time, same worker: not run again


def test_an_interrupted_sweep_keeps_a_consistent_table_that_the_same_command_completes(tmp_path, scheduler):
    path = write_sweep(tmp_path, 'batch = 1\n[grid]\n"muscles.defaults.fatigue.F" = '
                                 '{ start = 0.01, stop = 0.03, count = 40 }\n"time.step" = [0.05]\n')
    path.write_text(path.read_text().replace('[changes]\n"time.step" = 0.5\n', ""), encoding="utf-8")
    out = tmp_path / "out"
    command = [sys.executable, "-m", "pipeline", "-q", "sweep", str(path), "--out", str(out), "--workers", "2"]
    process = subprocess.Popen(command, cwd=REPO, stderr=subprocess.PIPE, text=True, start_new_session=True,
                               env=dict(os.environ, PYTHONPATH=str(REPO)))
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and process.poll() is None:
            if (out / PARQUET_FILE).exists() and pq.read_table(out / PARQUET_FILE).num_rows > 0:
                break
            time.sleep(0.2)
        workers = psutil.Process(process.pid).children(recursive=True)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:                  # it did not stop: end it and its cluster, by its group
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1].startswith("interrupted (SIGINT)")
    assert len(workers) >= 2
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive                                 # the cluster's processes ended with the command
    rows = rows_of(out)
    assert 0 < len(rows) < 40
    assert sorted(int(r["index"]) for r in csv_rows(out)) == sorted(r["index"] for r in rows.values())
    assert not [p for p in out.rglob("*") if "partial" in p.name]
    code, summary = sweep(path, out, scheduler)
    assert code == 0 and (summary["ran"], summary["skipped_as_done_before"]) == (40 - len(rows), len(rows))
    assert len(rows_of(out)) == 40


def test_a_local_clusters_processes_end_with_the_sweep(tmp_path):
    path = write_sweep(tmp_path, '[grid]\n"muscles.defaults.fatigue.F" = [0.02, 0.03]\n')
    before = descendants()
    assert main(["-q", "sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "2"]) == 0
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["workers"] == 2
    _, alive = psutil.wait_procs([psutil.Process(p) for p in descendants() - before if psutil.pid_exists(p)],
                                 timeout=10)
    assert not alive


def test_the_command_shows_its_progress_and_ends_with_a_summary(tmp_path, scheduler, capsys, monkeypatch):
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 0.0)     # a line for each tenth, however fast
    path = write_sweep(tmp_path, '[grid]\n"muscles.defaults.fatigue.F" = [0.02, 0.03, 0.04]\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", scheduler]) == 0
    out, err = capsys.readouterr()
    assert "sweep: 100 % (3 of 3 variants)" in err.splitlines()[-1]
    first, figure, files = out.strip().splitlines()
    assert first.startswith("sweep: 3 variants in ") and "(3 done); ran 3 in " in first
    assert "on 2 workers" in first and first.endswith("0 done before")
    median = float(np.median([rows_of(tmp_path / "out")[v]["failure_time_s"] for v in rows_of(tmp_path / "out")]))
    assert figure.strip().startswith("failure_time_s: min ") and f"median {median:.4g}," in figure
    assert "variants.parquet" in files and "failure_time_s.png" in files


def test_per_variant_results_folders_are_written_only_when_asked(tmp_path, scheduler):
    path = write_sweep(tmp_path, '[grid]\n"muscles.defaults.fatigue.F" = [0.02, 0.03]\n')
    sweep(path, tmp_path / "plain", scheduler)
    assert not (tmp_path / "plain" / "variants").exists()
    code, _ = sweep(path, tmp_path / "folders", scheduler, "--folders")
    folders = sorted(p.name for p in (tmp_path / "folders" / "variants").iterdir())
    assert code == 0 and folders == sorted(rows_of(tmp_path / "folders"))
    for name in folders:
        summary = json.loads((tmp_path / "folders" / "variants" / name / "summary.json").read_text())
        assert summary["failure_time_s"] == rows_of(tmp_path / "folders")[name]["failure_time_s"]
