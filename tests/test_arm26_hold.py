"""arm26 holding 150 N with and without its wrap objects (robots/arm26/hold_150N*.toml): both studies run,
the muscles tire out, and wrapping changes when (docs/upper_limb_hold.md reports the times)."""

import json

import pytest

from pipeline.cli import main
from tests.conftest import ROBOTS


@pytest.fixture(scope="module")
def failure_times(tmp_path_factory):
    out = tmp_path_factory.mktemp("arm26_hold")
    times = {}
    for study in ("hold_150N", "hold_150N_wrapped"):
        assert main(["-q", "run", str(ROBOTS / "arm26" / f"{study}.toml"), "--out", str(out / study),
                     "--plots", "none"]) == 0
        summary = json.loads((out / study / "summary.json").read_text())
        assert summary["status"] == "cannot_hold"
        times[study] = summary["failure_time_s"]
    return times


def test_the_wrapped_hold_fails_at_the_time_the_docs_report(failure_times):
    assert failure_times["hold_150N_wrapped"] == pytest.approx(41.72, abs=0.011)


def test_the_via_point_hold_fails_later(failure_times):
    assert failure_times["hold_150N"] == pytest.approx(43.28, abs=0.011)
