"""Chapter-2 report section: thesis claim vs synth, stability intervals, simulations.

``render(result, outdir) -> (markdown, figures)`` for one uncertain-plant
example.  It reads the certified design records of the
:class:`~synth.design.base.ExampleResult`; the figures' own data (the
spectral abscissa of ``M0 + r M1`` on a grid, a matrix-exponential
trajectory) are computed here from the records' controllers
(:func:`abscissa_data`, :func:`simulation_data`: what is drawn) and drawn on
linear axes with a zoom on the near-zero abscissas (a diverging trajectory
stops at 1e6 with a marker; simulation horizons follow the slowest decay
rate).  Interval ends are marked; thesis test points are drawn on the
curves they refer to.
"""

from __future__ import annotations
from .plotting import pyplot as _plt
from .plotting import save as _save

import math
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from ..controllers import DynamicController, StaticGain, uncertain_closed_loop
from .claims import compare
from .outcomes import outcome_lines
from .fmt import section_rows  # the claims live on the front page
from .fmt import interval, num
from .fmt import table as _table

__all__ = ["render", "abscissa_curve", "objective_lines", "abscissa_data", "simulation_data", "ZOOM"]

_FIGS = {"ex2_1": ("Fig. 2.1", "Fig. 2.2"), "ex2_2": ("Fig. 2.3", "Fig. 2.4"), "ex2_3": ("Fig. 2.5", "Fig. 2.6")}


def _controller(d):
    c = d.controller if hasattr(d, "controller") else d
    fam = d.family if hasattr(d, "family") else d.get("family")
    if fam in ("static", "quadratic") or "Ac" not in c:
        return StaticGain(c["Dc"])
    return DynamicController(Ac=c["Ac"], Bc=c["Bc"], Cc=c["Cc"], Dc=c["Dc"])


def abscissa_curve(plant, design, r: np.ndarray) -> np.ndarray:
    """``max Re eig(M0 + r M1)`` of a design (record or ``{"family", "Dc", ...}``) on the grid ``r``.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> abscissa_curve(p, {"family": "static", "Dc": [[-2.0]]}, np.array([0.0, 1.0])).tolist()
    [-1.0, -3.0]
    """
    M0, M1 = uncertain_closed_loop(plant, _controller(design))
    return np.array([np.max(np.linalg.eigvals(M0 + x * M1).real) for x in r])


def _end(v, sign):
    return sign * math.inf if v is None else float(v)


def _label(d) -> str:
    fam = d.family if d.family != "dynamic" else f"dynamic n_c={d.controller.get('order')}"
    if d.source == "thesis":
        return f"{fam}, thesis {d.info.get('equation') or 'printed'} (curve by synth)"
    return f"{fam} (synth)"


def _thesis_marks(ax, result, span: float) -> None:
    """The thesis's own interval ends (printed designs, static limit) as black markers on the r axis."""
    th = result.problem.thesis or {}
    printed = [float(e) for d in th.get("designs", []) for e in (d.get("r_min"), d.get("r_max"))
               if e is not None and abs(float(e)) <= span]
    if printed:
        ax.plot(printed, [0.0] * len(printed), "*", color="k", ms=10, mfc="none", zorder=5,
                label="thesis: printed interval ends")
    lim = th.get("static_limit")
    if lim is not None and float(lim) <= span:
        ax.plot([-float(lim), float(lim)], [0.0, 0.0], "P", color="k", ms=8, mfc="none", zorder=5,
                label=f"thesis: static limit |r| < {num(lim)}")


#: half-height of the zoom panel of the abscissa figure: near-zero abscissas (marginal designs) are read there
ZOOM = 0.05


def abscissa_data(result) -> dict:
    """What the abscissa figure draws: the grid, each design's curve, its interval ends, and the two axes.

    The left panel is linear over the whole range; the right panel is linear on ``|abscissa| <= ZOOM``
    (with the decay line ``-MARGINAL_DECAY``), so that a curve that barely dips below zero is visible
    (no symlog axis, which compresses exactly those values).
    """
    from .compare import MARGINAL_DECAY

    plant = result.problem.plant
    ends = [abs(e) for d in result.designs for e in (_end(d.values.get("r_min"), -1), _end(d.values.get("r_max"), 1))
            if math.isfinite(e)]
    span = min(max([2.0] + [1.25 * e for e in ends if e < 10]), 10.0)
    r = np.linspace(-span, span, 801)
    curves = [{"label": _label(d), "y": abscissa_curve(plant, d, r),
               "ends": [e for e in (_end(d.values.get("r_min"), -1), _end(d.values.get("r_max"), 1))
                        if math.isfinite(e) and abs(e) <= span]} for d in result.designs]
    finite = np.concatenate([c["y"][np.isfinite(c["y"])] for c in curves]) if curves else np.array([0.0])
    top = float(np.max(finite)) if finite.size else 1.0
    low = float(np.min(finite)) if finite.size else -1.0
    pad = 0.05 * max(top - low, 1e-3)
    return {"r": r, "curves": curves, "yscale": "linear", "ylim_full": (low - pad, top + pad),
            "ylim_zoom": (-ZOOM, ZOOM), "decay": MARGINAL_DECAY}


