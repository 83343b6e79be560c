"""The variants a sweep file makes (pipeline.sweeps.variants), the tasks they are grouped into, and what a
worker shares between them (pipeline.sweeps.worker): no cluster here (tests/test_sweeps.py has one)."""

import math

import pytest

from pipeline.studies import inverse
from pipeline.sweeps import worker
from pipeline.sweeps.command import batches
from pipeline.sweeps.plots import sweep_figure
from pipeline.sweeps.sweep_file import REFERENCE_HEADING, load_sweep, reference_section
from pipeline.sweeps.variants import plan_sweep, variant_documents, variant_study
from tests.conftest import REPO, ROBOTS

HOLD = ROBOTS / "upper_limb" / "hold_150N.toml"


def sweep_file(tmp_path, text: str, name: str = "sweep.toml"):
    path = tmp_path / name
    path.write_text(f'study = "{HOLD}"\n' + text, encoding="utf-8")
    return path


def plan_of(tmp_path, text: str):
    return plan_sweep(load_sweep(sweep_file(tmp_path, text)))


def test_a_grid_makes_every_combination_cases_outermost(tmp_path):
    plan = plan_of(tmp_path, """
[grid]
"muscles.defaults.fatigue.F" = [0.01, 0.02, 0.03]
"time.step" = [0.5, 0.25]
[[case]]
name = "light"
changes = { "load[1].force[3]" = -100.0 }
[[case]]
name = "heavy"
""")
    assert len(plan.variants) == 2 * 3 * 2
    assert [v.index for v in plan.variants] == list(range(12))
    assert [(v.case, v.values["muscles.defaults.fatigue.F"], v.values["time.step"]) for v in plan.variants[:3]] == \
        [("light", 0.01, 0.5), ("light", 0.01, 0.25), ("light", 0.02, 0.5)]
    assert len({v.id for v in plan.variants}) == 12


def test_a_range_gives_count_values_from_start_to_stop(tmp_path):
    plan = plan_of(tmp_path, """
[grid]
"scale.all" = { start = 0.7, stop = 1.0, count = 4 }
"muscles.defaults.fatigue.R" = { start = 0.001, stop = 0.1, count = 3, spacing = "log" }
[[scale]]
name = "all"
""")
    assert plan.sweep.grid["scale.all"] == (0.7, 0.8, 0.9, 1.0)
    assert plan.sweep.grid["muscles.defaults.fatigue.R"] == pytest.approx((0.001, 0.01, 0.1), rel=1e-12)


def test_samples_are_reproducible_and_a_new_parameter_leaves_the_others_draws(tmp_path):
    one = """
[sample]
count = 50
seed = 7
[sample.uniform]
"muscles.defaults.fatigue.F" = [0.005, 0.05]
"""
    first = plan_of(tmp_path, one)
    again = plan_of(tmp_path, one)
    more = plan_of(tmp_path, one + '[sample.normal]\n"muscles.BRA.F0" = [987.26, 50.0]\n')
    draws = [v.values["muscles.defaults.fatigue.F"] for v in first.variants]
    assert draws == [v.values["muscles.defaults.fatigue.F"] for v in again.variants]
    assert draws == [v.values["muscles.defaults.fatigue.F"] for v in more.variants]
    assert min(draws) >= 0.005 and max(draws) < 0.05 and len(set(draws)) == 50
    forces = [v.values["muscles.BRA.F0"] for v in more.variants]
    assert sum(forces) / 50 == pytest.approx(987.26, abs=4 * 50 / math.sqrt(50))


def test_a_muscle_value_inherited_from_the_defaults_changes_for_that_muscle_alone(tmp_path):
    plan = plan_of(tmp_path, '[grid]\n"muscles.BIClong.fatigue.F" = [0.04]\n')
    study = variant_study(plan.base, plan.variants[0])
    rates = {p.name: p.fiber_types[0].F for p in study.muscle_set.parameters}
    assert rates["BIClong"] == 0.04
    assert {r for m, r in rates.items() if m != "BIClong"} == {0.01}
    assert plan.base.muscle_documents[str(ROBOTS / "upper_limb" / "muscles.toml")]["defaults"]["fatigue"]["F"] == 0.01


