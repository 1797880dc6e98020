"""Benchmark of the chapter-3 stabilization back-ends (every registered one, pending ones included).

Same problems, same start, both modes (stabilize: stop at verified abscissa
``< 0``; minimize: smallest abscissa):

* Example 3.4: ``a = 2, b = 1``, ``tau_a = tau_s = tau_c = 0.3565``, start ``[a_c, b_c] = [-1, -1]``;
* Example 3.6: ``tau_a = 0.30, tau_s = 0.25, tau_c = 0.34`` (and the Appendix C.3 ``tau_s = 0.2565``);
* static ``x' = x + 2 u(t - 0.5)``, start ``k = -0.1`` (optimum ``lam* = a - 1/tau = -1``).

Every row reports the *verified* abscissa (fresh :func:`synth.rightmost_roots`),
iterations, success and the wall-clock ``times``.  Run
``python -m synth.bench.ch3_methods`` to print the table.  Benchmarks measure;
tests check: nothing here asserts a time.
"""

from __future__ import annotations

import time

import numpy as np

from ..controllers import ArtificialDelayController, StaticGain
from ..design.delay.methods import MINIMIZE, METHODS, PENDING, stabilize
from ..systems import DelayedFeedbackPlant

__all__ = ["cases", "run", "table"]


def cases(quick: bool = False) -> list[tuple[str, DelayedFeedbackPlant, object]]:
    """``(name, plant, controller0)`` of the benchmark problems.

    Examples
    --------
    >>> [c[0] for c in cases(quick=True)]
    ['static a=1 b=2 tau=0.5']
    """
    static = ("static a=1 b=2 tau=0.5", DelayedFeedbackPlant.scalar(1.0, 2.0, 0.3, 0.2), StaticGain([[-0.1]]))
    if quick:
        return [static]
    t = 0.3565
    return [
        ("ex3.4 tau=0.3565", DelayedFeedbackPlant.scalar(2.0, 1.0, t, t), ArtificialDelayController.scalar(-1.0, -1.0, t)),
        ("ex3.6 tau_s=0.25", DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25),
         ArtificialDelayController.scalar(-1.0, -1.0, 0.34)),
        ("ex3.6 tau_s=0.2565", DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.2565),
         ArtificialDelayController.scalar(-1.0, -1.0, 0.34)),
        static,
    ]


def run(repeats: int = 3, quick: bool = False) -> list[dict]:
    """Rows ``{"case", "method", "mode", "times", "iterations", "abscissa", "success", "parameters"}``.

    Examples
    --------
    >>> rows = run(repeats=1, quick=True)
    >>> sorted({r["method"] for r in rows}) == sorted([*METHODS, *PENDING])
    True
    """
    rows = []
    for name, plant, c0 in cases(quick):
        for method in (*METHODS, *PENDING):
            for mode in ("stabilize", "minimize"):
                if quick and mode == "minimize":
                    continue
                target = 0.0 if mode == "stabilize" else MINIMIZE
                times, r = [], None
                for _ in range(max(1, int(repeats))):
                    t0 = time.perf_counter()
                    r = stabilize(plant, c0, method=method, target=target)
                    times.append(time.perf_counter() - t0)
                rows.append({
                    "case": name, "method": method, "mode": mode, "times": times,
                    "optimizer_s": r.seconds, "iterations": r.iterations,
                    "iteration_unit": "accepted parameter updates", "abscissa": r.abscissa,
                    "success": r.success, "certified": r.certified, "status": r.status.name,
                    "parameters": [float(x) for x in r.controller.parameters],
                })
    return rows


def table(rows: list[dict]) -> str:
    """Plain-text table of :func:`run` rows."""
    out = [f"{'case':22s} {'method':7s} {'mode':9s} {'median s':>9s} {'iter':>5s} {'abscissa':>12s} "
           f"{'ok':>3s} parameters"]
    for r in rows:
        med = float(np.median(r["times"]))
        par = ", ".join(f"{x:.4f}" for x in r["parameters"])
        out.append(f"{r['case']:22s} {r['method']:7s} {r['mode']:9s} {med:9.3f} {r['iterations']:5d} "
                   f"{r['abscissa']:12.6f} {'yes' if r['success'] else 'no':>3s} [{par}]")
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    print(table(run(repeats=args.repeats, quick=args.quick)))