def _abscissa_figure(result, outdir: Path) -> str:
    plt = _plt()
    data = abscissa_data(result)
    r = data["r"]
    fig, (ax, az) = plt.subplots(1, 2, figsize=(12, 5.2))
    styles = ["-", "--", "-.", ":"]
    marks = ["o", "s", "^", "v", "D", "x", "<", ">"]
    for i, c in enumerate(data["curves"]):
        # distinct markers, offset per curve, keep curves that coincide (e.g. orders 2 and 3) distinguishable
        for a in (ax, az):
            ln = a.plot(r, c["y"], ls=styles[i % 4], lw=1.2, marker=marks[i % len(marks)], ms=4, mfc="none",
                        markevery=(7 * i, 60), label=c["label"] if a is ax else None)[0]
            for e in c["ends"]:
                a.plot([e], [0.0], "|", ms=14, mew=2, color=ln.get_color(), zorder=6)
    _thesis_marks(ax, result, float(r[-1]))
    for a in (ax, az):
        a.axhline(0.0, color="k", lw=0.6)
        a.set_yscale(data["yscale"])
        a.set_xlabel("uncertain parameter r (dimensionless)")
        a.grid(alpha=0.3)
    az.axhline(-data["decay"], color="gray", ls="--", lw=0.8, label=f"abscissa -{num(data['decay'])} (marginal "
                                                                       f"above it)")
    ax.set_ylim(*data["ylim_full"])
    az.set_ylim(*data["ylim_zoom"])
    ax.set_ylabel("spectral abscissa max Re λ(M0 + r M1) [1/s]")
    figs = [f for f in _FIGS.get(result.name, ()) if f]
    ref = f"the intervals behind thesis {' and '.join(figs)}" if figs else "no thesis figure"
    ax.set_title(f"{result.name}: max Re λ(M0 + r M1) of each design (linear); | = certified interval ends\n({ref})",
                 fontsize=8)
    az.set_title(f"zoom: |abscissa| ≤ {num(ZOOM)} (stable only with a decay rate near zero)",
                 fontsize=8)
    az.legend(fontsize=7, loc="lower right")
    # one legend below both panels (an axes artist, so the layout makes room for it): it hides no curve
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=2)
    return _save(fig, plt, outdir, f"{result.name}_abscissa.png")


def _norm_trajectory(M: np.ndarray, t: np.ndarray, cap: float = 1e6) -> np.ndarray:
    """``||exp(M t) x0||`` on ``t``; NaN (a gap) after the norm first exceeds ``cap``."""
    n = M.shape[0]
    x = np.ones(n) / math.sqrt(n)
    with np.errstate(over="ignore", invalid="ignore"):   # a fast-growing step overflows: the cap below cuts it
        step = sla.expm(M * (t[1] - t[0]))
    out = np.full(len(t), np.nan)
    for i in range(len(t)):
        with np.errstate(over="ignore", invalid="ignore"):
            v = float(np.linalg.norm(x))
        if not math.isfinite(v) or v > cap:
            break
        out[i] = v
        with np.errstate(over="ignore", invalid="ignore"):
            x = step @ x
    return out


def _panels(result):
    th = result.problem.thesis or {}
    by = lambda role: [d for d in result.designs if d.info.get("role") == role]  # noqa: E731
    panels = []
    figs = _FIGS.get(result.name, ("", ""))
    st = by("best-static")
    if st and th.get("static_test_points"):
        panels.append((st[0], list(th["static_test_points"]), f"thesis {figs[0]} test points"))
    for d in by("thesis-printed"):
        if th.get("dynamic_test_points"):
            panels.append((d, list(th["dynamic_test_points"]), f"thesis {figs[1]} test points"))
    dyn = [d for d in by("dynamic") if d.values.get("symmetric_bound")]
    if dyn:
        best = max(dyn, key=lambda d: d.values["symmetric_bound"])
        b = best.values["symmetric_bound"]
        panels.append((best, [-1.02 * b, -0.98 * b, 0.98 * b, 1.02 * b], "±2 % around synth's bound"))
    return panels


