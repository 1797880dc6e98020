"""Executors: results in input order, identical whichever executor ran them."""

from __future__ import annotations

import sys

import pytest

from synth.errors import InvalidValueError
from synth.executors import (DaskExecutor, MissingDependencyError, ProcessExecutor, SerialExecutor, _openblas_controls,
                             blas_threads, get_executor)

SEEDS = list(range(6))


def test_serial_order_and_progress(seeded, capsys):
    out = SerialExecutor().map(seeded, SEEDS, progress=True, desc="test")
    assert out == [seeded(s) for s in SEEDS]
    assert all(r > 0 for r in out)  # a real bound came back, not a placeholder


def test_process_executor_identical_to_serial(seeded):
    serial = SerialExecutor().map(seeded, SEEDS)
    with ProcessExecutor(2) as ex:
        assert ex.map(seeded, SEEDS) == serial
        assert ex.map(seeded, SEEDS, progress=True) == serial
        assert ex.map(seeded, []) == []


def test_dask_local_cluster_identical_to_serial(seeded):
    pytest.importorskip("dask.distributed")
    serial = SerialExecutor().map(seeded, SEEDS)
    with DaskExecutor(workers=2, processes=False) as ex:
        assert ex.workers == 2
        assert ex.map(seeded, SEEDS) == serial
        assert ex.map(seeded, list(reversed(SEEDS)), progress=True) == serial[::-1]
        assert ex.map(seeded, []) == []


def test_dask_via_scheduler_address(seeded):
    pytest.importorskip("dask.distributed")
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with get_executor(scheduler=cluster.scheduler_address) as ex:
            assert isinstance(ex, DaskExecutor) and ex.workers == 1
            assert ex.map(seeded, SEEDS[:3]) == [seeded(s) for s in SEEDS[:3]]


def test_get_executor_choices():
    assert isinstance(get_executor(), SerialExecutor)
    assert isinstance(get_executor(1), SerialExecutor)
    with get_executor(2) as ex:
        assert isinstance(ex, ProcessExecutor) and ex.workers == 2


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_bad_workers_rejected(bad):
    with pytest.raises(InvalidValueError, match=r"workers must be a positive integer"):
        get_executor(bad)
    with pytest.raises(InvalidValueError, match=r"workers must be a positive integer"):
        ProcessExecutor(bad)


def test_bad_scheduler_rejected():
    pytest.importorskip("dask.distributed")
    with pytest.raises(InvalidValueError, match=r"scheduler must be an address like tcp://host:8786"):
        DaskExecutor("localhost")


def test_missing_dask_gives_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import now raises ImportError
    with pytest.raises(MissingDependencyError, match=r"needs dask\.distributed: pip install 'synth\[dask\]'"):
        DaskExecutor()
    with pytest.raises(ImportError):
        get_executor(scheduler="local")


def _blas_counts(_=None) -> list[int]:
    """Thread counts of every loaded OpenBLAS (top level: picklable for the pool)."""
    return [get() for get, _set in _openblas_controls()]


def test_blas_threads_sets_and_restores():
    before = _blas_counts()
    if not before:
        pytest.skip("no OpenBLAS thread control in this build")
    with blas_threads(2) as outer:  # a known outer state (a single-threaded build stays at 1)
        assert 2 in outer
        with blas_threads(1) as inside:
            assert inside == [1] * len(before) == _blas_counts()
        assert _blas_counts() == outer  # the outer state came back
    assert _blas_counts() == before
    with blas_threads(None) as untouched:
        assert untouched == [] and _blas_counts() == before


def test_process_workers_run_one_blas_thread():
    if not _blas_counts():
        pytest.skip("no OpenBLAS thread control in this build")
    with blas_threads(2):  # a forked worker inherits 2 unless its initializer pins it
        with ProcessExecutor(2) as ex:
            counts = ex.map(_blas_counts, range(4))
    assert all(c and set(c) == {1} for c in counts)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_blas_threads_bad_count(bad):
    with pytest.raises(InvalidValueError, match=r"blas_threads n must be a positive integer or None"):
        with blas_threads(bad):
            pass
