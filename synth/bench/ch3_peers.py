"""Controller design against tdcpy's ``minimize_spectral_abscissa`` (issue 12).

Same problem, same start point, both tools, in one run: for every problem
the table gives the abscissa of the start point as each tool computes it (a
sanity check of the parameter mapping), the final abscissa of each synth
back-end and of tdcpy -- every final controller certified by
:func:`synth.verify.certify.certify_delay_loop`, the independent verifier --
and the wall times (synth: the whole ``stabilize`` call, its own certificate
included; tdcpy: its optimizer only; the bench's certificate of tdcpy's
controller is not counted).

tdcpy (GPL-3, pure Python) is imported here only, guarded; without it the
rows say ``tdcpy not installed`` and only synth runs.

Parameter mapping.  tdcpy's controller is ``K`` of shape
``(nc + nu, nc + ny, n_delays) = [[Ac, Bc], [Cc, Dc]]`` on delays ``hK``,
closing ``u = K y`` around the DDAE plant ``x' = A x + B u(t - tau_a)``,
``y = x(t - tau_s)``.  synth's controllers map as

* :class:`~synth.StaticGain` ``K``: ``nc = 0``, ``Dc = K``, ``hK = (0,)``;
* :class:`~synth.DynamicController`: ``[[Ac, Bc], [Cc, Dc]]``, ``hK = (0,)``
  (synth's loop ``u = Cc z(t - tau_a) + Dc x(t - tau_a - tau_s)`` is the same);
* :class:`~synth.ArtificialDelayController` (thesis eq. 3.11, internal delay
  ``xc(t - tau_c)``): ``hK = (0, tau_c)``, ``K[:, :, 0] = [[0, Bc], [Cc, 0]]``,
  ``K[:, :, 1] = [[Ac, 0], [0, 0]]`` -- tdcpy does represent it.

``minimize_spectral_abscissa`` ignores a mask on retarded loops (it calls
``design_bfgs`` without one), so structured problems (the artificial-delay
loops, the fixed rows of the docstring twin) call ``design_bfgs`` -- the
function ``minimize_spectral_abscissa`` runs, same L-BFGS-B defaults --
with the mask; unstructured ones call ``minimize_spectral_abscissa``.  With
an all-zero ``K0`` tdcpy silently starts from ``Dc = 0.01``; the "zero gain"
problem therefore starts both tools from ``0.01`` explicitly.

synth's plant class has no delayed *state* term, so tdcpy's docstring
examples (``x' = A0 x + A1 x(t - 1) + B u(t - 0.5)``, and ``P1 x(t - 0.5)``
with an undelayed gain) run as tdcpy-only rows (still certified here) plus
twins whose state delay equals the loop delay, which both tools represent.

Run ``python -m synth.bench.ch3_peers`` (``--quick``: fewer problems).
Benchmarks measure; tests check: nothing here asserts a time.
"""

from __future__ import annotations

import contextlib
import io
import time
from dataclasses import dataclass

import numpy as np

from ..controllers import ArtificialDelayController, DynamicController, StaticGain, delay_closed_loop
from ..design.delay.methods import DEFAULT_METHOD, METHODS, MINIMIZE, PENDING, stabilize
from ..spectrum import rightmost_roots
from ..systems import DelayedFeedbackPlant, DelaySystem
from ..verify.certify import certify_delay_loop

__all__ = ["Problem", "problems", "tdcpy_only", "to_tdcpy", "from_tdcpy", "run", "table"]


@dataclass(frozen=True)
class Problem:
    """One design problem: plant, start controller, free parameters (None: all)."""

    name: str
    plant: DelayedFeedbackPlant
    controller0: object
    free: tuple | None = None
    note: str = ""
    quick: bool = False


