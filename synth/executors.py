"""Executors for embarrassingly parallel work (sweeps, multi-start).

Every executor has ``map(fn, items) -> list`` returning results in input
order, so results are identical whichever executor ran them (the work items
carry their own seeds).  ``fn`` must be a picklable top-level function.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterable

__all__ = ["SerialExecutor", "ProcessExecutor", "get_executor"]


class SerialExecutor:
    """Run items one after another in this process."""

    workers = 1

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list:
        return [fn(x) for x in items]

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ProcessExecutor(SerialExecutor):
    """Local processes (``concurrent.futures.ProcessPoolExecutor``)."""

    def __init__(self, workers: int) -> None:
        self.workers = int(workers)
        self._pool = ProcessPoolExecutor(max_workers=self.workers)

    def map(self, fn, items):
        return list(self._pool.map(fn, list(items)))

    def close(self) -> None:
        self._pool.shutdown()


def get_executor(workers: int | None = None, scheduler: str | None = None):
    """Return an executor: serial for ``workers`` in (None, 1), else processes.

    Examples
    --------
    >>> get_executor().map(abs, [-1, 2])
    [1, 2]
    """
    if scheduler is not None:
        raise NotImplementedError("Dask scheduler support is not wired yet")
    if workers is None or workers <= 1:
        return SerialExecutor()
    return ProcessExecutor(workers)
