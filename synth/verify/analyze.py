"""Delay-margin certificate and the one-call analysis of a delay system.

* :func:`certify_delay_margin` -- the first ``s`` along the ray ``s tau_k`` of
  ``system``'s delays at which a root reaches the imaginary axis, proven by two
  independent methods plus root counts;
* :func:`analyze_delay_system` -- rightmost roots, certified abscissa, delay
  margin along the ray and stability windows (what ``synth analyze`` prints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import as_scalar
from ..errors import DimensionError, InvalidValueError
from ..spectrum import rightmost_roots, unstable_root_count
from ..systems import DelaySystem
from .certificate import Certificate, Status
from .certify import certify_delay_loop
from .margin import delay_margin
from .ray import ray_delay_margin
from .windows import StabilityWindows, stability_windows

__all__ = ["certify_delay_margin", "DelayAnalysis", "analyze_delay_system", "analysis_ok", "margin_absent"]


def _check(system, s_max) -> float:
    if not isinstance(system, DelaySystem):
        raise InvalidValueError(f"system must be a synth.DelaySystem; got {type(system).__name__}")
    if system.n == 0:
        raise DimensionError("system.A0 must be at least 1x1; got a 0x0 system")
    return as_scalar("s_max", s_max, positive=True)


def _end_counts(system: DelaySystem, s: float, gap: float, max_points: int) -> dict:
    """Roots in ``Re >= 0`` just below and just above the margin ``s``."""
    below = unstable_root_count(system.with_delays_scaled(s * (1.0 - gap)), max_points=max_points)
    above = unstable_root_count(system.with_delays_scaled(s * (1.0 + gap)), max_points=max_points)
    return {"count_below": below.count, "count_above": above.count}


def certify_delay_margin(system: DelaySystem, *, s_max: float = 100.0, gap: float = 1e-6, rtol: float = 1e-7,
                         max_points: int = 40000, track: bool = False,
                         windows: StabilityWindows | None = None) -> Certificate:
    """Certify the delay margin ``s*`` along the ray ``tau_k -> s tau_k`` of ``system``.

    ``s*`` is the smallest ``s > 0`` with ``det Delta(j omega; s) = 0``; the
    ray is stable on ``[0, s*)`` (``A0 + sum A_k`` must be Hurwitz).  For one
    delay the margin *delay* is ``s* tau_1``.

    Proof.  *One delay*: the exact Chen-Gu-Nett margin and the frequency
    sweeping test (:func:`delay_margin`, ``"exact"`` / ``"fst"``) agree to
    ``rtol``; *several delays*: the stability-window bookkeeping
    (:func:`stability_windows`, phase sweep, its own certificate certified)
    and argument-principle counts at 8 points of ``(0, s*)`` that find no root
    in ``Re >= 0`` -- with ``track=True`` the tracking ray margin
    (:func:`ray_delay_margin`, run to ``1.25 s*``; slow: one collocation per
    step) must agree to ``rtol`` instead.  ``windows`` may pass a
    :func:`stability_windows` result of the same system and ``s_max`` to reuse.  In both cases an
    argument-principle count finds no root in ``Re >= 0`` at ``s* (1 -
    gap)`` and at least one at ``s* (1 + gap)`` (the end is a crossing).

    Returns
    -------
    Certificate
        ``kind="delay-margin"``, ``value = s*`` (``inf`` when no crossing up to
        ``s_max``); ``figures``: ``scale``, ``delays_at_margin``, ``omega``,
        the two methods' values, ``count_below``/``count_above``.  Unstable
        at ``s = 0`` (abscissa of ``A0 + sum A_k`` above ``1e-9 (1 + ||A0 +
        sum A_k||)``) is a decided ``s* = 0``: ``CERTIFIED``, value 0;
        ``FAILED`` when that abscissa is within the tolerance of 0.

    Examples
    --------
    Thesis Example 3.1, ``x' = 2 x - 2.1 x(t - tau)``, ``tau* = 0.4839``:

    >>> c = certify_delay_margin(DelaySystem([[2.0]], [([[-2.1]], 1.0)]))
    >>> c.status.value, round(c.value, 4), c.figures["methods"]
    ('certified', 0.4839, ['exact', 'fst'])
    """
    s_max = _check(system, s_max)
    gap = as_scalar("gap", gap, positive=True)
    A_sum = system.at_zero_delay()
    alpha0 = float(np.max(np.linalg.eigvals(A_sum).real))
    clear = 1e-9 * (1.0 + float(np.linalg.norm(A_sum, 2)))   # eigenvalues of a finite matrix: decided beyond this
    if alpha0 >= 0 or not system.delays:
        if alpha0 > clear:
            why, st = f"no margin (s* = 0): unstable at s = 0 (abscissa of A0 + sum A_k is {alpha0:.6g})", Status.CERTIFIED
        elif alpha0 >= 0:
            why, st = (f"marginal at s = 0 (abscissa of A0 + sum A_k is {alpha0:.3g}, within {clear:.1e} of 0): "
                       "no margin can be decided"), Status.FAILED
        else:
            why, st = "no delays: the ray is constant", Status.CERTIFIED
        return Certificate("delay-margin", st, 0.0 if alpha0 >= 0 else math.inf, why, {"zero_delay_abscissa": alpha0})
    if len(system.delays) == 1:
        t1 = system.delays[0]
        ex = delay_margin(system.A0, system.matrices[0], method="exact")
        fs = delay_margin(system.A0, system.matrices[0], method="fst")
        a, b, omega = ex.tau / t1, fs.tau / t1, ex.omega
        methods, ok_methods = ["exact", "fst"], ex.success and fs.success
    else:
        w = windows if windows is not None else stability_windows(system, s_max)
        ends = [c.s for c in w.crossings]
        a = w.windows[0][1] if w.windows and w.windows[0][0] == 0.0 else 0.0
        a = math.inf if (a == s_max and s_max not in ends) else a
        first = [c for c in w.crossings if c.s == a]
        omega = first[0].omega if first else math.nan
        if track and math.isfinite(a):  # tracking the rightmost roots: independent but slow
            rm = ray_delay_margin(system.with_delays_scaled, s_max=min(s_max, 1.25 * a))
            b, ok_b, second = rm.tau, rm.success, "ray"
        else:  # root counts at 8 points of [0, min(a, s_max)) must all be 0
            top = min(a, s_max)
            pts = np.linspace(top / 8, top, 8) * (1.0 - 2 * gap)
            cnt = [unstable_root_count(system.with_delays_scaled(p), max_points=max_points).count for p in pts]
            bad = [p for p, c in zip(pts, cnt) if c != 0]
            b, ok_b, second = (a if not bad else float(bad[0])), None not in cnt, "counts"
        methods, ok_methods = ["windows", second], w.certificate.certified and ok_b
    s_star = a
    figures = {"methods": methods, "values": [a, b], "omega": omega, "zero_delay_abscissa": alpha0, "gap": gap}
    problems = [] if ok_methods else ["a method did not complete its own checks"]
    if not (a == b or (math.isfinite(a) and math.isfinite(b) and abs(a - b) <= rtol * max(1.0, abs(a)))):
        problems.append(f"methods disagree: {methods[0]} {a:.10g} vs {methods[1]} {b:.10g}")
    if math.isfinite(s_star) and s_star <= s_max:
        figures.update(_end_counts(system, s_star, gap, max_points))
        figures["scale"] = s_star
        figures["delays_at_margin"] = [s_star * t for t in system.delays]
        if figures["count_below"] != 0:
            problems.append(f"count just below the margin is {figures['count_below']} (must be 0)")
        if not figures["count_above"]:
            problems.append(f"count just above the margin is {figures['count_above']} (must be >= 1)")
    status = Status.INACCURATE if problems else Status.CERTIFIED
    msg = "; ".join(problems) if problems else (
        f"margin s* = {s_star:.10g} ({' = '.join(methods)}); 0 roots in Re >= 0 at s*(1 - {gap:g}), "
        f"{figures.get('count_above')} at s*(1 + {gap:g})" if math.isfinite(s_star) else
        f"no crossing ({' and '.join(methods)} agree)")
    return Certificate("delay-margin", status, s_star, msg, figures)


@dataclass(frozen=True)
class DelayAnalysis:
    """Result of :func:`analyze_delay_system`.

    Attributes
    ----------
    system : DelaySystem
    roots : tuple of complex
        Rightmost roots (``rightmost_roots(count=count, certify=False)``; the
        abscissa certificate proves the first).
    abscissa : Certificate
        :func:`certify_delay_loop` of ``system`` (``s = 1``).
    margin : Certificate
        :func:`certify_delay_margin` along the ray of ``system``'s delays.
    windows : StabilityWindows
        :func:`stability_windows` on ``[0, s_max]``.
    """

    system: DelaySystem
    roots: tuple[complex, ...]
    abscissa: Certificate
    margin: Certificate
    windows: StabilityWindows

    def to_json(self) -> dict:
        """Plain JSON: roots as ``[re, im]``, the three certificates, the windows."""
        return {"n": self.system.n, "delays": list(self.system.delays),
                "roots": [[z.real, z.imag] for z in self.roots],
                "abscissa": self.abscissa.to_json(), "delay_margin": self.margin.to_json(),
                "stability_windows": self.windows.to_json()}


def analyze_delay_system(system: DelaySystem, *, s_max: float, count: int = 6) -> DelayAnalysis:
    """Rightmost roots, certified abscissa, delay margin along the ray and stability windows.

    Examples
    --------
    >>> r = analyze_delay_system(DelaySystem([[2.0]], [([[-2.1]], 0.3)]), s_max=4.0)
    >>> r.abscissa.certified, round(r.margin.value * 0.3, 4), len(r.windows.windows)
    (True, 0.4839, 1)
    """
    s_max = _check(system, s_max)
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise InvalidValueError(f"count must be a positive integer; got {count!r}")
    rr = rightmost_roots(system, count=int(count), certify=False)
    win = stability_windows(system, s_max)
    return DelayAnalysis(system, tuple(complex(z) for z in rr.roots), certify_delay_loop(system, count=int(count)),
                         certify_delay_margin(system, s_max=s_max, windows=win), win)


def margin_absent(cert: dict) -> bool:
    """The delay-margin certificate (JSON) proves "unstable at s = 0": there is no margin (a finding, not a failure).

    Examples
    --------
    >>> margin_absent({"status": "certified", "figures": {"zero_delay_abscissa": 0.5}})
    True
    """
    return cert.get("status") == "certified" and (cert.get("figures") or {}).get("zero_delay_abscissa", -1.0) > 0


def analysis_ok(doc: dict) -> bool:
    """Every certificate of an analysis (``DelayAnalysis.to_json()``) certified (a margin absent because the
    system is unstable at ``s = 0`` is a certified margin ``s* = 0``)."""
    certs = [doc["abscissa"], doc["delay_margin"], doc["stability_windows"]["certificate"]]
    return all(c["status"] == "certified" for c in certs)
