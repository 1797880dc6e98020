"""Benchmark of the delay-spectrum engine (:mod:`synth.spectrum`).

* thesis closed loops (scalar plant ``a = 2, b = 1`` with the artificial-delay
  controller; one, two and three distinct delays): per-call time of
  :func:`spectral_abscissa` (fast path), of :func:`rightmost_roots` with
  ``count=6`` without and with the argument-principle certificate;
* cost versus state dimension ``n = 2, 5, 10, 20, 30, 50`` (seeded random
  stable-ish systems with two delays), dense ``eig`` versus shift-invert
  Arnoldi, with the largest difference of the abscissae found;
* cost versus the number of delays ``1..5`` at ``n = 2``.

Run ``python -m synth.bench.spectrum`` to print the table.  On a shared
machine, run with ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1`` for stable
figures.  Benchmarks measure; tests check: nothing here asserts a time.
"""

from __future__ import annotations

import os
import time

import numpy as np

from ..controllers import ArtificialDelayController, delay_closed_loop
from ..spectrum import rightmost_roots, spectral_abscissa
from ..systems import DelayedFeedbackPlant, DelaySystem

__all__ = ["run", "thesis_loops", "random_system"]


def thesis_loops() -> dict[str, DelaySystem]:
    """The chapter-3 loops timed here, by name (1, 2 and 3 distinct delays)."""
    # Example 3.4's gains with a_c = -6.9719, b_c = -13.9439: abscissa ~ -4e-4 at tau = 0.3565.
    # (Read as b_c = k1 = -6.9719, a_c = k2 = -13.9439 -- eq. 3.14 as printed -- the loop has
    # det(A0 + A1) < 0, hence a positive real root at every delay.)
    ex34 = delay_closed_loop(
        DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3565, 0.3565),
        ArtificialDelayController.scalar(a_c=-6.9719, b_c=-13.9439, tau_c=0.3565),
    )
    two = delay_closed_loop(
        DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25),
        ArtificialDelayController.scalar(a_c=-5.2229, b_c=-10.4469, tau_c=0.25),
    )
    three = delay_closed_loop(
        DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25),
        ArtificialDelayController.scalar(a_c=-5.2229, b_c=-10.4469, tau_c=0.34),
    )
    return {"thesis 1 delay (Ex. 3.4)": ex34, "thesis 2 delays": two, "thesis 3 delays": three}


def random_system(n: int, n_delays: int, seed: int = 0) -> DelaySystem:
    """Seeded ``x' = A0 x + sum_k A_k x(t - tau_k)`` with ``A0`` shifted to be stable-ish.

    ``A0 = G0 / sqrt(n) - 1.5 I``, ``A_k = 0.5 G_k / sqrt(n n_delays)``,
    ``tau_k`` evenly spread in ``[0.2, 1]`` (``G`` standard normal).
    """
    rng = np.random.default_rng(seed + 1000 * n + n_delays)
    A0 = rng.standard_normal((n, n)) / np.sqrt(n) - 1.5 * np.eye(n)
    taus = np.linspace(0.2, 1.0, n_delays) if n_delays > 1 else [1.0]
    return DelaySystem(A0, [(0.5 * rng.standard_normal((n, n)) / np.sqrt(n * n_delays), t) for t in taus])


#: Scalar ``x' = a x + b x(t - tau)`` cases checked against Lambert W.
LAMBERT_CASES = ((2.0, -2.1, 0.4839), (0.0, -1.0, 1.0), (-1.0, -5.0, 0.5), (1.0, 3.0, 0.2), (2.0, -3.0, 0.3))


def _lambert(a: float, b: float, tau: float, roots: np.ndarray) -> np.ndarray:
    """For each computed root, the nearest ``a + W_k(b tau e^{-a tau}) / tau`` (``|k| <= 40``)."""
    from scipy.special import lambertw

    z = b * tau * np.exp(-a * tau)
    ex = np.array([a + complex(lambertw(z, k)) / tau for k in range(-40, 41)])
    return np.array([ex[np.argmin(np.abs(ex - r))] for r in roots])


def _per_call(fn, repeats: int, budget: float = 0.05) -> tuple[list[float], object]:
    """Per-call seconds, ``repeats`` samples, each the mean over enough calls to fill ``budget``."""
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    inner = max(1, min(200, int(budget / max(first, 1e-6))))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            out = fn()
        times.append((time.perf_counter() - t0) / inner)
    return times, out


