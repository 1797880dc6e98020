"""Certificate of a delay-margin design: the margin, the crossing, and the decay requirement.

A design with margin ``tau_bar`` (first imaginary-axis crossing in loop delay
``t``, :func:`.loop_family.loop_margin`) and the *decay requirement*

    alpha(t) <= -decay   for every t in [0, (1 - margin_frac) tau_bar]

(``alpha(t)`` the spectral abscissa of the loop at ``t``) is certified by:

1. the margin from the verifier (exact Chen-Gu-Nett for one delay, the ray
   margin for several) with its own success flag;
2. :func:`synth.verify.certify.certify_delay_loop` with ``decay`` on
   ``n_decay`` equispaced loop delays of ``[0, (1 - margin_frac) tau_bar]``
   (root counts bracket each abscissa to ``+-eps``); ``decay_achieved`` is
   ``-max alpha`` over those points;
3. the same with decay 0 on ``n_tail`` points of
   ``((1 - margin_frac) tau_bar, (1 - eta) tau_bar]``;
4. the crossing is real: the loop at ``(1 + eta) tau_bar`` is certified
   *unstable* (``eta = 1e-3``, raised to ``1e-2`` if marginal).

The grids of 2 and 3 are a necessary check, not a proof between grid points;
the proof of stability on ``[0, tau_bar)`` is the margin itself (1), which
the grid corroborates independently.  A design whose achieved decay is
below ``MARGINAL / tau_bar`` (``decay = 0`` asked: a root parked near
``s = 0``, a supremum approached, not a design) is *marginal* and never
``CERTIFIED``.  ``CERTIFIED`` needs all four, the requirement met and a
design that is not marginal; ``INACCURATE`` when a count is incomplete or the
requirement fails (the message says which); ``FAILED`` when the loop is
unstable at ``t = 0`` or no margin could be computed.
"""

from __future__ import annotations

import math

import numpy as np

from .certificate import Certificate, Status
from .certify import certify_delay_loop
from .loop_family import LoopFamily, LoopMargin

__all__ = ["certify_margin_design", "MARGINAL"]

#: achieved decay below ``MARGINAL / tau_bar`` is a root parked at ``s = 0`` (not a design)
MARGINAL = 1e-4


def _scan(family, controller, ts, decay):
    certs = [certify_delay_loop(family.system(controller, t), decay=decay) for t in ts]
    ok = all(c.certified and c.figures.get("stable") is True for c in certs)
    values = [c.value for c in certs]
    worst = max(v for v in values if v is not None) if any(v is not None for v in values) else math.nan
    return ok, worst, certs


def _beyond(family, controller, tau):
    for eta in (1e-3, 1e-2):
        c = certify_delay_loop(family.system(controller, (1.0 + eta) * tau))
        if c.certified and c.figures.get("stable") is False:
            return True, eta, c
    return False, eta, c


def certify_margin_design(family: LoopFamily, controller, margin: LoopMargin, *, decay: float,
                         margin_frac: float, s_max: float, n_decay: int = 12, n_tail: int = 4) -> Certificate:
    """Certify ``margin`` of ``controller`` and the decay requirement (module docstring).

    Returns
    -------
    Certificate
        ``kind="delay-margin"``, ``value`` = the margin ``tau_bar`` in loop
        delay; ``figures``: ``tau_bar``, ``omega``, ``method``,
        ``margin_success``, ``decay``, ``margin_frac``, ``decay_end`` (=
        ``(1 - margin_frac) tau_bar``), ``decay_achieved``, ``decay_points``,
        ``decay_ok``, ``tail_points``, ``tail_ok``, ``beyond_eta``,
        ``beyond_unstable``, ``beyond_abscissa``, ``marginal``.

    Examples
    --------
    >>> from synth.controllers import StaticGain
    >>> from synth.systems import DelayedFeedbackPlant
    >>> from .loop_family import loop_margin
    >>> fam = LoopFamily.of(DelayedFeedbackPlant.scalar(a=2.0, b=1.0))
    >>> k = StaticGain([[-2.1]])
    >>> c = certify_margin_design(fam, k, loop_margin(fam, k, s_max=5.0), decay=0.0, margin_frac=0.1,
    ...                          s_max=5.0, n_decay=3, n_tail=2)
    >>> c.status.value, round(c.value, 4), c.figures["beyond_unstable"]
    ('certified', 0.4839, True)
    """
    figures = {"tau_bar": margin.tau, "omega": margin.omega, "method": margin.method,
               "margin_success": margin.success, "decay": decay, "margin_frac": margin_frac}
    if not margin.stable_at_zero:
        return Certificate("delay-margin", Status.FAILED, None, "the loop is not stable at loop delay 0", figures)
    tau = margin.tau
    finite = math.isfinite(tau)
    end = (1.0 - margin_frac) * tau if finite else None
    if not finite:  # no crossing (up to s_max for the ray): the decay is checked on [0, s_max]
        end = s_max
    ts = np.linspace(0.0, end, n_decay)
    decay_ok, worst, _ = _scan(family, controller, ts, decay)
    achieved = -worst if math.isfinite(worst) else None
    figures.update(decay_end=end, decay_points=int(n_decay), decay_ok=decay_ok, decay_achieved=achieved)
    problems = []
    if not margin.success:
        problems.append("the margin verifier did not polish every crossing")
    marginal = achieved is not None and achieved < MARGINAL / (tau if finite and tau > 0 else 1.0)
    figures["marginal"] = marginal
    if marginal:
        problems.append(f"marginal design: achieved decay {achieved:.3g} (a root parked near s = 0, a supremum "
                        f"approached); ask for a decay rate")
    if not decay_ok:
        problems.append(f"decay requirement {decay:g} not met on [0, {end:.6g}] "
                        f"(achieved {achieved if achieved is None else round(achieved, 6)})")
    if finite:
        tail = np.linspace(end, (1.0 - 1e-3) * tau, n_tail + 1)[1:]
        tail_ok, _, _ = _scan(family, controller, tail, 0.0)
        beyond_ok, eta, cb = _beyond(family, controller, tau)
        figures.update(tail_points=int(n_tail), tail_ok=tail_ok, beyond_eta=eta, beyond_unstable=beyond_ok,
                       beyond_abscissa=cb.value)
        if not tail_ok:
            problems.append(f"not certified stable on the grid of ({end:.6g}, {tau:.6g})")
        if not beyond_ok:
            problems.append(f"not certified unstable at (1 + {eta:g}) tau_bar: the crossing is not confirmed")
    if problems:
        return Certificate("delay-margin", Status.INACCURATE, tau, "; ".join(problems), figures)
    what = f"tau_bar = {tau:.8g} ({margin.method})" if finite else "no crossing found"
    msg = (f"{what}; abscissa <= -{decay:g} certified at {n_decay} loop delays of [0, {end:.6g}] "
           f"(achieved decay {achieved:.4g})")
    if finite:
        msg += f"; stable on {n_tail} more up to tau_bar, unstable at (1 + {figures['beyond_eta']:g}) tau_bar"
    return Certificate("delay-margin", Status.CERTIFIED, tau, msg, figures)
