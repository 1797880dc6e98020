"""Fig. 3.14's comparison row (the τc at which the tolerable τa peaks); status decided by :mod:`.compare`.

Split from :mod:`.rows_delay` (which re-exports these names): the two readings of the sweep -- the
thesis's procedure (start small, increase until failure) and the largest certified delay in any
window -- and the one row that states the reading the thesis used.
"""

from __future__ import annotations

import math

from . import compare as P
from .fmt import num

__all__ = ["PROCEDURE_START", "procedure_reading"]


def _peak(values: list[float], heights: list[float | None]) -> tuple[float | None, float, float, bool]:
    """Argmax of a sampled curve, the neighbouring grid values, and whether the peak is resolved.

    The neighbours are grid values whether or not they have a value; the peak is *resolved*
    only when both neighbours exist and have one (a peak next to a gap or at the end of the grid
    may continue into it).

    Examples
    --------
    >>> _peak([0.1, 0.2, 0.3], [1.0, 2.0, 1.5]), _peak([0.1, 0.2, 0.3], [1.0, 2.0, None])
    ((0.2, 0.1, 0.3, True), (0.2, 0.1, 0.3, False))
    """
    ok = [i for i, h in enumerate(heights) if h is not None]
    if not ok:
        return None, -math.inf, math.inf, False
    i = max(ok, key=lambda j: heights[j])
    lo, hi = max(i - 1, 0), min(i + 1, len(values) - 1)
    resolved = 0 < i < len(values) - 1 and heights[lo] is not None and heights[hi] is not None
    return values[i], values[lo], values[hi], resolved


#: the Fig. 3.14 sweep searches start at tau_a = 0.05 (``synth.design.delay.sweeps.fig3_14_items``): a window
#: starting there (or below) is the one the thesis's procedure finds, "start small, increase until failure"
PROCEDURE_START = 0.05


def procedure_reading(point) -> float | None:
    """Tolerable τa of a Fig. 3.14 sweep point under the thesis's procedure (the window connected to τa ≈ 0).

    ``info["windows"]`` lists ``(first stable, last certified, first failure)`` per window; when the
    first window starts above :data:`PROCEDURE_START` the procedure fails at once (0.0); ``None`` when the
    point has no certified design at all.

    Examples
    --------
    >>> from synth.records import DesignRecord
    >>> pt = lambda w: DesignRecord("artificial-delay", "synth", {}, {"tau_max": 0.7}, None, {"windows": w})
    >>> procedure_reading(pt([[0.6, 0.7, 0.71]])), procedure_reading(pt([[0.0125, 0.02, 0.021], [0.5, 0.7, 0.71]]))
    (0.0, 0.02)
    """
    wins = sorted(point.info.get("windows") or [], key=lambda w: w[0])
    if not wins:
        return point.values.get("tau_max")
    return float(wins[0][1]) if wins[0][0] <= PROCEDURE_START * (1 + 1e-9) else 0.0


def _fig3_14(th, sweeps) -> list:
    claim = th.get("fig3_14_peak_tau_c")
    pts = sorted(sweeps.get("fig3_14", []), key=lambda p: float(p.info.get("sweep_value", 0)))
    if claim is None or not pts:
        return []
    xs = [float(p.info["sweep_value"]) for p in pts]
    cert = [p.values.get("tau_max") if p.verified else None for p in pts]
    first = [procedure_reading(p) if h is not None else None for p, h in zip(pts, cert)]
    readings = []
    for reading, hs, how in (
            ("thesis procedure (start small, increase until failure)", first,
             f"the window that starts at τa ≤ {num(PROCEDURE_START)}"),
            ("windows reading (largest certified delay in any window)", cert, "the largest certified τa, in any window")):
        x, left, right, resolved = _peak(xs, hs)
        st = P.REPRODUCED if x is not None and resolved and left <= claim <= right else P.DIFFERS
        where = (f"peak resolved to [{num(left)}, {num(right)}] by the grid" if resolved else
                 f"largest at τc = {num(x)} of the certified points; not resolved (the curve may go on "
                 f"rising towards τc = {num(right if right > x else left)})")
        readings.append((reading, how, x, st, where))
    gaps = [num(v) for v, h in zip(xs, cert) if h is None]
    retried = any(p.info.get("warm_retries_failed") for p in pts)
    gap_txt = (f"; no certified design at τc = {', '.join(gaps)} (the search found no stabilizing gains"
               + (", also not from its certified neighbours' designs" if retried else "") + ")" if gaps else "")
    # one row: the reading the thesis used (its procedure, Sec. 3.5.3); the other reading is evidence
    (r0, how0, x0, st0, where0), (r1, how1, x1, st1, where1) = readings
    zeros = [num(v) for v, h, c in zip(xs, first, cert) if h == 0.0 and c is not None]
    ev = (f"read as the {r0}: {how0}, {where0}"
          + (f"; the procedure fails at once (no window starting at τa ≤ {num(PROCEDURE_START)}) at τc = "
             f"{', '.join(zeros)}" if zeros else "")
          + f"; the other reading ({r1}) peaks at τc = {num(x1)}: {where1}" + gap_txt)
    return [P.Comparison("Fig. 3.14", "τc at which the tolerable τa peaks", f"≈ {num(claim)}", num(x0),
                         P.gate(st0, pts[0]) if x0 is not None else "failed", ev, thesis_value=claim,
                         synth_value=x0)]
