"""Report section of a ``kind = "dde"`` problem: the analysis of a bare delay system.

``render(result, outdir) -> (markdown, figures)`` reads ``result.facts["analysis"]``
(:meth:`synth.verify.DelayAnalysis.to_json`): rightmost roots, the certified
abscissa, the delay margin along the ray, and the stability windows with the
crossings that bound them and the root count of every piece.  The figure is
drawn from those numbers only: the number of roots in ``Re > 0`` against the
delay scale ``s``, windows shaded.
"""

from __future__ import annotations

from pathlib import Path

from .fmt import num, table
from .front import analysis_lines, analysis_ok

__all__ = ["render"]


def _figure(name: str, doc: dict, outdir: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w = doc["stability_windows"]
    edges = [0.0] + [c["s"] for c in w["crossings"]] + [w["s_max"]]
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    ax.stairs(w["counts"], edges, lw=1.6, label="roots in Re > 0 (bookkeeping, each piece counted)")
    for i, (lo, hi) in enumerate(w["windows"]):
        ax.axvspan(lo, hi, color="tab:green", alpha=0.25, label="stability window" if i == 0 else None)
    for c in w["crossings"]:
        ax.plot([c["s"]], [0], "^" if c["direction"] > 0 else "v", color="k", ms=6)
    ax.plot([], [], "k^", label="crossing: a pair enters Re > 0")
    ax.plot([], [], "kv", label="crossing: a pair leaves")
    ax.set_xlabel("delay scale s (delays s·τ_k) [dimensionless]")
    ax.set_ylabel("number of roots in Re > 0")
    ax.set_xlim(0, w["s_max"])
    ax.set_ylim(bottom=-0.2)
    ax.set_title(f"{name}: stability windows along the ray (no thesis figure)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(outdir / f"{name}_windows.png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return f"{name}_windows.png"


def render(result, outdir: Path) -> tuple[str, list[str]]:
    """Markdown section and figure of one ``kind = "dde"`` problem (no thesis claims: results only)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    doc = result.facts["analysis"]
    title = getattr(result.problem, "title", result.name)
    w = doc["stability_windows"]
    md = [f"### {result.name}: {title}", "",
          "A bare delay system `x' = A0 x + Σ A_k x(t − s τ_k)` analysed along the ray of its delays "
          "(`synth analyze`); no `[thesis]` table: results only.", "", "```text", *analysis_lines(doc), "```", "",
          f"Status: {'every certificate decided' if analysis_ok(doc) else '**not certified** (see above)'}.", "",
          "**Stability windows** (each end is an imaginary-axis crossing, refined to the residual shown; the "
          "root count of every piece between crossings is checked by an argument-principle count)", "",
          table(["window (s_lo, s_hi)", "delays at the ends", "frequency at the ends [rad/s]"],
                [[f"({num(lo)}, {num(hi)})", ", ".join(f"[{num(lo * t)}, {num(hi * t)}]" for t in doc["delays"]),
                  ", ".join(num(c["omega"], 5) for c in w["crossings"] if c["s"] in (lo, hi)) or "—"]
                 for lo, hi in w["windows"]]), ""]
    fig = _figure(result.name, doc, outdir)
    md += [f"![{fig}]({fig})", ""]
    return "\n".join(md), [fig]
