"""Report section: robust to uncertainty and delay at once (Ex 2.1 with an input delay).

:func:`robust_section` computes, for the Ex 2.1 plant with an input delay, the
certified trade-off curves ``R*(tau_bar)`` of the static structure and of
order-1 dynamic feedback (:func:`synth.design.robust_region.robust_tradeoff`;
the order-1 search starts from the static design, ``u = Dc x`` with a
decoupled controller state, so it can only improve on it), the certified ``R``
of the thesis's printed controllers at each ``tau_bar`` (bisection with
:func:`synth.verify.certify_robust_region`), draws them in one figure and
writes one verdict line from the computed numbers.  A new module with one
function for the coordinator to call; it edits no existing report file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from ..bench.robust import EX21_DYNAMIC, EX21_STATIC, ex21_plant
from ..controllers import DynamicController
from ..verify.robust_region import certify_robust_region

__all__ = ["certified_R", "robust_section"]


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


def robust_section(out_dir: str | Path, *, tau_bars: Sequence[float] = (0.01, 0.05, 0.1, 0.15), decay: float = 0.05,
                   tol: float = 0.02, printed: bool = True, dynamic: bool = True) -> dict:
    """Compute the curves, write ``robust_region_ex2_1.png`` into ``out_dir``, return the section.

    Returns
    -------
    dict
        ``{"markdown", "figure", "verdict", "static", "order1", "printed"}``; the curves as
        lists of ``RobustRegionDesign.to_json()``, ``printed`` as ``{name: [R per tau_bar]}``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..design.robust_region import robust_tradeoff

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    plant = ex21_plant()
    tbs = list(tau_bars)
    static = robust_tradeoff(plant, EX21_STATIC, tbs, decay=decay, tol=tol, size_max=2.0)
    order1 = ()
    if dynamic:
        best = next((d for d in static if d.certified), None)
        K = (best.controller if best else EX21_STATIC).K
        start = DynamicController(Ac=[[-1.0]], Bc=np.zeros((1, 2)), Cc=[[0.0]], Dc=K)
        order1 = robust_tradeoff(plant, start, tbs, decay=decay, tol=tol, size_max=2.0)
    printed_R = {}
    if printed:
        printed_R["thesis static K = [-4/7, 23/7]"] = [certified_R(plant, EX21_STATIC, t, decay=decay, tol=tol)
                                                     for t in tbs]
        printed_R["thesis order 1 (2.25)"] = [certified_R(plant, EX21_DYNAMIC, t, decay=decay, tol=tol)
                                             for t in tbs]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(tbs, [d.R if d.certified else np.nan for d in static], "o-", label="synth static")
    if order1:
        ax.plot(tbs, [d.R if d.certified else np.nan for d in order1], "s-", label="synth order 1")
    for (name, Rs), mk in zip(printed_R.items(), ("x--", "+--")):
        ax.plot(tbs, Rs, mk, label=name)
    ax.set_xlabel("loop delay bound tau_bar (input delay)")
    ax.set_ylabel(f"certified R (every |r| <= R, decay {decay:g})")
    ax.set_title("Ex 2.1 with an input delay: certified robust region")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig_path = out_dir / "robust_region_ex2_1.png"
    fig.savefig(fig_path, dpi=110)
    plt.close(fig)
    k = len(tbs) // 2
    verdict = (f"at tau_bar = {tbs[k]:g}, static tolerates |r| < {static[k].R:.3g}"
               + (f", order 1 tolerates |r| < {order1[k].R:.3g}" if order1 else "")
               + f" (certified, decay {decay:g})")
    lines = ["## Robust to uncertainty and delay at once (Ex 2.1, input delay)", "",
             f"![region]({fig_path.name})", "", verdict, "",
             "| tau_bar | static R* | order-1 R* | " + " | ".join(printed_R) + " |",
             "|---|---|---|" + "---|" * len(printed_R)]
    for i, t in enumerate(tbs):
        o1 = f"{order1[i].R:.4g} ({order1[i].status.value})" if order1 else "-"
        lines.append(f"| {t:g} | {static[i].R:.4g} ({static[i].status.value}) | {o1} | "
                     + " | ".join(f"{Rs[i]:.4g}" for Rs in printed_R.values()) + " |")
    return {"markdown": "\n".join(lines) + "\n", "figure": str(fig_path), "verdict": verdict,
            "static": [d.to_json() for d in static], "order1": [d.to_json() for d in order1],
            "printed": printed_R}