def _rand_plant(n: int, m: int, tau_a: float, tau_s: float, seed: int) -> DelayedFeedbackPlant:
    """Seeded ``A = G / sqrt(n) + 0.3 I`` (some unstable modes), ``B`` standard normal."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n) + 0.3 * np.eye(n)
    return DelayedFeedbackPlant(A=A, B=rng.standard_normal((n, m)), tau_a=tau_a, tau_s=tau_s)


def _dynamic0(n: int, m: int, nc: int, seed: int) -> DynamicController:
    rng = np.random.default_rng(seed)
    return DynamicController(Ac=-np.eye(nc), Bc=0.1 * rng.standard_normal((nc, n)),
                             Cc=0.1 * rng.standard_normal((m, nc)), Dc=0.01 * np.ones((m, n)))


def _all_free(c) -> tuple:
    return tuple(c.parameter_names)


def _docstring_twin() -> Problem:
    """tdcpy's ``minimize_spectral_abscissa`` docstring plant with its state delay 1 moved to 0.5.

    ``x' = A0 x + I x(t - 0.5) + Bu u(t - 0.5)``, ``u = K x``: synth holds the
    ``I x(t - 0.5)`` term as a second input channel ``[Bu, I]`` with a fixed
    gain row block ``I`` (free: the first row).
    """
    A0 = np.diag([-1.0, -2.0])
    Bu = np.array([[-0.1], [-0.2]])
    plant = DelayedFeedbackPlant(A=A0, B=np.hstack([Bu, np.eye(2)]), tau_a=0.5, tau_s=0.0)
    K = np.vstack([0.01 * np.ones((1, 2)), np.eye(2)])
    return Problem("tdcpy docstring (minimize), state delay 0.5", plant, StaticGain(K), free=("K[0,0]", "K[0,1]"),
                   note="twin: the docstring's state delay 1 set to the input delay 0.5")


def problems(quick: bool = False) -> list[Problem]:
    """The benchmark problems (both tools can represent each one).

    Examples
    --------
    >>> [p.name for p in problems(quick=True)]
    ['static a=1 b=2 tau=0.5', '4-state 2-input, tau_a=0.2 tau_s=0.1, start 0.01']
    """
    t = 0.3565
    p4 = _rand_plant(4, 2, 0.2, 0.1, seed=4)
    out = [
        Problem("ex3.4 tau=0.3565", DelayedFeedbackPlant.scalar(2.0, 1.0, t, t),
                ArtificialDelayController.scalar(-1.0, -1.0, t), note="artificial delay tau_c; thesis Ex. 3.4"),
        Problem("ex3.5 tau_a=0.348 tau_s=tau_c=0.724", DelayedFeedbackPlant.scalar(2.0, 1.0, 0.348, 0.724),
                ArtificialDelayController.scalar(-1.0, -1.0, 0.724), note="thesis Sec. 3.5.2 / Fig. 3.11 point"),
        Problem("ex3.6 tau_a=0.30 tau_s=0.25 tau_c=0.34", DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25),
                ArtificialDelayController.scalar(-1.0, -1.0, 0.34), note="thesis Ex. 3.6, three delays"),
        Problem("static a=1 b=2 tau=0.5", DelayedFeedbackPlant.scalar(1.0, 2.0, 0.3, 0.2), StaticGain([[-0.1]]),
                note="optimum a - 1/tau = -1 (Lambert W)", quick=True),
        Problem("4-state 2-input, tau_a=0.2 tau_s=0.1, start 0.01", p4, StaticGain(0.01 * np.ones((2, 4))),
                note="issue 12's plant kind; tdcpy's substitute for a zero start", quick=True),
    ]
    for n, seed in ((6, 6), (8, 8), (10, 10)):
        p = _rand_plant(n, 2, 0.2, 0.0, seed=seed)
        k0 = 0.01 * np.random.default_rng(100 + seed).standard_normal((2, n))
        out.append(Problem(f"MIMO n={n} m=2 input delay 0.2, static", p, StaticGain(k0)))
    p5 = _rand_plant(5, 2, 0.2, 0.0, seed=5)
    for nc in (1, 2):
        c0 = _dynamic0(5, 2, nc, seed=50 + nc)
        out.append(Problem(f"MIMO n=5 m=2 input delay 0.2, order {nc}", p5, c0, free=_all_free(c0)))
    P0 = np.diag([-1.0, -2.0])
    P1 = np.diag([-0.5, -0.5])
    out.append(Problem("tdcpy docstring (design_bfgs), hK=0.5", DelayedFeedbackPlant(A=P0, B=np.eye(2), tau_a=0.5),
                       StaticGain(P1 + 0.01 * np.ones((2, 2))),
                       note="twin: gain delay 0.5 = state delay, synth K = P1 + K_tdcpy"))
    out.append(_docstring_twin())
    return [p for p in out if p.quick] if quick else out


# --------------------------------------------------------------------------- tdcpy mapping

def _ddae(plant: DelayedFeedbackPlant, extra: tuple = ()):
    """tdcpy DDAE ``x' = A x + sum extra + B u(t - tau_a)``, ``y = x(t - tau_s)``."""
    from tdcpy import DDAE

    n, m = plant.n, plant.m
    mats = [plant.A] + [M for M, _ in extra]
    hA = [0.0] + [h for _, h in extra]
    return DDAE(A=np.stack(mats, axis=2), hA=np.array(hA), B=plant.B[:, :, None], hB=np.array([plant.tau_a]),
                C=np.eye(n)[:, :, None], hC=np.array([plant.tau_s]), D=np.zeros((n, m, 1)), hD=np.array([0.0]))


