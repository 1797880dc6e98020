"""Chapter-2 benchmark: the whole reproduction, the order-1 design, LMI back-ends.

Rows (``run(repeats=...) -> list[dict]``, ``times`` in seconds):

* ``ch2_reproduction`` -- :func:`synth.design.uncertain.runner.run` on
  ``problems/ex2_1..3.toml`` (synthesis included), per example and in total;
  goal: total under 2 minutes on 2 cores.
* ``ch2_order1_ex2_1`` -- the order-1 dynamic design of Example 2.1 with the
  problem file's options; goal: its best bound in under 20 s.
* ``ch2_lmi`` -- quadratic-stability bisection with Clarabel vs SCS on the
  same three plants: time, solver iterations, bound reached, status tier.
* ``ch2_max_uncertainty[unc_ab_3x2]`` -- the "max-uncertainty" objective
  (:func:`synth.design.uncertain.maximize_tolerable_bound`, order 1) on the
  three-state, two-input plant with uncertainty in A and B.

Goals are printed, never asserted.  ``python -m synth.bench.ch2`` prints the table.
Small dense problems suffer badly from multithreaded BLAS on a shared
machine (measured here: the whole reproduction took 154 s with default
threads vs 60 s with one thread per process), so by default the
measurement runs in a child process with ``OMP_NUM_THREADS=1``
(``blas_threads=None`` measures in this process as it is).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["run", "PROBLEMS"]

PROBLEMS = ("ex2_1", "ex2_2", "ex2_3")
BEYOND = ("unc_ab_3x2",)
_ROOT = Path(__file__).resolve().parents[2] / "problems"


def _load(name):
    from ..problems import load_problem

    return load_problem(_ROOT / f"{name}.toml")


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def run(repeats: int = 1, *, workers: int = 2, lmi: bool = True, reproduction: bool = True,
        blas_threads: int | None = 1) -> list[dict]:
    """Measure the chapter-2 pipeline; one dict per case.

    Parameters
    ----------
    repeats : int
        Repetitions of each timed case.
    workers : int
        Processes for the multistarts (``synth.executors.get_executor``).
    lmi, reproduction : bool
        Include the LMI rows / the reproduction rows.
    blas_threads : int or None
        Run the measurement in a child process with this many BLAS threads
        (``None``: in this process, whatever its setting).
    """
    if blas_threads is not None and os.environ.get("OMP_NUM_THREADS") != str(blas_threads):
        env = dict(os.environ, **{k: str(blas_threads) for k in _THREAD_VARS})
        args = json.dumps({"repeats": repeats, "workers": workers, "lmi": lmi, "reproduction": reproduction})
        out = subprocess.run([sys.executable, "-m", "synth.bench.ch2", "--json", args], env=env,
                             capture_output=True, text=True, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])
    rows = _measure(repeats, workers, lmi, reproduction)
    for row in rows:
        row["blas_threads"] = os.environ.get("OMP_NUM_THREADS")
    return rows


def _measure(repeats: int, workers: int, lmi: bool, reproduction: bool) -> list[dict]:
    from ..design.uncertain.dynamic import design_dynamic
    from ..design.uncertain.lmi import quadratic_bound
    from ..design.uncertain.runner import run as run_example
    from ..executors import get_executor

    rows: list[dict] = []
    if reproduction:
        totals = []
        per = {name: [] for name in PROBLEMS}
        best = {}
        with get_executor(workers) as ex:
            for _ in range(repeats):
                t_all = time.perf_counter()
                for name in PROBLEMS:
                    t0 = time.perf_counter()
                    res = run_example(_load(name), executor=ex)
                    per[name].append(time.perf_counter() - t0)
                    dyn = [d for d in res.designs if d.info.get("role") == "dynamic"]
                    best[name] = {d.controller["order"]: d.values["symmetric_bound"] for d in dyn}
                totals.append(time.perf_counter() - t_all)
            for name in PROBLEMS:
                rows.append({"case": f"ch2_reproduction[{name}]", "method": f"runner, {workers} workers",
                             "times": per[name], "best_bound_by_order": best[name]})
            rows.append({"case": "ch2_reproduction[total]", "method": f"runner, {workers} workers",
                         "times": totals, "goal_s": 120.0})
            pr = _load("ex2_1")
            o = pr.synthesis
            times, bound = [], None
            for _ in range(repeats):
                t0 = time.perf_counter()
                res = design_dynamic(pr.plant, 1, starts=o["starts"], seed=o["seed"], p_max=o["p_max"],
                                     ladder=tuple(o["ladder"]), r_cap=o["r_cap"], max_rounds=o["max_rounds"],
                                     executor=ex)
                times.append(time.perf_counter() - t0)
                bound = res.symmetric_bound
            rows.append({"case": "ch2_order1_ex2_1", "method": f"CasADi/IPOPT, {o['starts']} starts",
                         "times": times, "bound": bound, "goal_s": 20.0})
    if lmi:
        for name in PROBLEMS:
            plant = _load(name).plant
            for solver in ("CLARABEL", "SCS"):
                times, res = [], None
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    res = quadratic_bound(plant, solver=solver)
                    times.append(time.perf_counter() - t0)
                rows.append({"case": f"ch2_lmi[{name}]", "method": solver, "times": times,
                             "bound": res.R, "solves": res.solves, "iterations": res.iterations,
                             "status": res.status.value})
    if reproduction:
        rows += _max_uncertainty(repeats)
    return rows


def _max_uncertainty(repeats: int) -> list[dict]:
    from ..design.uncertain.tolerable import maximize_tolerable_bound

    rows = []
    for name in BEYOND:
        pr = _load(name)
        o = pr.synthesis
        times, res = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = maximize_tolerable_bound(pr.plant, 1, starts=o["starts"], seed=o["seed"], p_max=o["p_max"],
                                           ladder=o["ladder"], max_rounds=o["max_rounds"],
                                           static_starts=o["static_starts"], static_maxfev=o["static_maxfev"],
                                           k_max=o["k_max"])
            times.append(time.perf_counter() - t0)
        rows.append({"case": f"ch2_max_uncertainty[{name}]", "method": "static seed + CasADi/IPOPT, order 1",
                     "times": times, "bound": res.symmetric_bound, "status": res.status.value})
    return rows


def _main() -> None:  # pragma: no cover - manual use
    import statistics

    if len(sys.argv) > 2 and sys.argv[1] == "--json":
        kw = json.loads(sys.argv[2])
        print(json.dumps(run(blas_threads=None, **kw)))
        return
    for row in run(repeats=1):
        t = statistics.median(row["times"])
        extra = {k: v for k, v in row.items() if k not in ("case", "method", "times")}
        goal = row.get("goal_s")
        flag = "" if goal is None else ("  [goal met]" if t < goal else "  [goal MISSED]")
        print(f"{row['case']:28s} {row['method']:26s} {t:8.2f} s  {extra}{flag}")


if __name__ == "__main__":  # pragma: no cover
    _main()
