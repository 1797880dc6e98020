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

__all__ = ["run", "thesis_loops", "random_system", "peer_loops", "peer_rows", "scaling_rows"]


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


def _fig311_gains() -> tuple[float, float]:
    """Gains ``(a_c, b_c)`` minimizing the abscissa at ``tau_a = 0.348, tau_s = tau_c = 0.724`` (Nelder-Mead)."""
    from scipy.optimize import minimize

    plant = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.348, 0.724)

    def alpha(p):
        loop = delay_closed_loop(plant, ArtificialDelayController.scalar(a_c=p[0], b_c=p[1], tau_c=0.724))
        return spectral_abscissa(loop, certify=False)

    best = minimize(alpha, [-5.2229, -10.4469], method="Nelder-Mead", options=dict(xatol=1e-6, fatol=1e-9))
    return float(best.x[0]), float(best.x[1])


def peer_loops() -> dict[str, DelaySystem]:
    """The three thesis loops of issue 12 (Ex. 3.4: 1 delay, Ex. 3.6: 3 delays, Fig. 3.11: 2 delays)."""
    p34 = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3565, 0.3565)
    p36 = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25)
    a_c, b_c = _fig311_gains()
    return {
        "Ex 3.4 (1 delay)": delay_closed_loop(p34, ArtificialDelayController.scalar(-6.9719, -13.9439, 0.3565)),
        "Ex 3.6 (3 delays)": delay_closed_loop(p36, ArtificialDelayController.scalar(-5.2229, -10.4469, 0.34)),
        f"Fig 3.11 (2 delays, a_c={a_c:.4f}, b_c={b_c:.4f})": delay_closed_loop(
            DelayedFeedbackPlant.scalar(2.0, 1.0, 0.348, 0.724), ArtificialDelayController.scalar(a_c, b_c, 0.724)),
    }


def _tds(s: DelaySystem):
    import tdscontrol

    return tdscontrol.tds([np.asfortranarray(s.A0)] + [np.asfortranarray(M) for M in s.matrices],
                          [0.0] + list(s.delays))


def peer_rows(repeats: int = 5, quick: bool = False) -> list[dict]:
    """Default (certified) ``spectral_abscissa`` against ``tdscontrol.roots`` side by side.

    ``tdscontrol.roots(tds, r)`` returns the roots in ``Re >= r``; it is given
    ``r = alpha_ref - 0.5`` (it is told where to look: favourable to it) and,
    for the thesis loops, also ``r = -1``.  The reference ``alpha_ref`` is a
    fixed high degree (``3 x`` the default, at least 100) of synth's own
    collocation with Newton.  Each repeat times synth and then the peer
    (interleaved, so both see the same load); the ratio is of the medians, and
    ``load`` is the 1-minute load average at the start of the row.  ``floor``
    is a bare ``numpy.linalg.eigvals`` of the collocation matrix synth used:
    the part of a call no Python overhead can remove.  Without tdscontrol
    installed the peer columns are None and the row says so.
    """
    try:
        import tdscontrol
        from importlib.metadata import version

        peer = f"tdscontrol {version('tdscontrol')}"
    except ImportError:
        tdscontrol, peer = None, None
    from ..spectrum.collocation import generator_matrix

    cases = dict(peer_loops())
    sizes = ((2, 1), (6, 2), (10, 3)) if quick else tuple((n, k) for n in (2, 4, 6, 8, 10) for k in (1, 2, 3))
    for n, k in sizes:
        cases[f"random n={n}, {k} delays"] = random_system(n, k, seed=7)
    budget = 0.01 if quick else 0.05
    rows = []
    for name, s in cases.items():
        load = os.getloadavg()[0]
        rr = rightmost_roots(s, count=1)
        ref = rightmost_roots(s, count=1, degree=max(100, 3 * rr.degree), certify=False).abscissa
        M = generator_matrix(s, rr.degree)
        fns = {"synth": lambda: spectral_abscissa(s), "floor": lambda: np.linalg.eigvals(M)}
        if tdscontrol is not None:
            T = _tds(s)
            fns["tds r=alpha-0.5"] = lambda: np.asarray(tdscontrol.roots(T, ref - 0.5))
            if name.startswith(("Ex", "Fig")):
                fns["tds r=-1"] = lambda: np.asarray(tdscontrol.roots(T, -1.0))
        times, outs = _interleaved(fns, repeats, budget)
        a_syn = outs["synth"]
        row = {"case": name, "method": "spectral_abscissa (certified)", "n": s.n, "delays": len(s.delays),
               "times": times["synth"], "certified": rr.certified, "degree": rr.degree, "abscissa": a_syn,
               "rel_err": abs(a_syn - ref) / max(abs(ref), 1e-300), "peer": peer or "tdscontrol not installed",
               "load": load, "floor_median_s": float(np.median(times["floor"]))}
        for label in [k for k in fns if k.startswith("tds")]:
            z = outs[label]
            a_p = float(np.max(z.real)) if z.size else float("nan")
            row[f"{label} median_s"] = float(np.median(times[label]))
            row[f"{label} rel_err"] = abs(a_p - ref) / max(abs(ref), 1e-300)
            row[f"ratio synth/{label}"] = float(np.median(times["synth"]) / np.median(times[label]))
        rows.append(row)
    return rows


