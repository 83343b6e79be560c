"""pipeline.blas_threads: the per-frame linear algebra runs with one BLAS thread unless told otherwise."""

import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from pipeline.blas_threads import ENVIRONMENT_VARIABLE, limited_blas_threads, with_limited_blas_threads
from pipeline.errors import InputError


def blas_threads() -> list[int]:
    """The thread count of every BLAS library loaded (numpy's and scipy's OpenBLAS)."""
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


@pytest.fixture
def two_threads():
    """Every BLAS library at two threads for the test, whatever the machine's default."""
    with threadpool_limits(limits=2, user_api="blas"):
        yield


def test_both_openblas_libraries_are_loaded_and_limited_to_one_thread(monkeypatch, two_threads):
    monkeypatch.delenv(ENVIRONMENT_VARIABLE, raising=False)
    assert len(blas_threads()) >= 2            # numpy's and scipy's own
    with limited_blas_threads():
        assert blas_threads() == [1] * len(blas_threads())
    assert set(blas_threads()) == {2}          # restored on leaving


def test_the_environment_variable_sets_the_limit(monkeypatch, two_threads):
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "3")
    with limited_blas_threads():
        assert set(blas_threads()) == {3}


def test_default_leaves_the_libraries_alone(monkeypatch, two_threads):
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "default")
    with limited_blas_threads():
        assert set(blas_threads()) == {2}


def test_a_decorated_function_runs_limited(monkeypatch, two_threads):
    monkeypatch.delenv(ENVIRONMENT_VARIABLE, raising=False)
    assert with_limited_blas_threads(blas_threads)() == [1] * len(blas_threads())


@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5"])
def test_a_bad_limit_names_the_variable_and_the_fix(monkeypatch, value):
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, value)
    with pytest.raises(InputError, match=ENVIRONMENT_VARIABLE) as err:
        with limited_blas_threads():
            pass
    assert "positive number" in err.value.fix


def test_a_nested_block_keeps_the_outer_limit(monkeypatch, two_threads):
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "1")
    with limited_blas_threads():
        monkeypatch.setenv(ENVIRONMENT_VARIABLE, "3")     # read by the outer block only
        with limited_blas_threads():
            assert set(blas_threads()) == {1}
        assert set(blas_threads()) == {1}
    assert set(blas_threads()) == {2}


def test_run_refuses_a_bad_thread_limit_in_one_line_and_writes_nothing(workspace, monkeypatch):
    study = workspace.robot("upper_limb") / "hold_150N.toml"
    monkeypatch.setenv(ENVIRONMENT_VARIABLE, "two")
    result = workspace.run("run", study, "--out", workspace.root / "out")
    line = result.refused(2, ENVIRONMENT_VARIABLE, "'two'", "positive number")
    assert "hold_150N.toml" not in line        # the environment's fault, not the study file's
    workspace.unchanged()