def to_tdcpy(plant: DelayedFeedbackPlant, c, free) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """``(order, K0, hK, mask)`` of synth controller ``c`` with free parameter names ``free`` (None: all).

    Examples
    --------
    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.2)
    >>> order, K0, hK, mask = to_tdcpy(p, ArtificialDelayController.scalar(-1.0, -2.0, 0.4), None)
    >>> order, K0.shape, hK.tolist(), float(K0[0, 0, 1]), float(K0[0, 1, 0]), int(mask.sum())
    (1, (2, 2, 2), [0.0, 0.4], -1.0, -2.0, 2)
    """
    names = set(c.parameter_names if free is None else free)
    n, m = plant.n, plant.m
    if isinstance(c, StaticGain):
        K0, hK = c.K[:, :, None].copy(), np.array([0.0])
        mask = np.array([[f"K[{i},{j}]" in names for j in range(n)] for i in range(m)])[:, :, None]
        return 0, K0, hK, mask
    nc = c.order
    K0 = np.zeros((nc + m, nc + n, 1 if isinstance(c, DynamicController) else 2))
    mask = np.zeros(K0.shape, dtype=bool)

    def put(key, rows, cols, k):
        M = getattr(c, key)
        K0[rows, cols, k] = M
        mask[rows, cols, k] = [[f"{key}[{i},{j}]" in names for j in range(M.shape[1])] for i in range(M.shape[0])]

    top, bot, left, right = slice(0, nc), slice(nc, nc + m), slice(0, nc), slice(nc, nc + n)
    if isinstance(c, DynamicController):
        for key, r, s in (("Ac", top, left), ("Bc", top, right), ("Cc", bot, left), ("Dc", bot, right)):
            put(key, r, s, 0)
        return nc, K0, np.array([0.0]), mask
    put("Ac", top, left, 1)
    put("Bc", top, right, 0)
    put("Cc", bot, left, 0)
    return nc, K0, np.array([0.0, c.tau_c]), mask


def from_tdcpy(c0, K: np.ndarray):
    """synth controller of ``c0``'s type read from tdcpy's ``K`` (inverse of :func:`to_tdcpy`)."""
    if isinstance(c0, StaticGain):
        return StaticGain(K[:, :, 0])
    nc = c0.order
    if isinstance(c0, DynamicController):
        return DynamicController(Ac=K[:nc, :nc, 0], Bc=K[:nc, nc:, 0], Cc=K[nc:, :nc, 0], Dc=K[nc:, nc:, 0])
    return ArtificialDelayController(Ac=K[:nc, :nc, 1], Bc=K[:nc, nc:, 0], tau_c=c0.tau_c, Cc=K[nc:, :nc, 0])


