"""Chapter-3 report section: ``render(result, outdir) -> (markdown, figures)``.

Per example: the thesis-vs-synth table, the certified designs with both
notions of tolerable delay labelled apart, root plots (start / intermediate /
final, thesis Figs. 3.4-3.6), convergence histories of the back-ends (Figs.
3.7, 3.12, 3.15), a time-domain simulation (Figs. 3.8, 3.13, 3.16) and the
sweeps (Figs. 3.10, 3.11, 3.14) with the thesis's *text-stated* values
overlaid (nothing is digitized from the thesis's figures).  Nothing is
recomputed here: root plots and simulations are drawn from artifacts the
runner cached (documented keys)::

    artifacts["roots"]      = {"start" | "during" | "final": [[re, im], ...], "method": str}
    artifacts["simulation"] = {"t": [...], "x": [[x, x_c1, ...], ...], "growth_rate": float,
                               "rightmost": [re, im], "t_final": float}
    artifacts["methods"]    = [{"method", "iterations", "seconds", "abscissa", "error",
                                "history", "rightmost"}, ...]

A missing artifact leaves its figure out and says so in the text.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .compare import compare
from .fmt import num, table as _table

__all__ = ["render"]

DPI = 100
_DM = "delay margin (gains fixed, every loop delay in [0, margin]; notion ii)"
_TM = "maximal tolerable delay (known delay, gains re-tuned; notion i)"


def _fmt(x: Any) -> str:
    return num(x, 4)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, plt, outdir: Path, name: str) -> str:
    fig.tight_layout()
    fig.savefig(outdir / name, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return name


def _roots_figure(result, outdir: Path) -> tuple[str | None, str]:
    """Rightmost roots at the start, during and at the end of the best back-end's run (Figs. 3.4-3.6)."""
    art = result.artifacts.get("roots")
    if not art:
        return None, "Root plot (thesis Figs. 3.4-3.6): not drawn, the runner cached no `artifacts['roots']`."
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, mk in (("start", "x"), ("during", "+"), ("final", "o")):
        R = np.asarray(art.get(label) or [], dtype=float).reshape(-1, 2)
        if len(R):
            ax.plot(R[:, 0], R[:, 1], mk, label=f"{label} ({len(R)} roots)", mfc="none")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("Re λ [1/s]")
    ax.set_ylabel("Im λ [rad/s]")
    ax.set_title(f"thesis Figs. 3.4-3.6: rightmost roots, {art.get('method', 'synth')} run")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, plt, outdir, f"{result.name}_roots.png"), ""


def _history_figure(result, outdir: Path) -> str | None:
    rows = [r for r in result.artifacts.get("methods", []) if r.get("history")]
    if not rows:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows:
        h = np.asarray(r["history"], dtype=float)
        if r.get("rightmost"):
            R = np.asarray(r["rightmost"], dtype=float)
            ln = ax.plot(R[:, 0], label=f"{r['method']} (rightmost)")
            ax.plot(R[:, 1:], ls=":", color=ln[0].get_color())
        else:
            ax.plot(h, label=f"{r['method']} (best per start)")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("iteration (one accepted step of the method)")
    ax.set_ylabel("Re λ of rightmost roots [1/s]")
    ax.set_title(f"thesis {_FIGS.get(result.name, {}).get('convergence', '')}: convergence at the file's delays")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, plt, outdir, f"{result.name}_convergence.png")


_FIGS = {"ex3_4": {"convergence": "Fig. 3.7", "simulation": "Fig. 3.8"},
         "ex3_5": {"convergence": "Fig. 3.12", "simulation": "Fig. 3.13"},
         "ex3_6": {"convergence": "Fig. 3.15", "simulation": "Fig. 3.16"}}


