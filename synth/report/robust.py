"""Report section: robust to uncertainty and delay at once (issue 19).

Two computations, both certified, both cheap enough for ``synth reproduce``:

* :func:`tradeoff` -- for a problem file of ``problems/robust/`` (an uncertain
  plant with a delay direction), the certified trade-off curves ``R*(tau_bar)``
  of static feedback and of order-1 dynamic feedback at a few ``tau_bar``, and
  orders 2 and 3 at the verdict's ``tau_bar``.  Order 1 starts from the
  delay-free order-1 coefficient-space design at a moderate gain bound
  (measured on robust_ex2_1_delay at tau_bar = 0.05: the static design with a
  decoupled state stays at the static 0.887, this start reaches 1.33); where it
  ends below static, the search from the static design with a controller state
  that does not act on the plant
  (:func:`synth.design.robust_region.add_decoupled_states`: a block-triangular
  loop, the static loop's roots plus ``-1``, certified at the static ``R``
  first) runs too and the better certified point is kept, so order 1 is never
  below static.  Order ``q = 2, 3`` is the better of the search from the order
  ``q - 1`` design with a decoupled state (never below it) and the one from a
  quick delay-free order-``q`` design.  The search samples the abscissa with
  collocation degree :data:`SAMPLER_DEGREE` (the certificates do not use it).
* :func:`region_curves` -- the thesis's printed controllers of Ex 2.1-2.3
  (``[[thesis.designs]]`` of ``problems/ex2_*.toml``) under an input delay:
  for each ``r`` of a grid, the end of the stability window in the loop delay
  that starts at ``t = 0`` (:func:`synth.verify.robust_region`, every
  crossing and a root-free count per ``r``).  What is drawn is exactly
  ``RegionCurve.r`` against ``RegionCurve.tau_bar``; rows whose per-``r``
  certificate is not CERTIFIED are drawn as gaps.

:func:`robust_section` writes the figures and returns the markdown with the
verdict line ``at tau_bar = ..., static tolerates |r| < ..., order 1
tolerates |r| < ...`` built from the certified numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..verify.robust_region import certify_robust_region

__all__ = ["certified_R", "tradeoff", "Tradeoff", "region_curves", "RegionCurve", "robust_section",
           "write_robust_section", "analyze_region", "TRADEOFF_POINTS", "REGION_EXAMPLES", "SAMPLER_DEGREE", "REPORT_ORDERS",
           "SECTION"]

#: ``problem name -> tau_bar points`` of the report's trade-off curves (the middle one is the verdict's)
TRADEOFF_POINTS = {"robust_scalar": (0.1, 0.2, 0.3), "robust_ex2_1_delay": (0.05, 0.1, 0.15)}

#: dynamic orders above 1 that the report's section computes at the verdict point.  None: measured (CPU),
#: orders 2-3 added ~37 s to the section's 48 s at sampling degree 10; at degree 6 ~7 s on robust_scalar
#: and ~40 s on robust_ex2_1_delay (a one-point run: 50 s, ~10 s of it static and order 1), and they found
#: no certified R above order 1's (tau_bar 0.2: 0.844 for orders 1-3; tau_bar 0.1: 1.31 for orders 1-3).
#: ``tradeoff(problem, tau_bars, orders=(2, 3))`` runs them.
REPORT_ORDERS: tuple[int, ...] = ()

#: collocation degree of the report's sampled search objective (the certificates do not use it); bench.robust
#: uses it too.  Measured on robust_ex2_1_delay's six certified designs (5 x 5 samples of each box): the
#: sampled worst abscissa at degree 6 agrees with degrees 10 and 20 to 1.2e-8 (degree 4: 2.6e-5).
SAMPLER_DEGREE = 6

#: chapter-2 problem files whose printed controllers are drawn under an input delay
REGION_EXAMPLES = ("ex2_1", "ex2_2", "ex2_3")


def certified_R(plant, controller, tau_bar: float, *, decay: float = 0.05, R_max: float = 2.0,
                tol: float = 0.01, max_cells: int = 200000) -> float:
    """Largest ``R`` (to ``tol``) whose box ``[-R, R] x [0, tau_bar]`` is certified with ``decay``; 0 if none.

    Examples
    --------
    >>> import synth
    >>> p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    >>> round(certified_R(p, synth.StaticGain([[-3.0]]), 0.2, decay=0.0, tol=0.05), 2)  # closed form: R < 2/3
    0.66
    """
    lo, hi = 0.0, R_max
    if not certify_robust_region(plant, controller, 0.0, tau_bar, decay=decay, max_cells=max_cells).certified:
        return 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        ok = certify_robust_region(plant, controller, mid, tau_bar, decay=decay, max_cells=max_cells).certified
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo


@dataclass(frozen=True)
class Tradeoff:
    """Certified trade-off curves of one problem: ``static[i]``, ``order1[i]`` at ``tau_bars[i]``; ``higher``
    holds ``(order, design)`` of the dynamic orders above 1 at the verdict point ``tau_bars[verdict_index]``."""

    name: str
    tau_bars: tuple[float, ...]
    decay: float
    static: tuple
    order1: tuple
    higher: tuple = ()

    @property
    def verdict_index(self) -> int:
        return len(self.tau_bars) // 2

    def R(self, which: str) -> list[float]:
        """Certified ``R`` per point (NaN where the point is not certified)."""
        return [d.R if d.certified else math.nan for d in getattr(self, which)]

    def verdict(self, k: int | None = None) -> str:
        k = self.verdict_index if k is None else k
        s, o = self.static[k], self.order1[k]

        def val(d):
            return f"{d.R:.3g}" if d.certified else f"nothing certified ({d.status.value})"

        more = "".join(f", order {q} tolerates |r| < {val(d)}" for q, d in self.higher) \
            if k == self.verdict_index else ""
        return (f"{self.name}: at tau_bar = {self.tau_bars[k]:g}, static tolerates |r| < {val(s)}, "
                f"order 1 tolerates |r| < {val(o)}{more} (certified boxes, decay {self.decay:g})")


def _pmax() -> float:
    from ..design.robust_region import DELAY_FREE_START_PMAX

    return DELAY_FREE_START_PMAX


def _best(a, b):
    """The design with the larger certified ``R`` (a certified design beats an uncertified one)."""
    if b is None:
        return a
    if a is None:
        return b
    return b if (b.certified, b.R if b.certified else -1.0) > (a.certified, a.R if a.certified else -1.0) else a


def _R(d) -> float:
    return d.R if d is not None and d.certified else 0.0


def tradeoff(problem, tau_bars: Sequence[float], *, tol: float = 0.04, maxiter: int = 80,
             orders: Sequence[int] = (2, 3), higher_tol: float = 0.08, higher_maxiter: int = 40,
             degree: int = SAMPLER_DEGREE) -> Tradeoff:
    """Static, order-1 (every point) and higher-order (verdict point) certified ``R*(tau_bar)`` of a
    ``max-robust-region`` problem (module docstring).

    ``tol`` is relative to the file's ``robust_R_max``; the decay is the file's ``synthesis.decay``.
    Order 1 at each point: the search from the delay-free order-1 design at a moderate gain bound
    (:func:`synth.design.robust_region.delay_free_start`), warm-started along the curve from the
    largest ``tau_bar`` down; where that ends below the static ``R``, also the search from the static
    design with a decoupled state (never below static), and the better certified point is kept.
    Each order ``q`` of ``orders`` (at the verdict point only, with ``higher_tol`` / ``higher_maxiter``):
    the better of the search from the order ``q - 1`` design with a decoupled state (never below it)
    and the one from the quick delay-free order-``q`` design.
    """
    from ..controllers import StaticGain
    from ..design.robust_region import add_decoupled_states, delay_free_start, maximize_robust_region, robust_tradeoff

    opts = problem.synthesis
    plant, decay, R_max = problem.plant, float(opts["decay"]), float(opts["robust_R_max"])
    K0 = np.asarray(opts["start_gains"], dtype=float).reshape(plant.m, -1)
    kw = dict(decay=decay, tol=tol, size_max=R_max, maxiter=maxiter, degree=degree)
    tbs = tuple(float(t) for t in tau_bars)
    static = robust_tradeoff(plant, StaticGain(K0), tbs, **kw)
    order1: list = [None] * len(tbs)
    start, prev, known = delay_free_start(plant), 0.0, None
    if start is not None:
        for i in sorted(range(len(tbs)), key=lambda i: -tbs[i]):
            d = maximize_robust_region(plant, start, tau_bar=tbs[i], start_size=prev, start_design=known, **kw)
            if d.certified:
                start, prev, known = d.controller, d.R, d
            order1[i] = d
    for i, (tb, d) in enumerate(zip(tbs, static)):
        if order1[i] is None or _R(order1[i]) < _R(d) or not order1[i].certified:
            e = maximize_robust_region(plant, add_decoupled_states(d.controller, 1), tau_bar=tb,
                                       start_size=_R(d), **kw)
            order1[i] = _best(e, order1[i])
    higher = []
    if tbs and orders:
        k = len(tbs) // 2
        hkw = dict(kw, tol=higher_tol, maxiter=higher_maxiter)
        below = order1[k]
        for q in sorted(int(x) for x in orders):
            d = maximize_robust_region(plant, add_decoupled_states(below.controller, q), tau_bar=tbs[k],
                                       start_size=_R(below), **hkw)
            df = delay_free_start(plant, q, quick=True)
            if df is not None:
                d = _best(d, maximize_robust_region(plant, df, tau_bar=tbs[k], **hkw))
            if _R(d) < _R(below):  # the decoupled start is certified at R(below) in exact arithmetic: retry
                d = _best(d, maximize_robust_region(plant, add_decoupled_states(below.controller, q),
                                                    tau_bar=tbs[k], start_size=_R(below),
                                                    **dict(hkw, size_max=_R(below), max_cells=800000)))
            higher.append((q, d))
            below = d if d.certified and d.R >= _R(below) else below
    return Tradeoff(problem.name, tbs, decay, static, tuple(order1), tuple(higher))


@dataclass(frozen=True)
class RegionCurve:
    """``tau_bar(r)`` of one controller: what the region figure draws (NaN: that row not certified)."""

    example: str
    label: str
    r: tuple[float, ...]
    tau_bar: tuple[float, ...]
    certified: tuple[bool, ...]
    t_max: float


def region_curves(problem, *, n_r: int = 21, shrink: float = 0.95) -> list[RegionCurve]:
    """The printed controllers of a chapter-2 problem under an input delay (module docstring).

    The ``r`` grid spans ``shrink`` times the design's printed interval ``(r_min, r_max)``; ``t_max`` is
    three times the controller's certified delay margin at ``r = 0``.
    """
    from ..api import delayed_plant
    from ..controllers import DynamicController, StaticGain
    from ..verify.loop_family import LoopFamily, loop_margin
    from ..verify.robust_family import family_from
    from ..verify.robust_region import robust_region

    up = problem.plant
    plant = delayed_plant(up.A, up.B, dA=up.dA, dB=up.dB, tau_a=1.0)
    out = []
    for d in (problem.thesis or {}).get("designs", []):
        if d.get("family") == "dynamic":
            c = DynamicController(Ac=d["Ac"], Bc=d["Bc"], Cc=d["Cc"], Dc=d["Dc"])
            label = f"thesis order {d.get('order', 1)} {d.get('equation', '')}".strip()
        elif d.get("family") == "static" and "Dc" in d:
            c = StaticGain(d["Dc"])
            label = f"thesis static {d.get('equation', '')}".strip()
        else:
            continue
        lo, hi = float(d.get("r_min", -1.0)), float(d.get("r_max", 1.0))
        m = loop_margin(LoopFamily.of(plant.at(0.0)), c, s_max=5.0)
        t_max = 3.0 * m.tau if m.stable_at_zero and math.isfinite(m.tau) and m.tau > 0 else 1.0
        reg = robust_region(family_from(plant, c), r_range=(shrink * lo, shrink * hi), n_r=n_r, t_max=t_max)
        ok = tuple(c_.certified for c_ in reg.certificates)
        out.append(RegionCurve(problem.name, label, reg.r,
                               tuple(tb if k else math.nan for tb, k in zip(reg.tau_bar, ok)), ok, t_max))
    return out


def _tradeoff_figure(curves: Sequence[Tradeoff], path: Path) -> list[tuple[str, list, list]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    drawn = []
    fig, axes = plt.subplots(1, len(curves), figsize=(5 * len(curves), 3.8), squeeze=False)
    for ax, c in zip(axes[0], curves):
        for which, mk, lab in (("static", "o-", "static"), ("order1", "s-", "order 1")):
            (line,) = ax.plot(c.tau_bars, c.R(which), mk, label=lab)
            drawn.append((f"{c.name} {lab}", list(line.get_xdata()), list(line.get_ydata())))
        for (q, d), mk in zip(c.higher, ("^", "D", "v", "P")):
            (line,) = ax.plot([c.tau_bars[c.verdict_index]], [d.R if d.certified else math.nan], mk,
                              label=f"order {q}")
            drawn.append((f"{c.name} order {q}", list(line.get_xdata()), list(line.get_ydata())))
        ax.set_xlabel("loop delay bound tau_bar")
        ax.set_ylabel(f"certified R (decay {c.decay:g})")
        ax.set_title(c.name)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return drawn


def _region_figure(curves: Sequence[RegionCurve], path: Path) -> list[tuple[str, list, list]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    drawn = []
    names = list(dict.fromkeys(c.example for c in curves))
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(4.5 * max(1, len(names)), 3.6), squeeze=False)
    for ax, name in zip(axes[0], names):
        for c in curves:
            if c.example == name:
                (line,) = ax.plot(c.r, c.tau_bar, ".-", label=c.label)
                drawn.append((f"{name} {c.label}", list(line.get_xdata()), list(line.get_ydata())))
        ax.set_xlabel("r")
        ax.set_ylabel("tau_bar(r): stable for t in [0, tau_bar)")
        ax.set_title(f"{name}, input delay")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return drawn


def robust_section(out_dir: str | Path, problems_dir: str | Path = "problems", *,
                   points: dict | None = None, examples: Sequence[str] = REGION_EXAMPLES) -> dict:
    """Compute the section, write its two figures into ``out_dir``; return ``{"markdown", "figures", ...}``.

    ``"drawn"`` lists every line of the figures as ``(label, x, y)``, read back from matplotlib.

    ``points`` maps a problem name of ``problems_dir/robust/`` to its ``tau_bar`` points
    (default :data:`TRADEOFF_POINTS`).
    """
    from ..problems import load_problem

    out_dir, problems_dir = Path(out_dir), Path(problems_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    points = TRADEOFF_POINTS if points is None else points
    curves = [tradeoff(load_problem(problems_dir / "robust" / f"{name}.toml"), tbs, orders=REPORT_ORDERS)
              for name, tbs in points.items()]
    regions = [c for ex in examples for c in region_curves(load_problem(problems_dir / f"{ex}.toml"))]
    figs, drawn = [], []
    lines = ["## Robust to uncertainty and delay at once", ""]
    if curves:
        f = out_dir / "robust_tradeoff.png"
        drawn += _tradeoff_figure(curves, f)
        figs.append(f)
        lines += [f"![trade-off]({f.name})", ""] + [f"- {c.verdict()}" for c in curves] + [""]
        qs = sorted({q for c in curves for q, _ in c.higher})
        lines += ["| problem | tau_bar | static R* | order-1 R* |" + "".join(f" order-{q} R* |" for q in qs),
                  "|---|---|---|---|" + "---|" * len(qs)]
        for c in curves:
            hi = dict(c.higher)
            for i, t in enumerate(c.tau_bars):
                s, o = c.static[i], c.order1[i]
                more = "".join(f" {hi[q].R:.4g} ({hi[q].status.value}) |" if i == c.verdict_index and q in hi
                               else " - |" for q in qs)
                lines.append(f"| {c.name} | {t:g} | {s.R:.4g} ({s.status.value}) | {o.R:.4g} ({o.status.value}) |"
                             + more)
        lines += ["", "R* is the largest R found whose whole box [-R, R] x [0, tau_bar] is certified "
                  "(`synth.verify.certify_robust_region`: stability at interior points and no root on "
                  "Re s = -decay anywhere in the box); order 1 is the search from the delay-free order-1 design at "
                  f"gains <= {_pmax():g} (and, where that ends below static, the better of it and the search from "
                  "the static design with a decoupled state)" + (
                      "; orders " + ", ".join(map(str, qs)) + " (at the verdict's tau_bar only) are the better of "
                      "the search from the order below with a decoupled state and the one from a quick delay-free "
                      "design of that order." if qs else "."), ""]
    if regions:
        f = out_dir / "robust_region_thesis.png"
        drawn += _region_figure(regions, f)
        figs.append(f)
        lines += ["Certified region tau_bar(r) of the thesis's printed controllers under an input delay "
                  "(per r: every crossing and a root-free count, `synth.verify.robust_region`):", "",
                  f"![region]({f.name})", ""]
        for c in regions:
            vals = [t for t in c.tau_bar if not math.isnan(t)]
            lines.append(f"- {c.example} {c.label}: tau_bar(r) from {min(vals):.4g} to {max(vals):.4g} on r in "
                         f"[{c.r[0]:.4g}, {c.r[-1]:.4g}] ({sum(c.certified)}/{len(c.r)} rows certified)"
                         if vals else f"- {c.example} {c.label}: no certified row")
    return {"markdown": "\n".join(lines) + "\n", "figures": [str(f) for f in figs],
            "verdicts": [c.verdict() for c in curves], "tradeoffs": curves, "regions": regions, "drawn": drawn}


#: the section's file under ``reports/sections/`` (linked from the front page by :mod:`.markdown`)
SECTION = "robust"


def write_robust_section(report_dir: str | Path, problems_dir: str | Path = "problems") -> dict:
    """Write ``report_dir/sections/robust.md`` and its figures under ``report_dir/figures`` (as the
    per-example sections do: links relative to ``report_dir``); return the section of :func:`robust_section`
    with ``"path"`` added.  ``synth reproduce`` calls this on a full run."""
    report_dir = Path(report_dir)
    sec = robust_section(report_dir / "figures", problems_dir)
    md = sec["markdown"]
    for f in sec["figures"]:
        name = Path(f).name
        md = md.replace(f"]({name})", f"](figures/{name})")
    path = report_dir / "sections" / f"{SECTION}.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(md)
    return {**sec, "markdown": md, "path": str(path)}


def _start_curve(problem, n_r: int) -> list[RegionCurve]:
    """``tau_bar(r)`` of a robust problem file's start controller (static ``start_gains``) on ``|r| <= robust_R_max``."""
    from ..controllers import StaticGain
    from ..verify.loop_family import LoopFamily, loop_margin
    from ..verify.robust_family import family_from
    from ..verify.robust_region import robust_region

    opts, plant = problem.synthesis, problem.plant
    c = StaticGain(np.asarray(opts["start_gains"], dtype=float).reshape(plant.m, -1))
    R = float(opts["robust_R_max"])
    m = loop_margin(LoopFamily.of(plant.at(0.0)), c, s_max=5.0)
    t_max = 3.0 * m.tau if m.stable_at_zero and math.isfinite(m.tau) and m.tau > 0 else 1.0
    reg = robust_region(family_from(plant, c), r_range=(-R, R), n_r=n_r, t_max=t_max)
    ok = tuple(x.certified for x in reg.certificates)
    return [RegionCurve(problem.name, "start controller (start_gains)", reg.r,
                        tuple(tb if k else math.nan for tb, k in zip(reg.tau_bar, ok)), ok, t_max)]