#: lower end of the simulation axes: below it a decaying trace leaves the axis (the title says so)
FLOOR = 1e-9
#: the horizon shows a decay by this factor at the slowest rate of the panel's stable points (exp(-4.6) = 1 %)
DECAY_E_FOLDS = 4.6
#: horizon bounds [s]
HORIZON = (20.0, 1e9)


def simulation_data(result) -> list[dict]:
    """What the simulation figure draws, per panel: the design, the points, each point's abscissa, the horizon.

    Each point's abscissa ``max Re λ(M0 + r M1)`` is the exact decay (growth) rate of its linear
    trace.  The horizon is ``DECAY_E_FOLDS / |slowest decay rate|`` of the panel's stable points (a
    stable trace visibly falls to 1 %), bounded by ``HORIZON``; a stable point that decays slower than
    the bound allows is named in the panel's caption.
    """
    out = []
    for d, pts, what in _panels(result):
        M0, M1 = uncertain_closed_loop(result.problem.plant, _controller(d))
        lo, hi = _end(d.values.get("r_min"), -1), _end(d.values.get("r_max"), 1)
        rates = [float(np.max(np.linalg.eigvals(M0 + r * M1).real)) for r in pts]
        stable_rates = [-a for a, r in zip(rates, pts) if lo < r < hi and a < 0]
        slow = min(stable_rates) if stable_rates else None
        t_final = HORIZON[0] if not slow else float(np.clip(DECAY_E_FOLDS / slow, *HORIZON))
        short = slow is not None and slow * t_final < DECAY_E_FOLDS * (1 - 1e-9)
        t = np.linspace(0.0, t_final, 401)
        traces = [_norm_trajectory(M0 + r * M1, t) for r in pts]
        out.append({"design": d, "points": list(pts), "rates": rates, "t": t, "traces": traces, "what": what,
                    "interval": (lo, hi), "slowest_decay": slow, "horizon_short": short})
    return out


def _verdict(r: float, lo: float, hi: float) -> str:
    """Inside the certified open interval: stable; within END_RTOL of an end: marginal (an axis eigenvalue
    there; its float abscissa's sign is noise); else unstable.

    >>> _verdict(0.9, -1.0, 1.0), _verdict(1.0, -1.0, 1.0000000000000016), _verdict(1.1, -1.0, 1.0)
    ('stable', 'marginal', 'unstable')
    """
    from .compare import END_RTOL

    if any(math.isfinite(e) and abs(r - e) <= END_RTOL * (1 + abs(e)) for e in (lo, hi)):
        return "marginal"
    return "stable" if lo < r < hi else "unstable"


def _simulation_figure(result, outdir: Path) -> tuple[str | None, list[list]]:
    panels = simulation_data(result)
    if not panels:
        return None, []
    plt = _plt()
    fig, axes = plt.subplots(1, len(panels), figsize=(4.5 * len(panels), 4.0), squeeze=False)
    rows = []
    for ax, P in zip(axes[0], panels):
        d, t, (lo, hi) = P["design"], P["t"], P["interval"]
        what = P["what"]
        for j, (r, y, a) in enumerate(zip(P["points"], P["traces"], P["rates"])):
            # traces that coincide (e.g. r = ±b of a symmetric loop) stay visible: own line style each
            ln = ax.semilogy(t, y, lw=1.1 + 0.5 * (j == 0), ls=("-", "--", "-.", ":")[j % 4],
                             label=f"r={r:.4g} (abscissa {num(a, 2)})")[0]
            if np.isnan(y[-1]):
                k = int(np.argmax(np.isnan(y))) - 1
                ax.plot(t[max(k, 0)], y[max(k, 0)], "x", color=ln.get_color())
            verdict = _verdict(r, lo, hi)
            rows.append([_label(d), r, verdict, interval(lo, hi), a])
        lo_y = min((ln.get_ydata()[np.isfinite(ln.get_ydata())].min() for ln in ax.get_lines()
                    if np.isfinite(ln.get_ydata()).any()), default=1.0)
        if lo_y < FLOOR:   # a fast decay would stretch the axis over dozens of decades: it leaves the axis instead
            ax.set_ylim(bottom=FLOOR)
            what += f"; axis cut at {FLOOR:g}"
        horizon = (f"horizon {num(t[-1], 3)} s = {num(DECAY_E_FOLDS)}/(slowest decay {num(P['slowest_decay'], 2)})"
                   if P["slowest_decay"] else f"horizon {num(t[-1], 3)} s")
        if P["horizon_short"]:
            horizon += "\ncapped: the slowest stable trace cannot visibly decay"
        ax.set_title(f"{_label(d)}\n{what}\n{horizon}", fontsize=7)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=6)
    axes[0][0].set_ylabel("‖x(t)‖ from ‖x(0)‖ = 1 (×: above 1e6, cut)")
    return _save(fig, plt, outdir, f"{result.name}_simulations.png"), rows


