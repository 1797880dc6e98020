"""Timing helper shared by the benchmark pieces (a leading underscore: not a piece itself)."""

from __future__ import annotations

import time
from typing import Any, Callable

__all__ = ["timed"]


def timed(fn: Callable[[], Any], repeats: int) -> tuple[list[float], Any]:
    """Call ``fn`` ``repeats`` times: ``(wall-clock seconds of each call, the last result)``.

    Examples
    --------
    >>> times, out = timed(lambda: 2 + 2, 3)
    >>> len(times), out
    (3, 4)
    """
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return times, out
