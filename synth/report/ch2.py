"""Chapter-2 report section: thesis claim vs synth, stability intervals, simulations.

``render(result, outdir) -> (markdown, figures)`` for one uncertain-plant
example.  It reads only the certified designs of the
:class:`~synth.design.base.ExampleResult` and rebuilds their closed loops with
:func:`synth.uncertain_closed_loop`; figures are PNGs (matplotlib Agg,
dpi 100) written to ``outdir`` and returned as paths relative to it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..controllers import DynamicController, StaticGain, uncertain_closed_loop

__all__ = ["render", "abscissa_curve"]

DPI = 100


def _fmt(x: Any) -> str:
    if x is None:
        return "inf"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return str(x).replace("|", "\\|").replace("\n", " ")


def _interval(v) -> str:
    """``[lo, hi]`` with ``None`` as ``-inf`` on the left and ``inf`` on the right."""
    if isinstance(v, (list, tuple)) and len(v) == 2:
        lo = "-inf" if v[0] is None else _fmt(v[0])
        hi = "inf" if v[1] is None else _fmt(v[1])
        return f"[{lo}, {hi}]"
    return _fmt(v)


def _neg_range(v) -> str:
    """A range of ``r_min`` values, ``None`` meaning ``-inf``."""
    return "[" + ", ".join("-inf" if x is None else _fmt(x) for x in v) + "]"


def _table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def _controller(d: dict):
    if d.get("family") in ("static", "quadratic"):
        return StaticGain(d["Dc"])
    return DynamicController(Ac=d["Ac"], Bc=d["Bc"], Cc=d["Cc"], Dc=d["Dc"])


def abscissa_curve(plant, design: dict, r: np.ndarray) -> np.ndarray:
    """``max Re eig(M0 + r M1)`` of a design on the grid ``r``.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> abscissa_curve(p, {"family": "static", "Dc": [[-2.0]]}, np.array([0.0, 1.0])).tolist()
    [-1.0, -3.0]
    """
    M0, M1 = uncertain_closed_loop(plant, _controller(design))
    return np.array([np.max(np.linalg.eigvals(M0 + x * M1).real) for x in r])


def _label(d: dict) -> str:
    tag = d.get("equation") or d.get("source")
    fam = d["family"] if d["family"] != "dynamic" else f"dynamic n_c={d['order']}"
    return f"{fam} ({tag})"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _abscissa_figure(result, outdir: Path) -> str:
    plt = _plt()
    plant = result.problem.plant
    ends = [abs(v) for d in result.designs for v in (d["r_min"], d["r_max"]) if v is not None]
    span = min(max([2.0] + [1.25 * e for e in ends if e < 10]), 10.0)
    r = np.linspace(-span, span, 801)
    fig, ax = plt.subplots(figsize=(7, 4))
    for d in result.designs:
        y = abscissa_curve(plant, d, r)
        ax.plot(r, np.clip(y, -2.0, 2.0), lw=1.2, label=_label(d))
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("r")
    ax.set_ylabel("max Re eig (clipped to [-2, 2])")
    ax.set_title(f"{result.name}: stability interval of each design")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    name = f"{result.name}_abscissa.png"
    fig.savefig(outdir / name, dpi=DPI)
    plt.close(fig)
    return name


def _norm_trajectory(M: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    x0 = np.ones(n) / math.sqrt(n)
    step = sla.expm(M * (t[1] - t[0]))
    out, x = [], x0
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in t:
            out.append(np.linalg.norm(x))
            x = step @ x
    return np.nan_to_num(np.array(out), nan=np.inf)


def _simulation_figure(result, outdir: Path, t_final: float = 20.0) -> tuple[str, list[list]]:
    plt = _plt()
    plant = result.problem.plant
    th = result.problem.thesis
    by = lambda fam, src: [d for d in result.designs if d["family"] == fam and d["source"] == src]
    panels = []
    st = by("static", "synth")
    if st:
        panels.append((st[0], list(th.get("static_test_points", [0.0, 0.9, 1.0, 1.1])), "thesis test points"))
    for d in by("dynamic", "thesis"):
        panels.append((d, list(th.get("dynamic_test_points", [])), "thesis test points"))
    dyn = by("dynamic", "synth")
    if dyn:
        best = max(dyn, key=lambda d: d["symmetric_bound"] or 0.0)
        b = best["symmetric_bound"]
        panels.append((best, [-1.02 * b, -0.98 * b, 0.98 * b, 1.02 * b], "+-2% around our bound"))
    t = np.linspace(0.0, t_final, 401)
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.4), squeeze=False)
    rows = []
    for ax, (d, pts, what) in zip(axes[0], panels):
        M0, M1 = uncertain_closed_loop(plant, _controller(d))
        for r in pts:
            M = M0 + r * M1
            alpha = float(np.max(np.linalg.eigvals(M).real))
            ax.semilogy(t, np.clip(_norm_trajectory(M, t), 1e-300, 1e150), lw=1.1, label=f"r={r:.4g}")
            rows.append([_label(d), r, alpha, "stable" if alpha < 0 else "unstable"])
        ax.set_title(f"{_label(d)}\n{what}", fontsize=8)
        ax.set_xlabel("t")
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("||x(t)||, x(0) = 1/sqrt(n)")
    fig.tight_layout()
    name = f"{result.name}_simulations.png"
    fig.savefig(outdir / name, dpi=DPI)
    plt.close(fig)
    return name, rows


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
    md = [f"## {title}", ""]
    md += ["### Thesis claim vs synth", "",
           _table(["item", "thesis", "synth", "status", "evidence"],
                  [[c["item"], _interval(c["thesis"]), _interval(c["synth"]), c["status"], c["evidence"]]
                   for c in result.comparisons]), ""]
    md += ["### Certified designs (Lemma 2.1 on the closed loop; simulation just inside/outside each end)", "",
           _table(["family", "source", "order", "r_min", "r_max", "symmetric", "max abs entry", "simulation check"],
                  [[d["family"], d.get("equation") or d["source"], d["order"],
                    "-inf" if d["r_min"] is None else d["r_min"], d["r_max"],
                    d["symmetric_bound"], d["max_abs_entry"],
                    ("passed" if d["sim_check"]["passed"] else "FAILED")
                    + (f" ({d['sim_check'].get('inconclusive')} inconclusive)" if d["sim_check"].get("inconclusive")
                       else "")] for d in result.designs]), ""]
    dyn = sorted((d for d in result.designs if d["family"] == "dynamic" and d["source"] == "synth"),
                 key=lambda d: d["order"])
    if dyn:
        md += ["Best verified symmetric bound by controller order: "
               + ", ".join(f"n_c={d['order']}: {_fmt(d['symmetric_bound'])}" for d in dyn) + ".", ""]
        if any(d.get("order_upper_bound") is not None for d in dyn):
            md += ["Upper bound for *any* controller of that order (no controller can keep every "
                   "closed-loop characteristic coefficient positive on [-R, R] beyond it; an LP over "
                   "the coefficients of C(s) = N(s)/a(s), `synth.design.uncertain.limits.order_limit`): "
                   + ", ".join(f"n_c={d['order']}: {_fmt(d.get('order_upper_bound'))}" for d in dyn) + ".", ""]
    for d in result.designs:
        if d.get("rounding"):
            rnd = d["rounding"]
            md += [f"Rounding check of {d.get('equation', 'the thesis controller')}: every printed entry "
                   f"perturbed by U(-{rnd['half_unit']:g}, {rnd['half_unit']:g}) ({rnd['samples']} samples, "
                   f"{rnd['stabilizing']} stabilizing): r_min in {_neg_range(rnd['r_min_range'])}, "
                   f"r_max in {_fmt(rnd['r_max_range'])}; claimed ({_fmt(d.get('claimed_r_min'))}, "
                   f"{_fmt(d.get('claimed_r_max'))}).", ""]
    figs = [_abscissa_figure(result, outdir)]
    sim_name, sim_rows = _simulation_figure(result, outdir)
    figs.append(sim_name)
    md += [f"![stability intervals]({figs[0]})", "", f"![simulations]({figs[1]})", "",
           _table(["design", "r", "max Re eig", "verdict"], sim_rows), ""]
    if result.timings:
        md += ["Timings (s): " + ", ".join(f"{k} {v:.2f}" for k, v in result.timings.items()), ""]
    return "\n".join(md), figs