def analyze_region(problem, figure: str | Path | None = None, *, n_r: int = 21) -> tuple[str, dict, bool]:
    """``synth analyze`` of a chapter-2 file (its printed controllers under an input delay) or of a
    ``max-robust-region`` file (its start controller): text, JSON and whether every row is certified;
    with ``figure``, the region figure (:func:`_region_figure`) is written there."""
    curves = region_curves(problem, n_r=n_r) if problem.kind == "uncertain" else _start_curve(problem, n_r)
    lines = [f"{problem.name}: {problem.title} (certified region tau_bar(r): stable for every loop delay in "
             f"[0, tau_bar(r)), per r every crossing and a root-free count)"]
    for c in curves:
        lines.append(f"{c.label} (t scanned up to {c.t_max:.4g}):")
        lines += [f"  r = {r:.6g}: tau_bar = {t:.6g}" + ("" if k else " [not certified]")
                  for r, t, k in zip(c.r, c.tau_bar, c.certified)]
    if not curves:
        lines.append("no printed controller to analyse")
    if figure is not None:
        _region_figure(curves, Path(figure))
        lines.append(f"figure: {figure}")
    ok = bool(curves) and all(all(c.certified) for c in curves)
    doc = {"name": problem.name, "title": problem.title, "status": "ok" if ok else "not certified",
           "curves": [{"label": c.label, "r": list(c.r), "tau_bar": [None if math.isnan(t) else t for t in c.tau_bar],
                       "certified": list(c.certified), "t_max": c.t_max} for c in curves]}
    return "\n".join(lines), doc, ok