def test_a_scale_factor_multiplies_its_groups_value_after_the_other_changes(tmp_path):
    plan = plan_of(tmp_path, """
[changes]
"muscles.BRA.F0" = 1000.0
[[scale]]
name = "flexors"
muscles = ["BIClong", "BRA"]
[grid]
"scale.flexors" = [0.5]
""")
    forces = {p.name: p.F0 for p in variant_study(plan.base, plan.variants[0]).muscle_set.parameters}
    assert forces["BRA"] == 500.0
    assert forces["BIClong"] == pytest.approx(624.3 / 2, rel=1e-15)
    assert forces["BICshort"] == 435.56


def test_a_study_value_and_a_vector_element_reach_the_variants_study(tmp_path):
    plan = plan_of(tmp_path, '[grid]\n"load[1].force[3]" = [-120.0]\n"fatigue.rest_recovery" = [15.0]\n')
    study = variant_study(plan.base, plan.variants[0])
    assert study.load[0].force == (0.0, 0.0, -120.0)
    assert study.fatigue.rest_recovery == 15.0
    document, _, _ = variant_documents(plan.base, plan.variants[0])
    assert plan.base.study_document["load"][0]["force"] == [0.0, 0.0, -150.0]      # the base is not touched
    assert document["load"][0]["force"] == [0.0, 0.0, -120.0]


def test_tasks_group_the_variants_about_twenty_five_per_worker(tmp_path):
    plan = plan_of(tmp_path, '[grid]\n"muscles.defaults.fatigue.F" = { start = 0.01, stop = 0.05, count = 200 }\n')
    tasks = batches(plan, list(plan.variants), workers=2)
    assert [len(t) for t in tasks] == [4] * 50
    assert sorted(v.index for t in tasks for v in t) == list(range(200))
    assert len(batches(plan, list(plan.variants), workers=1)) == 25


def test_variants_that_differ_in_muscle_values_share_one_set_up_on_a_worker(tmp_path, monkeypatch):
    plan = plan_of(tmp_path, """
[changes]
"time.step" = 1.0
[grid]
"muscles.defaults.fatigue.F" = [0.01, 0.02, 0.03]
"time.end" = [30.0, 40.0]
""")
    built, build = [], inverse.build
    monkeypatch.setattr(inverse, "build", lambda study: built.append(study) or build(study))
    worker._SHARED.clear()
    rows = worker.run_batch(plan.base, list(plan.variants))
    assert [r["status"] for r in rows] == ["done"] * 6
    assert len(built) == 2                                  # one per time.end, not one per variant
    fresh = inverse.solve(build(variant_study(plan.base, plan.variants[3]))).result
    assert rows[3]["failure_time_s"] == (fresh.failure.time if fresh.failure else None)
    assert rows[3]["frames_solved"] == fresh.n_solved


def test_the_reference_section_of_docs_sweeps_is_generated_from_the_declarations():
    page = (REPO / "docs" / "sweeps.md").read_text(encoding="utf-8")
    assert REFERENCE_HEADING + page.split(REFERENCE_HEADING, 1)[1] == reference_section(), \
        "out of date: python -m pipeline.sweeps docs/sweeps.md"


def test_the_heat_map_draws_a_log_spaced_parameter_on_a_log_axis():
    rows = [{"status": "done", "F": F, "S": S, "t": 1.0 / F * S} for F in (0.01, 0.02, 0.04) for S in (0.6, 0.8, 1.0)]
    fig = sweep_figure(rows, ["F", "S"], "t", None, None, "title", {})
    ax = fig.axes[0]
    assert (ax.get_xscale(), ax.get_yscale()) == ("log", "linear")
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.01", "0.02", "0.04"]