def _interleaved(fns: dict, repeats: int, budget: float) -> tuple[dict, dict]:
    """Per-call seconds of each function, the functions taking turns within every repeat."""
    inner, outs = {}, {}
    for key, fn in fns.items():
        t0 = time.perf_counter()
        outs[key] = fn()
        inner[key] = max(1, min(200, int(budget / max(time.perf_counter() - t0, 1e-6))))
    times = {key: [] for key in fns}
    for _ in range(repeats):
        for key, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(inner[key]):
                fn()
            times[key].append((time.perf_counter() - t0) / inner[key])
    return times, outs


def scaling_rows(repeats: int = 1, quick: bool = False) -> list[dict]:
    """Certified ``spectral_abscissa`` cost for ``n = 2..100`` and ``1..5`` delays (random_system)."""
    rows = []
    ns = (2, 10) if quick else (2, 5, 10, 20, 50, 100)
    ks = (1, 3) if quick else (1, 2, 3, 4, 5)
    for n in ns:
        for k in ks:
            s = random_system(n, k)
            load = os.getloadavg()[0]
            t0 = time.perf_counter()
            rr = rightmost_roots(s, count=1)
            first = time.perf_counter() - t0
            times = [first] + [_timed(lambda: rightmost_roots(s, count=1)) for _ in range(max(0, repeats - 1))]
            rows.append({"case": f"scaling n={n}, {k} delays", "method": "rightmost_roots count=1 (certified)",
                         "n": n, "delays": k, "times": times, "degree": rr.degree, "size": n * (rr.degree + 1),
                         "used": rr.method, "certified": rr.certified, "attempts": rr.attempts,
                         "abscissa": rr.abscissa, "load": load})
    return rows


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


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
            # the row's flag comes from the same kind of call: spectral_abscissa's default is certified
            rr = rightmost_roots(s, count=6 if "count" in method else 1, certify="certify=False" not in method)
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
    rows += peer_rows(repeats, quick)
    rows += scaling_rows(1 if quick else min(repeats, 3), quick)
    threads = os.environ.get("OPENBLAS_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "default"))
    for row in rows:
        row["blas_threads"] = threads
    return rows


def main() -> None:  # pragma: no cover - printing only
    rows = run()
    for r in rows:
        if "peer" in r:
            ratios = {k: round(v, 3) for k, v in r.items() if k.startswith("ratio")}
            print(f"{r['case']:52s} synth {1e3 * float(np.median(r['times'])):8.3f} ms (eig floor "
                  f"{1e3 * r['floor_median_s']:.3f}) rel.err {r['rel_err']:.1e} certified={r['certified']} "
                  f"load {r['load']:.1f} {ratios or r['peer']}")
    rows = [r for r in rows if "peer" not in r]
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