def _simulation_figure(result, outdir: Path) -> tuple[str | None, str]:
    """The cached simulation of the main design (Figs. 3.8, 3.13, 3.16); the title states the certified abscissa."""
    sim = result.artifacts.get("simulation")
    if not sim:
        return None, "Simulation: not drawn, the runner cached no `artifacts['simulation']`."
    t, x = np.asarray(sim["t"], dtype=float), np.asarray(sim["x"], dtype=float).reshape(len(sim["t"]), -1)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for i in range(x.shape[1]):
        ax.plot(t, x[:, i], label="x (plant)" if i == 0 else f"x_c{i} (controller)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("state (constant unit history)")
    ref = _FIGS.get(result.name, {}).get("simulation", "")
    ax.set_title(f"thesis {ref}: simulation of the main synth design".strip())
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    name = _save(fig, plt, outdir, f"{result.name}_simulation.png")
    text = f"Simulation (fitted growth rate {num(sim.get('growth_rate'), 3)} over {num(t[-1])} s)."
    lam = sim.get("rightmost")
    if lam is not None and lam[0] < 0 and abs(lam[0]) * t[-1] < 1.0:
        text += (f" The certified rightmost root {num(lam[0], 3)}{lam[1]:+.3e}j decays over 1/|Re| = "
                 f"{num(1 / abs(lam[0]))} s, longer than the horizon: the fit cannot see it, and the simulation is "
                 f"no evidence either way; the certificate is the spectral abscissa.")
    return name, text


_SWEEP_AXES = {"fig3_10": ("a [1/s]", "largest τ = τa = τs = τc [s]", "Fig. 3.10"),
               "fig3_11": ("τa [s]", "largest τs = τc [s]", "Fig. 3.11"),
               "fig3_14": ("τc [s]", "largest τa [s] (τs fixed)", "Fig. 3.14")}


def _series(pts, family=None):
    """Sweep values, certified τ_max (NaN = gap) and the values with no certified design."""
    P = sorted((p for p in pts if family is None or p.family == family), key=lambda p: p.info["sweep_value"])
    x = np.array([float(p.info["sweep_value"]) for p in P])
    y = np.array([p.values.get("tau_max") if p.verified and p.values.get("tau_max") is not None else np.nan
                  for p in P], dtype=float)
    return x, y, x[np.isnan(y)]


def _sweep_figure(result, name: str, pts: list, outdir: Path) -> str:
    """τ_max along the sweep; uncertified points are gaps marked at the bottom; thesis text values as stars."""
    plt = _plt()
    xl, yl, ref = _SWEEP_AXES.get(name, ("value", "largest delay", name))
    thesis = [dict(t) for t in ((result.problem.thesis or {}).get("sweep_points", []) if result.problem else [])]
    fig, ax = plt.subplots(figsize=(6, 4))
    fams = sorted({p.family for p in pts})
    for fam, mk in zip(fams, ("o", "s", "^")):
        x, y, miss = _series(pts, fam)
        ax.plot(x, y, mk + "-", label=f"synth {fam}: largest certified delay (notion i)")
        if len(miss):
            ax.plot(miss, np.zeros(len(miss)), "rx", ms=8, label=f"synth {fam}: no certified design (gap)")
    if name == "fig3_10":
        aa = np.linspace(min(p.info["sweep_value"] for p in pts), max(p.info["sweep_value"] for p in pts), 100)
        ax.plot(aa, 1 / (2 * aa), "k:", label="static feedback supremum 1/(2a) per delay")
    for t in thesis:
        ax.plot(t["value"], t["tau_max"], "k*", ms=11, label=f"thesis ({t.get('family')}, value stated in text)")
    peak = (result.problem.thesis or {}).get("fig3_14_peak_tau_c") if result.problem and name == "fig3_14" else None
    if peak:
        ax.axvline(peak, color="gray", ls="-.", label=f"thesis: peak near τc = {peak} (no value stated)")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    seen = {}
    for h, lab in zip(handles, labels):
        seen.setdefault(lab, h)
    ax.legend(seen.values(), seen.keys(), fontsize=7)
    ax.set_title(f"thesis {ref}: certified points (text values as stars; nothing digitized)", fontsize=9)
    return _save(fig, plt, outdir, f"{result.name}_{name}.png")


def _design_rows(result) -> list:
    rows = []
    for d in result.designs:
        c, v = d.controller, d.values
        gains = f"k={_fmt(c.get('k'))}" if "k" in c else f"a_c={_fmt(c.get('a_c'))}, b_c={_fmt(c.get('b_c'))}"
        cert = d.certificate.status.value if d.certificate is not None else "none"
        rows.append([d.source, d.family, d.info.get("reading", d.info.get("role", "")), gains, c.get("tau_a"),
                     c.get("tau_s"), c.get("tau_c"), v.get("spectral_abscissa"), v.get("delay_margin"),
                     v.get("delay_margin_scaled"), cert])
    return rows


def render(result, outdir: Path) -> tuple[str, list[str]]:
    """Markdown section and figure files (relative to ``outdir``) of one chapter-3 example.

    Parameters
    ----------
    result : ExampleResult
        From :func:`synth.design.delay.runner.run` (records, facts, cached artifacts).
    outdir : pathlib.Path
        Figures are written here (created if missing).

    Returns
    -------
    markdown : str
    figures : list of str
        File names relative to ``outdir``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    problem = result.problem
    title = getattr(problem, "title", result.name) if problem else result.name
    md = [f"### {result.name}: {title}", "",
          f"Two notions, never compared with each other: **τ_max** = {_TM}; **margin** = {_DM}, "
          "reported as a total loop delay τa + τs with the artificial delay τc *held* at its design value "
          "and *scaled* with the loop delays.", ""]
    delays = {"tau_a": getattr(problem.plant, "tau_a", 0.0), "tau_s": getattr(problem.plant, "tau_s", 0.0),
              "tau_c": getattr(problem, "tau_c", 0.0)} if problem else {}
    rows = compare("delay", getattr(problem, "thesis", None), result.designs, result.sweeps, result.facts, delays)
    if rows:
        md += ["**Thesis vs synth** (statuses: `synth.report.compare`)", "",
               _table(["where", "item", "thesis", "synth", "status", "evidence"],
                      [[c.ref, c.item, c.thesis, c.synth, c.label, c.evidence] for c in rows]), ""]
    if result.designs:
        md += ["**Designs** (certificate: argument-principle root counts of the closed loop)", "",
               _table(["source", "family", "reading / role", "gains", "τa", "τs", "τc", "abscissa",
                       "margin (τc held)", "margin (τc scaled)", "certificate"], _design_rows(result)), ""]
    methods = result.artifacts.get("methods", [])
    if methods:
        md += ["**Back-ends at the file's delays** (same start; an iteration is one accepted step of the method; "
               "seconds are wall-clock on a shared 2-core machine)", "",
               _table(["method", "iterations", "seconds", "certified abscissa", "error"],
                      [[m.get("method"), m.get("iterations"), m.get("seconds"), m.get("abscissa"), m.get("error")]
                       for m in methods]), ""]
    figs = []
    for fn in (_roots_figure, _simulation_figure):
        f, text = fn(result, outdir)
        if f:
            figs.append(f)
            md += [f"![{f}]({f})", ""]
        if text:
            md += [text, ""]
    f = _history_figure(result, outdir)
    if f:
        figs.append(f)
        md += [f"![{f}]({f})", ""]
    for name, pts in result.sweeps.items():
        f = _sweep_figure(result, name, pts, outdir)
        figs.append(f)
        md += [f"![{f}]({f})", "",
               _table(["value", "family", "certificate", "τ_max", "failed at", "a_c", "b_c", "k", "abscissa",
                       "margin (τc held)", "margin (τc scaled)"],
                      [[p.info.get("sweep_value"), p.family,
                        p.certificate.status.value if p.certificate else "none", p.values.get("tau_max"),
                        p.info.get("t_fail"), p.controller.get("a_c"), p.controller.get("b_c"), p.controller.get("k"),
                        p.values.get("spectral_abscissa"), p.values.get("delay_margin"),
                        p.values.get("delay_margin_scaled")] for p in pts]), ""]
    return "\n".join(md), figs