def _best(result, role, order=None):
    recs = [d for d in result.designs if d.info.get("role") == role and d.verified
            and (order is None or d.controller.get("order") == order)]
    return max(recs, key=lambda d: d.values.get("symmetric_bound") or 0.0) if recs else None


def objective_lines(result) -> list[str]:
    """Best certified bound per structure, beside the LP limits of the facts (no thesis comparison)."""
    facts, out = result.facts, []
    lim = facts.get("static_limit") or {}
    st = _best(result, "best-static")
    if st is not None:
        proof = (f"; no static gain exceeds {num(lim.get('supremum'))} (LP on the characteristic coefficients, "
                 f"{'exact' if lim.get('exact') else 'a necessary condition only'} here)" if lim else "")
        out.append(f"- static gain: |r| < {num(st.values.get('symmetric_bound'))}, interval "
                   f"{interval(st.values.get('r_min'), st.values.get('r_max'))}{proof}.")
    q = _best(result, "quadratic")
    if q is not None:
        qs, ss = q.values.get("symmetric_bound"), st.values.get("symmetric_bound") if st is not None else None
        beats = (f" Its gain's own Lemma 2.1 interval ({interval(q.values.get('r_min'), q.values.get('r_max'))}, "
                 f"largest |entry| {num(q.info.get('max_abs_entry'), 4)}) is wider than the best-static search's: "
                 f"that search (entries bounded by the option k_max) is not optimal here."
                 if qs is not None and ss is not None and qs > ss * (1 + 1e-6) else "")
        out.append(f"- quadratic stability (one Lyapunov matrix, LMI): R = {num(q.values.get('quadratic_R'))}.{beats}")
    limits = facts.get("order_limits") or {}
    orders = sorted({d.controller.get("order") for d in result.designs if d.info.get("role") == "dynamic"})
    for o in orders:
        d = _best(result, "dynamic", o)
        if d is None:
            out.append(f"- dynamic order {o}: no certified design.")
            continue
        b, lo = d.values.get("symmetric_bound"), limits.get(str(o))
        gap = (f" (necessary condition (LP on characteristic coefficients) for any order-{o} controller {num(lo)})"
               if lo and b else "")
        sup = ((facts.get("supremum") or {}).get("all_lti") or {}).get("value")
        gap += f"; {100 * b / sup:.2f} % of the supremum over all LTI controllers {num(sup)}" if sup and b else ""
        out.append(f"- dynamic order {o}: |r| < {num(b)}{gap}, largest |entry| "
                   f"{num(d.info.get('max_abs_entry'), 4)}: a supremum approached with growing gains.")
    return out


def render(result, outdir: Path) -> tuple[str, list[str]]:
    """Markdown section and figures of one chapter-2 example.

    Parameters
    ----------
    result : ExampleResult
        From :func:`synth.design.uncertain.runner.run` (``result.problem`` set).
    outdir : pathlib.Path
        Directory of the figures (created if missing).

    Returns
    -------
    (markdown, figures)
        ``figures`` are paths relative to ``outdir``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    title = getattr(result.problem, "title", result.name)
    md = [f"### {result.name}: {title}", ""]
    rows = compare("uncertain", result.problem.thesis, result.designs, result.sweeps, result.facts)
    md += section_rows(rows)
    md += outcome_lines(result)
    md += ["**Results of the max-uncertainty objective** (largest symmetric Lemma 2.1 interval |r| < R; "
           "certified)", ""] + objective_lines(result) + [""]
    md += ["**Designs** (Lemma 2.1 interval of the closed loop; certificate: eigenvalues just inside and outside "
           "each end)", "",
           _table(["family", "role", "order", "interval", "symmetric", "max |entry|", "certificate"],
                  [[d.family, d.info.get("equation") or d.info.get("role"), d.controller.get("order"),
                    interval(d.values.get("r_min"), d.values.get("r_max")), d.values.get("symmetric_bound"),
                    d.info.get("max_abs_entry"), d.certificate.status.value if d.certificate else "none"]
                   for d in result.designs]), ""]
    figs = [_abscissa_figure(result, outdir)]
    md += [f"![stability intervals]({figs[0]})", ""]
    sim, sim_rows = _simulation_figure(result, outdir)
    if sim:
        figs.append(sim)
        md += [f"![simulations]({sim})", "",
               _table(["design", "r", "verdict from the certified interval", "interval",
                       "abscissa at r (decay rate of the trace)"], sim_rows), ""]
    return "\n".join(md), figs
