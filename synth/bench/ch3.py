"""Benchmark of the chapter-3 analysis (:mod:`synth.design.delay`).

* Example 3.4's maximal tolerable delay to ``1e-4`` (goal: under 10 s), for
  the Nelder-Mead back-end (the registry's default) and CasADi;
* the three sweeps (Figs. 3.10, 3.11, 3.14, the problem files' grids) through a
  2-process executor (goal: under 3 minutes together on 2 cores).

Run ``python -m synth.bench.ch3`` (``--quick``: one repeat, max-delay only).
Benchmarks measure; tests check: nothing here asserts a time.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

__all__ = ["run", "max_delay_case", "sweeps_case"]

_ROOT = Path(__file__).resolve().parents[2]


def max_delay_case(method: str = "nelder-mead") -> dict:
    """One run of Example 3.4's maximal-delay search; returns the row."""
    from ..controllers import ArtificialDelayController
    from ..design.delay.loops import DelayRay
    from ..design.delay.maxdelay import max_tolerable_delay
    from ..systems import DelayedFeedbackPlant

    t0 = time.perf_counter()
    r = max_tolerable_delay(DelayedFeedbackPlant.scalar(2.0, 1.0), ArtificialDelayController.scalar(-1.0, -1.0),
                            DelayRay(direction=(1, 1, 1)), t_start=0.3, tol=1e-4, method=method)
    return {"case": "ex3_4 max tolerable delay, tol 1e-4", "method": method, "seconds": time.perf_counter() - t0,
            "tau_max": r.t, "t_fail": r.t_fail, "abscissa": r.abscissa, "evaluations": len(r.evaluations),
            "success": r.success, "certificate": r.certificate.status.value if r.certificate else None,
            "goal_s": 10.0}


def sweeps_case(workers: int = 2) -> dict:
    """All three sweeps of the problem files (``runner.sweep_plan``) through ``workers`` processes.

    Points are submitted in reverse file order (Fig. 3.14's large ``tau_c``
    first): its points are the longest, and a long point last leaves a worker idle.
    """
    from ..design.delay.runner import sweep_plan
    from ..design.delay.sweeps import run_items
    from ..executors import get_executor
    from ..problems import load_problem

    items = []
    for name in ("ex3_6", "ex3_5", "ex3_4"):
        items += sweep_plan(load_problem(_ROOT / "problems" / f"{name}.toml"))[1][::-1]
    t0 = time.perf_counter()
    with get_executor(workers) as ex:
        pts = run_items(items, ex)
    return {"case": "sweeps fig3_10 + fig3_11 + fig3_14", "method": f"each file's method, {workers} processes",
            "seconds": time.perf_counter() - t0, "points": len(pts),
            "certified": sum(p.verified for p in pts), "goal_s": 60.0}


def run(repeats: int = 1, quick: bool = False) -> list[dict]:
    """Rows ``{"case", "method", "times", ...}`` for ``synth bench``."""
    rows = []
    for method in ("nelder-mead", "casadi"):
        samples = [max_delay_case(method) for _ in range(repeats)]
        row = dict(samples[-1])
        row["times"] = [s["seconds"] for s in samples]
        rows.append(row)
    if not quick:
        s = sweeps_case()
        s["times"] = [s["seconds"]]
        rows.append(s)
    return rows


if __name__ == "__main__":  # pragma: no cover
    for row in run(repeats=1, quick="--quick" in sys.argv):
        print({k: (round(v, 6) if isinstance(v, float) else v) for k, v in row.items()})