def _tdcpy_design(ddae, order: int, K0, hK, mask) -> tuple[np.ndarray, float, float, str]:
    """Run tdcpy from ``K0``; ``(K, tdcpy's own final abscissa, seconds, entry point)``."""
    from tdcpy import ClosedLoop
    from tdcpy.stabopt.controller_bfgs import design_bfgs, minimize_spectral_abscissa

    out = io.StringIO()  # tdcpy prints ("disp": True is hard-wired in its retarded branch)
    with contextlib.redirect_stdout(out):
        t0 = time.perf_counter()
        if mask.all():
            sol = minimize_spectral_abscissa(ddae, order, K0=K0.copy(), hK=hK, n_delays=hK.size)
            entry = "minimize_spectral_abscissa"
        else:
            cl = ClosedLoop(ddae, order, list(range(ddae.n_outputs)), list(range(ddae.n_inputs)), K0=K0.copy(), hK=hK)
            sol = design_bfgs(cl.E, cl._A, cl._hA, K0.copy(), hK, cl.BB, cl.CC, mask=mask, method="L-BFGS-B",
                              options={"disp": True})
            entry = "design_bfgs (masked)"
        sec = time.perf_counter() - t0
    return np.asarray(sol.x).reshape(K0.shape), float(sol.fun), sec, entry


def _tdcpy_start_abscissa(ddae, order, K0, hK, mask) -> float:
    from tdcpy import ClosedLoop
    from tdcpy.stabopt.gradients import func_sa

    cl = ClosedLoop(ddae, order, list(range(ddae.n_outputs)), list(range(ddae.n_inputs)), K0=K0.copy(), hK=hK)
    return float(func_sa(K0.reshape(-1), cl.E, cl._A, cl._hA, hK, mask, cl.BB, cl.CC)[0])


def _tdcpy_available() -> str | None:
    try:
        import tdcpy
    except ImportError:
        return None
    return getattr(tdcpy, "__version__", "unknown")


# --------------------------------------------------------------------------- rows

def _cert_row(build) -> tuple[float, str]:
    """Certified abscissa and status of the loop ``build()`` makes; a loop the data model rejects
    (e.g. gains so large that ``tau * norm > 1e5``) is a row saying so, not a crash of the benchmark."""
    try:
        system = build()
    except ValueError as exc:
        return float("nan"), f"rejected ({' '.join(str(exc).split())[:80]})"
    cert = certify_delay_loop(system)
    return (float("nan") if cert.value is None else float(cert.value)), cert.status.value


def _synth_rows(pr: Problem, methods, repeats: int) -> list[dict]:
    rows = []
    for method in methods:
        times, r = [], None
        try:
            for _ in range(repeats):
                t0 = time.perf_counter()
                r = stabilize(pr.plant, pr.controller0, method=method, target=MINIMIZE, free=pr.free)
                times.append(time.perf_counter() - t0)
        except ValueError as exc:  # a back-end that raises is a finding of the benchmark, recorded as a row
            rows.append({"method": method, "times": times, "abscissa": float("nan"), "certificate": "-",
                         "status": "RAISED", "note": f"{type(exc).__name__}: {' '.join(str(exc).split())[:100]}"})
            continue
        rows.append({"method": method, "times": times, "abscissa": r.abscissa,
                     "certificate": r.certificate.status.value, "status": r.status.name})
    return rows


def _peer_failed(exc: Exception) -> dict:
    """A tdcpy run that raised: recorded, not fatal (the other rows still run)."""
    return {"method": "tdcpy", "abscissa": float("nan"), "certificate": "-",
            "note": f"tdcpy raised {type(exc).__name__}: {str(exc)[:80]}"}


def _peer_row(pr: Problem, repeats: int) -> dict | None:
    order, K0, hK, mask = to_tdcpy(pr.plant, pr.controller0, pr.free)
    dd = _ddae(pr.plant)
    times = []
    try:
        for _ in range(repeats):
            K, fun, sec, entry = _tdcpy_design(dd, order, K0, hK, mask)
            times.append(sec)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError, AssertionError) as exc:
        return _peer_failed(exc)
    ctrl = from_tdcpy(pr.controller0, K)
    kept = bool(np.allclose(K[~mask], K0[~mask]))  # fixed entries untouched (structure kept)
    absc, status = _cert_row(lambda: delay_closed_loop(pr.plant, ctrl))
    start = _tdcpy_start_abscissa(dd, order, K0, hK, mask)
    return {"method": "tdcpy", "entry": entry, "times": times, "abscissa": absc, "certificate": status,
            "tdcpy_own_abscissa": fun, "structure_kept": kept, "start_tdcpy": start}


