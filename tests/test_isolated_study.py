"""The isolated fatigue study (thesis §4.2, Fig. 4.5) end to end, through the command line."""

import json
import re

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.io.tables import read_table
from tests.conftest import ROBOTS

STUDY = ROBOTS / "single_muscle" / "fatigue_cycles.toml"


def study_file(tmp_path, name="study.toml", step=0.05, ceiling="share", replace=()):
    text = STUDY.read_text()
    text = re.sub(r"^step = .*$", f"step = {step}", text, flags=re.M)
    text = re.sub(r'^ceiling = .*$', f'ceiling = "{ceiling}"', text, flags=re.M)
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def run(tmp_path, study, out="out"):
    code = main(["-q", "run", str(study), "--out", str(tmp_path / out)])
    return code, tmp_path / out


def read_csv(path):
    table = read_table(path)
    assert table.units["time"] == "s" and table.units["delivered_force"] == "N"
    return table


@pytest.fixture(scope="module")
def share_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("share")
    code, out = run(tmp, study_file(tmp))
    assert code == 0
    return out


def test_run_writes_timeseries_summary_and_figure(share_run):
    for name in ("timeseries.csv", "summary.json", "fatigue.png"):
        assert (share_run / name).stat().st_size > 0


def test_timeseries_header_carries_units(share_run):
    header = [l for l in (share_run / "timeseries.csv").read_text().splitlines() if l.startswith("#")]
    for line in ("# time [s]", "# target_force [N]", "# delivered_force [N]", "# activation [-]",
                 "# RC [-]", "# S.MA [-]", "# FF.MF [-]"):
        assert any(h.startswith(line) for h in header), line


def test_summary_has_the_contract_keys(share_run):
    summary = json.loads((share_run / "summary.json").read_text())
    for key in ("title", "analysis", "wall_time_s", "ceiling", "first_shortfall_s", "final_RC"):
        assert key in summary
    assert summary["analysis"] == "isolated" and summary["ceiling"] == "share"
    assert summary["conservation_error"] < 1e-12


def test_target_is_eq_4_1_and_delivered_force_is_f0_times_active_units(share_run):
    d = read_csv(share_run / "timeseries.csv")
    high = np.sin(2 * np.pi * d["time"] / 50) > 1e-9
    low = np.sin(2 * np.pi * d["time"] / 50) < -1e-9
    np.testing.assert_allclose(d["target_force"][high], 120.0)
    np.testing.assert_allclose(d["target_force"][low], 30.0)
    np.testing.assert_allclose(d["delivered_force"], 300.0 * d["MA"], rtol=1e-15)
    np.testing.assert_allclose(d["RC"], 1.0 - d["MF"], atol=1e-15)
    np.testing.assert_allclose(np.minimum(d["MA"] / d["RC"], 1.0), d["activation"], rtol=1e-12)


def test_share_ceiling_fails_in_the_second_cycle_as_in_the_thesis(share_run):
    summary = json.loads((share_run / "summary.json").read_text())
    assert summary["first_shortfall_cycle"] == 2            # thesis §4.2: "in the second cycle"
    assert 50.0 <= summary["first_shortfall_s"] < 60.0      # ... "slightly before 60 s"


def test_capacity_ceiling_holds_the_target_at_least_as_long(tmp_path, share_run):
    code, out = run(tmp_path, study_file(tmp_path, ceiling="capacity", step=0.1))
    assert code == 0
    cap = json.loads((out / "summary.json").read_text())
    share = json.loads((share_run / "summary.json").read_text())
    assert cap["first_shortfall_s"] is None or cap["first_shortfall_s"] >= share["first_shortfall_s"]
    assert cap["final_RC"] <= share["final_RC"]              # more fibers worked, more fatigued


def test_results_do_not_depend_on_the_output_step(tmp_path, share_run):
    code, out = run(tmp_path, study_file(tmp_path, step=0.5))
    assert code == 0
    coarse, fine = read_csv(out / "timeseries.csv"), read_csv(share_run / "timeseries.csv")
    at = np.isin(np.round(fine["time"], 9), np.round(coarse["time"], 9))
    for name in ("MA", "MR", "MF", "S.MA", "FR.MF"):
        np.testing.assert_allclose(coarse[name], fine[name][at], rtol=0, atol=1e-12)


@pytest.mark.parametrize("old, new, words", [
    ("F0 = 300.0 ", "F0 = -300.0 ", "muscle 'muscle': F0 = -300.0 must be > 0"),
    ('share = 0.25, F = 0.10', 'share = 0.35, F = 0.10', "fiber_types.share = 1.1"),
    ('F = 0.05, R = 0.01', 'F = -0.05, R = 0.01', "fiber_type[FR].F = -0.05 must be >= 0"),
    ("end = 150.0", "end = inf", "time.end: must be a finite number"),
    ("end = 150.0", "end = 1e12", "time.step: 0.05 s gives 2e+13 samples"),
    ("tolerance = 0.01", "tolerance = 1.5", "shortfall.tolerance: must be < 1"),
    ("amplitude = 0.15", "amplitud = 0.15", "target.amplitud: unknown key (did you mean 'amplitude'?)"),
])
def test_bad_input_is_one_line_naming_file_item_and_field_and_leaves_no_output(tmp_path, capsys, old, new,
                                                                              words):
    code, out = run(tmp_path, study_file(tmp_path, replace=[(old, new)]))
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "study.toml" in err and words in err
    assert not out.exists()
    assert not any(p.name.startswith(".out") for p in tmp_path.iterdir())


def test_unknown_ceiling_is_an_input_error(tmp_path, capsys):
    code, out = run(tmp_path, study_file(tmp_path, ceiling="maximum"))
    assert code == 2 and "fatigue.ceiling" in capsys.readouterr().err and not out.exists()


