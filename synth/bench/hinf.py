"""Benchmark of the H-infinity norm and of the min-hinf back-ends.

* ``hinf_norm`` vs python-control's ``linfnorm`` (SLICOT AB13DD, the
  Boyd-Balakrishnan / Bruinsma-Steinbuch Hamiltonian method) on seeded random
  stable delay-free systems: the norm each reaches, their relative
  difference, synth's certified upper bound, and the time of each.
* ``hinf_norm`` on delay systems vs a brute-force sweep (100 000 frequencies,
  then ``minimize_scalar`` at the best; timed once): neither tdcpy nor
  TDS-CONTROL's Python package (installed here) offers an H-infinity routine,
  so the sweep is the peer there (a lower bound only: it certifies nothing).
* ``minimize_hinf`` with each back-end of :data:`synth.design.hinf.HINF_METHODS`
  from the start of each ``problems/hinf/*.toml`` file: the certified norm at
  the start and the end, the evaluations and the time.

Benchmarks measure; tests check: nothing here asserts.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from ..systems import DelaySystem
from ..verify.hinf import hinf_norm, sigma_max_samples
from ._timing import timed

__all__ = ["run"]

_PROBLEMS = Path(__file__).resolve().parents[2] / "problems" / "hinf"


def _random_stable(rng, n, m, p):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.1 + rng.random()) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))


def _delay_free_rows(repeats, quick):
    import control

    rng = np.random.default_rng(20)
    rows = []
    for n, m, p in ((2, 1, 1), (4, 2, 2), (8, 2, 3)) if quick else ((2, 1, 1), (4, 2, 2), (8, 2, 3), (16, 3, 3), (32, 2, 2)):
        A, B, C, D = _random_stable(rng, n, m, p)
        ts, r = timed(lambda: hinf_norm(DelaySystem(A, B=B, C=C, D=D)), repeats)
        tc, ref = timed(lambda: control.linfnorm(control.ss(A, B, C, D)), repeats)
        ref = float(ref[0])
        case = f"random n={n} {p}x{m} D!=0"
        rows.append({"case": case, "method": "synth.hinf_norm", "times": ts, "norm": r.value, "upper": r.upper,
                     "certified": r.certified, "rel_diff_vs_slicot": abs(r.value - ref) / ref,
                     "intervals": r.certificate.figures.get("intervals")})
        rows.append({"case": case, "method": "control.linfnorm (SLICOT)", "times": tc, "norm": ref})
    return rows


def _sweep_peak(system, wmax):
    ws = np.linspace(0.0, wmax, 100_000)
    g = sigma_max_samples(system, ws)
    i = int(np.argmax(g))
    lo, hi = ws[max(i - 1, 0)], ws[min(i + 1, ws.size - 1)]
    res = minimize_scalar(lambda w: -float(sigma_max_samples(system, [w])[0]), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    return max(float(g[i]), float(-res.fun))


def _delay_rows(repeats, quick):
    cases = [
        ("1/(s + 2 + e^-s)", DelaySystem([[-2.0]], [([[-1.0]], 1.0)], B=[[1.0]], C=[[1.0]]), 40.0),
        ("1/(s + 0.2 + 0.3 e^-3s)", DelaySystem([[-0.2]], [([[-0.3]], 3.0)], B=[[1.0]], C=[[1.0]]), 40.0),
        ("x'' + 0.004 x'(t-0.3) + x, io delays", DelaySystem(
            [[0.0, 1.0], [-1.0, 0.0]], [([[0.0, 0.0], [0.0, -0.004]], 0.3)], B=[[0.0, 0.0], [0.0, 1.0]],
            C=[[0.0, 0.1]], D=[[0.0, 0.3]], B_delayed=[([[0.0, 0.0], [1.0, 0.0]], 0.5)],
            C_delayed=[([[1.0, 0.0]], 0.2)]), 10.0),
    ]
    rows = []
    for name, system, wmax in cases[:2] if quick else cases:
        ts, r = timed(lambda: hinf_norm(system), repeats)
        tb, peak = timed(lambda: _sweep_peak(system, wmax), 1)
        rows.append({"case": name, "method": "synth.hinf_norm", "times": ts, "norm": r.value, "upper": r.upper,
                     "certified": r.certified, "rel_diff_vs_sweep": abs(r.value - peak) / peak,
                     "intervals": r.certificate.figures.get("intervals")})
        rows.append({"case": name, "method": "sweep 1e5 + minimize_scalar", "times": tb, "norm": peak})
    return rows


def _design_rows(quick):
    from ..design.hinf import HINF_METHODS, NonsmoothOptions, minimize_hinf
    from ..problems import load_problem
    from ..problems._hinf import start_controller

    rows = []
    for path in sorted(_PROBLEMS.glob("*.toml")):
        problem = load_problem(path)
        syn = problem.synthesis
        opts = NonsmoothOptions(maxiter=8 if quick else int(syn["maxiter"]), gs_iter=int(syn["gs_iter"]))
        for method in HINF_METHODS:
            t0 = time.perf_counter()
            d = minimize_hinf(problem.plant, start_controller(problem.plant, syn), decay=float(syn["decay"]),
                              method=method, options=opts, hinf_rtol=float(syn["hinf_rtol"]))
            rows.append({"case": problem.name, "method": f"min-hinf {method}", "times": [time.perf_counter() - t0],
                         "norm_start": d.initial_norm, "norm": d.norm, "certified": d.certified,
                         "evaluations": d.evaluations, "iterations": d.iterations})
    return rows


def run(repeats: int = 3, quick: bool = False) -> list[dict]:
    """All rows: delay-free vs SLICOT, delay systems vs a sweep, min-hinf back-ends on the problem files."""
    repeats = 1 if quick else max(1, int(repeats))
    return _delay_free_rows(repeats, quick) + _delay_rows(repeats, quick) + _design_rows(quick)


if __name__ == "__main__":  # pragma: no cover
    for row in run(repeats=1, quick=True):
        print(row)
