"""Benchmark of the verifiers: Lemma 2.1 forms and delay-margin methods.

* ``tolerable_bound``: ``kronecker`` (``n^2`` test matrix) vs ``bialternate``
  (``n(n-1)/2`` plus ``n``) on seeded random Hurwitz pairs, ``n = 3..20``;
  the row records the largest relative difference of the two intervals.
* ``delay_margin``: ``exact`` (Chen-Gu-Nett, ``2 n^2`` pencil) vs ``fst``
  (2000-point sweep + Brent) on seeded random stable pairs, ``n = 1..8``.

Run ``python -m synth.bench.verify`` to print the table.  On a shared
machine multithreaded BLAS inflates and scatters the times of small dense
problems (measured: 12 ms instead of 0.4 ms for ``n = 3``); run with
``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1`` for stable figures (each row
records the setting as ``blas_threads``).  Benchmarks measure;
tests check: nothing here asserts a time.
"""

from __future__ import annotations

import os

import numpy as np

from ..verify.lemma21 import tolerable_bound
from ..verify.margin import delay_margin
from ._timing import timed

__all__ = ["run"]


def _hurwitz_pair(rng, n):
    M0 = rng.standard_normal((n, n))
    M0 -= (np.max(np.linalg.eigvals(M0).real) + 0.5) * np.eye(n)
    return M0, rng.standard_normal((n, n))


def _delay_pair(rng, n):
    while True:
        A, Ad = rng.standard_normal((n, n)), rng.standard_normal((n, n))
        if np.max(np.linalg.eigvals(A + Ad).real) < 0:
            return A, Ad


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_inf = np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b))
    with np.errstate(invalid="ignore"):
        d = np.where(both_inf, 0.0, np.abs(a - b) / np.maximum(1e-300, np.abs(b)))
    return float(np.max(d)) if d.size else 0.0


def run(repeats: int = 3, quick: bool = False) -> list[dict]:
    """Time both Lemma 2.1 forms and both delay-margin methods.

    Parameters
    ----------
    repeats : int
        Timed repetitions per case (the runner reports the median).
    quick : bool
        Fewer sizes (for smoke runs).

    Returns
    -------
    list of dict
        Rows ``{"case", "method", "n", "times", "agreement"}``.

    Examples
    --------
    >>> rows = run(repeats=1, quick=True)
    >>> sorted({r["method"] for r in rows})
    ['bialternate', 'exact', 'fst', 'kronecker']
    """
    rng = np.random.default_rng(20261213)
    rows = []
    sizes = (3, 6) if quick else (3, 5, 8, 12, 16, 20)
    for n in sizes:
        M0, M1 = _hurwitz_pair(rng, n)
        res = {}
        for method in ("kronecker", "bialternate"):
            times, res[method] = timed(lambda: tolerable_bound(M0, M1, method=method), repeats)
            rows.append({"case": f"tolerable_bound n={n}", "method": method, "n": n, "times": times})
        agree = _rel(res["bialternate"], res["kronecker"])
        for row in rows[-2:]:
            row["agreement"] = agree
            row["interval"] = list(res[row["method"]])
    for n in ((1, 3) if quick else (1, 2, 3, 4, 6, 8)):
        A, Ad = _delay_pair(rng, n)
        res = {}
        for method in ("exact", "fst"):
            times, res[method] = timed(lambda: delay_margin(A, Ad, method=method), repeats)
            rows.append({"case": f"delay_margin n={n}", "method": method, "n": n, "times": times})
        agree = _rel(res["exact"].tau, res["fst"].tau)
        for row in rows[-2:]:
            row["agreement"] = agree
            row["tau"] = float(res[row["method"]].tau)
    threads = os.environ.get("OPENBLAS_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "default"))
    for row in rows:
        row["blas_threads"] = threads
    return rows


def main() -> None:  # pragma: no cover - printing only
    rows = run()
    print(f"{'case':28s} {'method':12s} {'median [ms]':>12s} {'rel. diff':>10s}  value")
    for r in rows:
        med = 1e3 * float(np.median(r["times"]))
        val = r.get("interval", r.get("tau"))
        print(f"{r['case']:28s} {r['method']:12s} {med:12.3f} {r['agreement']:10.1e}  {val}")


if __name__ == "__main__":  # pragma: no cover
    main()