def run(repeats: int = 5, quick: bool = False) -> list[dict]:
    """Time the spectrum engine; rows ``{"case", "method", "n", "delays", "times", ...}``.

    Parameters
    ----------
    repeats : int
        Timed samples per case (each a mean over an inner loop).
    quick : bool
        Fewer sizes (smoke runs).

    Examples
    --------
    >>> rows = run(repeats=1, quick=True)
    >>> {r["method"] for r in rows} >= {"spectral_abscissa", "certified count=6"}
    True
    """
    rows: list[dict] = []
    budget = 0.005 if quick else 0.05
    for name, s in thesis_loops().items():
        for method, fn in (
            ("spectral_abscissa", lambda: spectral_abscissa(s)),
            ("count=6 certify=False", lambda: rightmost_roots(s, count=6, certify=False)),
            ("certified count=6", lambda: rightmost_roots(s, count=6)),
        ):
            times, out = _per_call(fn, repeats, budget)
            rr = rightmost_roots(s, count=6 if "count" in method else 1, certify="certified" in method)
            rows.append({
                "case": name, "method": method, "n": s.n, "delays": len(s.delays), "times": times,
                "degree": rr.degree, "abscissa": rr.abscissa, "certified": rr.certified,
            })
    sizes = (2, 10) if quick else (2, 5, 10, 20, 30, 50)
    for n in sizes:
        s = random_system(n, 2)
        alphas = {}
        for method in ("dense", "sparse"):
            if method == "dense" and n > 20 and quick:
                continue
            times, out = _per_call(lambda: rightmost_roots(s, count=1, certify=False, method=method),
                                   max(1, repeats // 2 if n >= 20 else repeats), budget)
            alphas[method] = out.abscissa
            rows.append({
                "case": f"random n={n}, 2 delays", "method": method, "n": n, "delays": 2, "times": times,
                "degree": out.degree, "size": n * (out.degree + 1), "abscissa": out.abscissa,
                "used": out.method,
            })
        if len(alphas) == 2:
            diff = abs(alphas["dense"] - alphas["sparse"])
            for row in rows[-2:]:
                row["dense_vs_sparse"] = diff
    for k in ((1, 3) if quick else (1, 2, 3, 4, 5)):
        s = random_system(2, k)
        times, out = _per_call(lambda: spectral_abscissa(s), repeats, budget)
        rr = rightmost_roots(s, count=1, certify=False)
        rows.append({
            "case": f"random n=2, {k} delays", "method": "spectral_abscissa", "n": 2, "delays": k,
            "times": times, "degree": rr.degree, "abscissa": rr.abscissa,
        })
    for a, b, tau in LAMBERT_CASES[:2] if quick else LAMBERT_CASES:
        s = DelaySystem([[a]], [([[b]], tau)])
        times, out = _per_call(lambda: rightmost_roots(s, count=8), repeats, budget)
        exact = _lambert(a, b, tau, out.roots)
        rows.append({
            "case": f"Lambert W a={a} b={b} tau={tau}", "method": "certified count=8", "n": 1, "delays": 1,
            "times": times, "degree": out.degree, "abscissa": out.abscissa, "certified": out.certified,
            "max_rel_error": float(np.max(np.abs(out.roots - exact) / np.abs(exact))),
        })
    threads = os.environ.get("OPENBLAS_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "default"))
    for row in rows:
        row["blas_threads"] = threads
    return rows


def main() -> None:  # pragma: no cover - printing only
    rows = run()
    print(f"{'case':28s} {'method':24s} {'median [ms]':>11s} {'N':>4s} {'size':>6s}  abscissa      extra")
    for r in rows:
        med = 1e3 * float(np.median(r["times"]))
        extra = ""
        if "certified" in r:
            extra = f"certified={r['certified']}"
        if "max_rel_error" in r:
            extra += f" max rel. error vs Lambert W {r['max_rel_error']:.1e}"
        if "dense_vs_sparse" in r:
            extra = f"|dense-sparse|={r['dense_vs_sparse']:.1e} used={r['used']}"
        size = r.get("size", "")
        print(f"{r['case']:28s} {r['method']:24s} {med:11.3f} {r['degree']:4d} {size!s:>6s}  {r['abscissa']:+.10f} {extra}")


if __name__ == "__main__":  # pragma: no cover
    main()
