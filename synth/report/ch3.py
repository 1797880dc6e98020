"""Chapter-3 report section: ``render(result, outdir) -> (markdown, figures)``.

Per example: the thesis-vs-synth table, the certified designs with both
notions of tolerable delay labelled apart, root plots (start / intermediate /
final, thesis Figs. 3.4-3.6), convergence histories of the back-ends (Figs.
3.7, 3.12, 3.15), a time-domain simulation (Figs. 3.8, 3.13, 3.16) and the
sweeps (Figs. 3.10, 3.11, 3.14) with the thesis's *text-stated* values
overlaid (nothing is digitized from the thesis's figures) and the
Middleton-Miller limit ``2/a`` on the total loop delay of finite-dimensional
LTI controllers.  Reads only certified results.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["render"]

DPI = 100
_DM = "delay margin (gains fixed, every loop delay in [0, margin]; notion ii)"
_TM = "maximal tolerable delay (known delay, gains re-tuned; notion i)"


def _fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if not np.isfinite(x):
            return "∞" if x > 0 else "—"
        return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"
    return str(x).replace("|", "\\|")


def _table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _controller(d: dict):
    from ..controllers import ArtificialDelayController, DynamicController, StaticGain

    if d["family"] == "static":
        return StaticGain([[d["k"]]])
    if d["family"] == "dynamic":
        return DynamicController([[d["a_c"]]], [[d["b_c"]]], [[1.0]], [[0.0]])
    return ArtificialDelayController.scalar(d["a_c"], d["b_c"], d.get("tau_c", 0.0))


def _loop(d: dict, params=None):
    from ..controllers import delay_closed_loop
    from ..systems import DelayedFeedbackPlant

    c = _controller(d)
    if params is not None:
        c = c.with_parameters(np.asarray(params, dtype=float))
    return delay_closed_loop(DelayedFeedbackPlant.scalar(d["a"], d["b"], d["tau_a"], d["tau_s"]), c)


def _main_design(result) -> dict | None:
    synth = [d for d in result.designs if d["source"] == "synth"]
    at = [d for d in synth if "file's delays" in str(d.get("role", ""))]
    return (at or synth or [None])[0]


def _roots_figure(result, outdir: Path) -> str | None:
    """Rightmost roots at the start gains, mid-way and at the end of the best back-end's run."""
    from ..spectrum import rightmost_roots

    d = _main_design(result)
    rows = [r for r in result.artifacts.get("methods", []) if r.get("history_parameters")]
    if d is None or d["family"] == "static":
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    if rows:
        best = min(rows, key=lambda r: r["abscissa"] if r["abscissa"] is not None else np.inf)
        P = best["history_parameters"]
        stages = [("start", P[0]), ("during", P[len(P) // 3]), ("final", best["parameters"])]
        title = f"rightmost roots, {best['method']} run"
    else:
        stages = [("final", None)]
        title = "rightmost roots of the synth design"
    for (label, p), mk in zip(stages, ("x", "+", "o")):
        try:
            roots = rightmost_roots(_loop(d, p), count=12).roots
        except Exception:  # a stage that cannot be computed is left out of the plot
            continue
        ax.plot(roots.real, roots.imag, mk, label=label, mfc="none")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    name = f"{result.name}_roots.png"
    fig.tight_layout()
    fig.savefig(outdir / name, dpi=DPI)
    plt.close(fig)
    return name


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
    ax.set_xlabel("iteration")
    ax.set_ylabel("Re λ of rightmost roots")
    ax.set_title("convergence at the file's delays")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    name = f"{result.name}_convergence.png"
    fig.tight_layout()
    fig.savefig(outdir / name, dpi=DPI)
    plt.close(fig)
    return name


def _simulation_figure(result, outdir: Path, t_final: float = 15.0) -> tuple[str | None, str]:
    d = _main_design(result)
    if d is None:
        return None, ""
    try:
        from ..verify import simulate

        sim = simulate(_loop(d), t_final=t_final, n_points=601)
    except Exception as exc:  # simulation back-end missing: say so in the text
        return None, f"simulation not available ({type(exc).__name__}: {exc})"
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    labels = ["x"] + [f"x_c{i}" for i in range(1, sim.x.shape[1])]
    for i in range(sim.x.shape[1]):
        ax.plot(sim.t, sim.x[:, i], label=labels[i])
    ax.set_xlabel("t")
    ax.set_title(f"simulation, constant unit history (growth rate {sim.growth_rate:.2e})")
    ax.legend()
    ax.grid(alpha=0.3)
    name = f"{result.name}_simulation.png"
    fig.tight_layout()
    fig.savefig(outdir / name, dpi=DPI)
    plt.close(fig)
    text = (f"Simulation of the synth design at the file's delays: fitted growth rate "
            f"{sim.growth_rate:.3e} (spectral abscissa {d['spectral_abscissa']:.3e}).")
    try:
        from ..spectrum import rightmost_roots

        lam = complex(rightmost_roots(_loop(d), count=1).roots[0])
    except Exception:  # the explanation is optional; the numbers above stand
        lam = None
    if lam is not None and lam.real < 0 and abs(lam.real) * t_final < 1.0:
        period = f"period 2π/ω = {2 * np.pi / abs(lam.imag):.4g}, " if abs(lam.imag) * t_final >= 1.0 else ""
        text += (f" The rightmost root is {lam.real:.3e}{lam.imag:+.3e}j ({period}decay time "
                 f"1/|Re| = {1 / abs(lam.real):.4g} against a horizon of {t_final:g}): a finite-horizon "
                 f"fit cannot see a decay that slow, so the simulation is no evidence either way here; "
                 f"the certificate is the spectral abscissa.")
    return name, text


def _sweep_figure(result, name: str, pts: list, outdir: Path) -> str:
    plt = _plt()
    thesis = [dict(t) for t in (result.problem.thesis.get("sweep_points", []) if result.problem else [])]
    fig, ax = plt.subplots(figsize=(6, 4))
    a = float(pts[0]["a"]) if pts else 2.0
    if name == "fig3_10":
        for fam, mk in (("static", "s"), ("artificial-delay", "o")):
            P = [p for p in pts if p["family"] == fam and p["certified"]]
            x = np.array([p["sweep_value"] for p in P])
            ax.plot(x, [p["tau_max"] for p in P], mk + "-", label=f"{fam}: {_TM}")
            dm = [p.get("delay_margin_scaled") for p in P]
            ax.plot(x, [np.nan if v is None else v / 2 for v in dm], mk, mfc="none", ls="--",
                    label=f"{fam}: {_DM} / 2 (τc scaled)")
        aa = np.linspace(1, 3.5, 100)
        ax.plot(aa, 1 / (2 * aa), "k:", label="static supremum 1/(2a) per delay")
        ax.plot(aa, 1 / aa, "r--", lw=1, label="Middleton-Miller: margin (ii) of finite-dim. LTI < 2/a on τa+τs (per delay 1/a)")
        ax.set_xlabel("a")
        ax.set_ylabel("τ (τa = τs [= τc])")
        for t in thesis:
            ax.plot(t["value"], t["tau_max"], "k*", ms=10)
        ax.plot([], [], "k*", label="thesis (values stated in text)")
    else:
        P = [p for p in pts if p["certified"]]
        x = np.array([p["sweep_value"] for p in P])
        ax.plot(x, [p["tau_max"] for p in P], "o-", label=f"artificial-delay: {_TM}")
        ax.plot(x, [p["t_fail"] for p in P], "v", mfc="none", label="search failed at")
        fails = [p["sweep_value"] for p in pts if not p["certified"]]
        if fails:
            ax.plot(fails, np.zeros(len(fails)), "rx", label="no certified design found")
        xx = np.linspace(0, max([p["sweep_value"] for p in pts] + [0.5]), 50)
        if name == "fig3_11":
            ax.plot(xx, 2 / a - xx, "r--", lw=1, label="Middleton-Miller bound on margins (ii): τa + τs = 2/a")
            ax.plot(xx, 1 / a - xx, "k:", label="static supremum τa + τs = 1/a")
            ax.set_xlabel("τa")
            ax.set_ylabel("largest τs (τc = τs)")
        else:
            ts = float(P[0]["tau_s"]) if P else 0.25
            ax.axhline(2 / a - ts, color="r", ls="--", lw=1, label="Middleton-Miller bound on margins (ii): τa = 2/a - τs")
            ax.axhline(1 / a - ts, color="k", ls=":", label="static supremum τa = 1/a - τs")
            peak = result.problem.thesis.get("fig3_14_peak_tau_c") if result.problem else None
            if peak:
                ax.axvline(peak, color="gray", ls="-.", label=f"thesis: peak near τc = {peak} (no value stated)")
            ax.set_xlabel("τc")
            ax.set_ylabel(f"largest τa (τs = {ts})")
        for t in thesis:
            ax.plot(t["value"], t["tau_max"], "k*", ms=10, label="thesis (value stated in text)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{name.replace('fig', 'Fig. ').replace('_', '.')}: certified points")
    fname = f"{result.name}_{name}.png"
    fig.tight_layout()
    fig.savefig(outdir / fname, dpi=DPI)
    plt.close(fig)
    return fname


def render(result, outdir: Path, *, simulate: bool = True) -> tuple[str, list[str]]:
    """Markdown section and figure files (relative to ``outdir``) of one chapter-3 example.

    Parameters
    ----------
    result : ExampleResult
        From :func:`synth.design.delay.runner.run`.
    outdir : pathlib.Path
        Figures are written here (created if missing).
    simulate : bool
        Include the time-domain simulation (a few seconds per example).

    Returns
    -------
    markdown : str
    figures : list of str
        File names relative to ``outdir``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    title = getattr(result.problem, "title", result.name) if result.problem else result.name
    lim = result.artifacts.get("fundamental_limit")
    md = [f"### {result.name}: {title}", "",
          f"Two notions, never compared with each other: **τ_max** = {_TM}; **margin** = {_DM}, "
          "reported as a total loop delay τa + τs with the artificial delay τc *held* at its design value "
          "and *scaled* with the loop delays. "
          + (f"Middleton-Miller limit for finite-dimensional LTI controllers: margin < 2/a = {lim:.4g}." if lim else ""),
          ""]
    if result.comparisons:
        md += ["**Thesis vs synth**", "",
               _table(["item", "thesis", "synth", "status", "evidence"],
                      [[c["item"], c["thesis"], c["synth"], c["status"], c["evidence"]] for c in result.comparisons]),
               ""]
    rows = []
    for d in result.designs:
        gains = f"k={_fmt(d['k'])}" if "k" in d else f"a_c={_fmt(d['a_c'])}, b_c={_fmt(d['b_c'])}"
        rows.append([d["source"], d["family"], d.get("reading", d.get("role", "")), gains, d["tau_a"], d["tau_s"],
                     d["tau_c"], d["spectral_abscissa"], d["delay_margin"], d.get("delay_margin_scaled")])
    if rows:
        md += ["**Certified designs** (abscissa by fresh collocation; margins by synth.verify)", "",
               _table(["source", "family", "reading / role", "gains", "τa", "τs", "τc", "abscissa",
                       "margin (τc held)", "margin (τc scaled)"], rows), ""]
    methods = result.artifacts.get("methods", [])
    if methods:
        md += ["**Back-ends at the file's delays** (same start; abscissa re-verified)", "",
               _table(["method", "iterations", "seconds", "verified abscissa", "error"],
                      [[m["method"], m["iterations"], m["seconds"], m["abscissa"], m["error"]] for m in methods]), ""]
    figs = []
    for fn in (_roots_figure, _history_figure):
        f = fn(result, outdir)
        if f:
            figs.append(f)
            md += [f"![{f}]({f})", ""]
    f, text = _simulation_figure(result, outdir) if simulate else (None, "")
    if f:
        figs.append(f)
        md += [f"![{f}]({f})", ""]
    if text:
        md += [text, ""]
    for name, pts in result.sweeps.items():
        f = _sweep_figure(result, name, pts, outdir)
        figs.append(f)
        md += [f"![{f}]({f})", "",
               _table(["value", "family", "certified", "τ_max", "failed at", "a_c", "b_c", "k", "abscissa",
                       "margin (τc held)", "margin (τc scaled)", "s"],
                      [[p["sweep_value"], p["family"], p["certified"], p["tau_max"], p["t_fail"], p.get("a_c"),
                        p.get("b_c"), p.get("k"), p["spectral_abscissa"], p["delay_margin"],
                        p.get("delay_margin_scaled"), p.get("seconds")] for p in pts]), ""]
    return "\n".join(md), figs