def _goal(method: str, absc: dict, med: dict, peer: dict, certs: dict) -> dict:
    """Issue 12's goal for one back-end: certified, not worse than tdcpy (1e-6 relative), <= half its time."""
    tp = float(np.median(peer["times"]))
    a = absc[method]
    not_worse = certs[method] == "certified" and bool(a <= peer["abscissa"] + 1e-6 * max(1.0, abs(a)))
    return {f"ratio_{method}": med[method] / tp, f"goal_{method}": bool(not_worse and med[method] <= 0.5 * tp)}


def _summary(pr: Problem, synth_rows: list[dict], peer: dict | None, start_synth: float) -> dict:
    med = {r["method"]: float(np.median(r["times"])) for r in synth_rows}
    absc = {r["method"]: r["abscissa"] for r in synth_rows}
    certs = {r["method"]: r["certificate"] for r in synth_rows}
    ok = [k for k in absc if certs[k] == "certified"] or list(absc)
    best = min(ok, key=lambda k: (absc[k], med[k]))  # best *certified* back-end
    row = {"case": pr.name, "method": f"summary (default {DEFAULT_METHOD})", "start_synth": start_synth,
           "abscissa": absc[DEFAULT_METHOD], "best_synth_method": best, "best_synth_abscissa": absc[best],
           "note": pr.note}
    if peer is not None and "times" in peer:
        row |= {"start_tdcpy": peer["start_tdcpy"], "start_diff": abs(start_synth - peer["start_tdcpy"]),
                "tdcpy_abscissa": peer["abscissa"], "tdcpy_s": float(np.median(peer["times"]))}
        for m in dict.fromkeys((DEFAULT_METHOD, "hybrid")):
            if m in absc:
                row |= _goal(m, absc, med, peer, certs)
    return row


def _tdcpy_only_rows(repeats: int) -> list[dict]:
    """tdcpy's docstring examples as shipped (a plant state delay synth's plant class cannot hold)."""
    rows = []
    for name, system_of, dd, K0, hK, order in tdcpy_only():
        mask = np.ones(K0.shape, dtype=bool)
        times = []
        try:
            for _ in range(repeats):
                K, fun, sec, entry = _tdcpy_design(dd, order, K0, hK, mask)
                times.append(sec)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError, AssertionError) as exc:
            rows.append({"case": name} | _peer_failed(exc))
            continue
        absc, status = _cert_row(lambda: system_of(K))
        rows.append({"case": name, "method": "tdcpy", "entry": entry, "times": times, "abscissa": absc,
                     "certificate": status, "tdcpy_own_abscissa": fun,
                     "note": "synth: not representable (DelayedFeedbackPlant has no delayed state term)"})
    return rows


def tdcpy_only():
    """``(name, K -> synth DelaySystem, tdcpy DDAE, K0, hK, order)`` of tdcpy's docstring examples."""
    from tdcpy import DDAE

    A0, Bu = np.diag([-1.0, -2.0]), np.array([[-0.1], [-0.2]])
    d1 = DDAE(A=np.stack([A0, np.eye(2)], axis=2), hA=np.array([0.0, 1.0]), B=Bu[:, :, None], hB=np.array([0.5]),
              C=np.eye(2)[:, :, None], hC=np.array([0.0]), D=np.zeros((2, 1, 1)), hD=np.array([0.0]))
    P0, P1 = np.diag([-1.0, -2.0]), np.diag([-0.5, -0.5])
    d2 = DDAE(A=np.stack([P0, P1], axis=2), hA=np.array([0.0, 0.5]), B=np.eye(2)[:, :, None], hB=np.array([0.0]),
              C=np.eye(2)[:, :, None], hC=np.array([0.0]), D=np.zeros((2, 2, 1)), hD=np.array([0.0]))
    return [
        ("tdcpy docstring (minimize) as shipped, start 0.01",
         lambda K: DelaySystem(A0, [(np.eye(2), 1.0), (Bu @ K[:, :, 0], 0.5)]), d1, 0.01 * np.ones((1, 2, 1)),
         np.array([0.0]), 0),
        ("tdcpy docstring (design_bfgs) as shipped, start 0.01",
         lambda K: DelaySystem(P0 + K[:, :, 0], [(P1, 0.5)]), d2, 0.01 * np.ones((2, 2, 1)), np.array([0.0]), 0),
    ]


def run(repeats: int = 1, quick: bool = False, methods: tuple | None = None, peers: bool = True,
        only: tuple | None = None, echo=None) -> list[dict]:
    """Rows per problem: one per synth back-end, one for tdcpy, one summary (side by side).

    ``methods``: synth back-ends (default: all, :data:`PENDING` ones included);
    ``peers=False`` skips tdcpy; ``only``: problem names; ``echo(rows)`` after each problem.

    Examples
    --------
    >>> rows = run(quick=True, methods=("nelder-mead",), peers=False, only=("static a=1 b=2 tau=0.5",))
    >>> [r["method"] for r in rows], round(rows[0]["abscissa"], 4)
    (['hybrid', 'nelder-mead', 'tdcpy', 'summary (default hybrid)'], -1.0)
    """
    version = _tdcpy_available() if peers else None
    methods = tuple(METHODS) + tuple(PENDING) if methods is None else tuple(methods)
    if DEFAULT_METHOD not in methods:
        methods = (DEFAULT_METHOD,) + methods
    rows: list[dict] = []
    for pr in problems(quick):
        if only is not None and pr.name not in only:
            continue
        start = rightmost_roots(delay_closed_loop(pr.plant, pr.controller0), count=1, certify=False).abscissa
        srows = _synth_rows(pr, methods, repeats)
        peer = _peer_row(pr, repeats) if version else None
        rows += [{"case": pr.name} | r for r in srows]
        rows.append({"case": pr.name, "method": "tdcpy", "note": "tdcpy not installed" if peers else "skipped"}
                    if peer is None
                    else {"case": pr.name, "tdcpy_version": version} | peer)
        rows.append(_summary(pr, srows, peer, float(start)))
        if echo is not None:
            echo(rows[-len(srows) - 2:])
    if version and not quick and only is None:
        rows += _tdcpy_only_rows(repeats)
    return rows


def table(rows: list[dict]) -> str:
    """Plain-text table of :func:`run` rows."""
    out = [f"{'case':46s} {'method':26s} {'median s':>9s} {'abscissa':>12s} {'cert':>9s}  extra"]
    for r in rows:
        med = float(np.median(r["times"])) if "times" in r else float("nan")
        extra = ""
        if r["method"].startswith("summary"):
            extra = (f"start {r['start_synth']:.6f}/{r.get('start_tdcpy', float('nan')):.6f} "
                     f"best {r['best_synth_method']} {r['best_synth_abscissa']:.6f} "
                     f"tdcpy {r.get('tdcpy_abscissa', float('nan')):.6f} " + " ".join(
                         f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                         for k, v in r.items() if k.startswith(("ratio_", "goal_"))))
        elif r["method"] == "tdcpy" and "entry" in r:
            extra = f"{r['entry']}, own {r['tdcpy_own_abscissa']:.6f}, structure kept {r.get('structure_kept')}"
        else:
            extra = r.get("note", "") if r["method"] == "tdcpy" else ""
        out.append(f"{r['case'][:46]:46s} {r['method'][:26]:26s} {med:9.3f} {r.get('abscissa', float('nan')):12.6f} "
                   f"{r.get('certificate', '-'):>9s}  {extra}")
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--methods", nargs="*", default=None)
    args = ap.parse_args()
    rows = run(repeats=args.repeats, quick=args.quick, methods=args.methods,
               echo=lambda rs: print(table(rs), flush=True))
    print(table([r for r in rows if "case" in r and r["method"] == "tdcpy" and r["case"].endswith(("shipped, start 0.01",))]))
