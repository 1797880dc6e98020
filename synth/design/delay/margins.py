"""Delay margins of a *fixed* design (notion ii of ``METHODS.md``).

For a design with loop delays ``(tau_a, tau_s)`` and artificial delay
``tau_c``, the loop delays are scaled by ``s >= 0``:

* **held**: ``(s tau_a, s tau_s, tau_c)`` -- the artificial delay is part of
  the controller and stays at its design value;
* **scaled**: ``(s tau_a, s tau_s, s tau_c)`` -- every delay grows together.

The margin is ``s_bar (tau_a + tau_s)`` with ``s_bar = sup {s : stable for
every s' in [0, s]}``, expressed as a total loop delay so that it can be
set beside the Middleton-Miller limit ``2/a`` (no finite-dimensional LTI
controller reaches a delay margin of ``2/a`` for ``exp(-s tau)/(s - a)``).
A margin of 0 means the loop is unstable at ``s = 0``; ``None`` means no
crossing was found up to ``s_max`` (reported with ``capped=True``).

The numbers come from :mod:`synth.verify`: ``delay_margin(method="exact")``
when the scaled loop has a single delay, else ``ray_delay_margin``; when that
fails its cross-check, from a scan of the fast abscissa along the ray with
bisection of the first crossing.
This module is a thin caller of the verifiers; it never optimizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...controllers import ArtificialDelayController, StaticGain  # noqa: F401 (StaticGain: doctests)
from ...errors import InvalidValueError
from ...systems import DelayedFeedbackPlant
from ...verify import delay_margin, ray_delay_margin
from ...verify.certify import certify_delay_loop
from .loops import closed_loop_at, search_abscissa

__all__ = ["RayMargin", "DesignMargins", "ray_margin", "design_margins"]


@dataclass(frozen=True)
class RayMargin:
    """First loss of stability along ``s -> family(s)``.

    Attributes
    ----------
    s_bar : float or None
        Stable on ``[0, s_bar)``; ``0.0`` if unstable at ``s = 0``; ``None`` if
        no crossing up to ``s_max``.
    abscissa_at_zero : float
    capped : bool
        ``True`` if the scan reached ``s_max`` without a crossing.
    method : str
    """

    s_bar: float | None
    abscissa_at_zero: float
    capped: bool
    method: str


def _abscissa_at_zero(family) -> tuple[float, str]:
    """Abscissa at ``s = 0`` and a note: certified, or the fast value when the certificate is undecided.

    A loop whose root sits within the certificate's ``eps`` of 0 at ``s = 0``
    (a design approaching a supremum) is marginal: its fast abscissa is used
    and the note says ``"marginal at s=0"`` (``inf`` if even that fails).
    """
    c = certify_delay_loop(family(0.0))
    if c.value is not None and c.figures.get("stable") is not None:
        return float(c.value), ""
    return search_abscissa(family(0.0)), " (marginal at s=0: uncertified)"


def _scan(family, s_max: float, step: float, tol: float) -> RayMargin:
    a0, note = _abscissa_at_zero(family)
    if a0 >= 0:
        return RayMargin(0.0, a0, False, "scan" + note)
    lo = 0.0
    for s in np.arange(step, s_max + 0.5 * step, step):
        if search_abscissa(family(float(s))) >= 0:
            hi = float(s)
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                if search_abscissa(family(mid)) >= 0:
                    hi = mid
                else:
                    lo = mid
            return RayMargin(0.5 * (lo + hi), a0, False, "scan" + note)
        lo = float(s)
    return RayMargin(None, a0, True, "scan" + note)


def ray_margin(family, *, s_max: float = 4.0, step: float = 0.02, tol: float = 1e-9,
               check_step: float = 0.1) -> RayMargin:
    """First ``s`` at which ``family(s)`` (a DelaySystem) loses stability.

    Uses :func:`synth.verify.ray_delay_margin`; when it reports no success,
    or the cross-check (fast abscissa on a grid of step ``check_step`` below
    its answer and just before it) finds an unstable point, a scan of the
    fast abscissa with step ``step`` (a stability window narrower than
    ``step`` could be missed) and bisection to ``tol`` is used instead.  The
    abscissa at ``s = 0`` is certified (:func:`~synth.verify.certify.certify_delay_loop`).

    Examples
    --------
    >>> from synth import DelaySystem
    >>> m = ray_margin(lambda s: DelaySystem([[2.0]], [([[-2.1]], s)]), s_max=1.0)
    >>> round(m.s_bar, 4)
    0.4839
    """
    if not (np.isfinite(s_max) and s_max > 0):
        raise InvalidValueError(f"s_max must be a positive finite number; got {s_max!r}")
    a0, note = _abscissa_at_zero(family)
    if a0 >= 0:
        return RayMargin(0.0, a0, False, "ray_delay_margin" + note)
    r = ray_delay_margin(family, s_max=s_max)
    if not r.success:
        return _scan(family, s_max, step, tol)
    s_bar = float(r.tau)
    # cross-check: stable on a coarse grid below s_bar and just before it; otherwise
    # an earlier crossing was missed (e.g. a slow pair near the origin) -> scan
    grid = list(np.arange(check_step, min(s_bar, s_max), check_step))
    grid.append(min(s_bar, s_max) * (1 - 1e-6))
    if any(search_abscissa(family(float(s))) >= 0 for s in grid):
        return _scan(family, s_max, step, tol)
    if not np.isfinite(s_bar):
        return RayMargin(None, a0, True, "ray_delay_margin" + note)
    return RayMargin(s_bar, a0, False, "ray_delay_margin" + note)


@dataclass(frozen=True)
class DesignMargins:
    """Delay margins of one design, as total loop delays ``s_bar (tau_a + tau_s)``.

    Attributes
    ----------
    delay_margin : float or None
        Artificial delay held at its design value.
    delay_margin_scaled : float or None
        Artificial delay scaled with the loop delays (equals ``delay_margin``
        for static / dynamic designs).
    held, scaled : RayMargin
    """

    delay_margin: float | None
    delay_margin_scaled: float | None
    held: RayMargin
    scaled: RayMargin


def _single_delay_margin(family, s_max: float) -> RayMargin | None:
    """Exact (Chen-Gu-Nett) margin when ``family(s)`` has one delay ``s * tau``; else None."""
    sys1 = family(1.0)
    if len(sys1.delays) != 1 or len(family(0.5).delays) != 1 or \
            abs(family(0.5).delays[0] - 0.5 * sys1.delays[0]) > 1e-12 * sys1.delays[0]:
        return None
    a0, note = _abscissa_at_zero(family)
    if a0 >= 0:
        return RayMargin(0.0, a0, False, "delay_margin exact" + note)
    r = delay_margin(sys1.A0, sys1.matrices[0], method="exact")
    if not r.success:
        return None
    s_bar = float(r.tau) / sys1.delays[0]
    if not np.isfinite(s_bar) or s_bar > s_max:
        return RayMargin(None, a0, True, "delay_margin exact" + note)
    return RayMargin(s_bar, a0, False, "delay_margin exact" + note)


def design_margins(plant: DelayedFeedbackPlant, controller, *, tau_c: float = 0.0,
                   s_max: float = 4.0) -> DesignMargins:
    """Delay margins (held and scaled artificial delay) of a fixed design.

    Parameters
    ----------
    plant : DelayedFeedbackPlant
        Carries the design's ``tau_a``, ``tau_s`` (not both zero).
    controller : StaticGain, DynamicController or ArtificialDelayController
    tau_c : float
        Design artificial delay (used only for an ArtificialDelayController;
        default: the controller's own ``tau_c``).
    s_max : float
        Largest scale factor examined.

    Examples
    --------
    Example 3.1, ``x' = 2x - 2.1 x(t - tau)``: the margin is 0.4839.

    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0, tau_a=0.2, tau_s=0.2)
    >>> m = design_margins(p, StaticGain([[-2.1]]), s_max=2.0)
    >>> round(m.delay_margin, 4), m.delay_margin == m.delay_margin_scaled
    (0.4839, True)
    """
    total = plant.tau_a + plant.tau_s
    if not total > 0:
        raise InvalidValueError("plant.tau_a + plant.tau_s must be positive to scale the loop delays")
    if isinstance(controller, ArtificialDelayController):
        tc = tau_c or controller.tau_c
    else:
        tc = 0.0

    def held(s):
        return closed_loop_at(plant, controller, (s * plant.tau_a, s * plant.tau_s, tc))

    def scaled(s):
        return closed_loop_at(plant, controller, (s * plant.tau_a, s * plant.tau_s, s * tc))

    mh = _single_delay_margin(held, s_max) or ray_margin(held, s_max=s_max)
    ms = mh if tc == 0.0 else (_single_delay_margin(scaled, s_max) or ray_margin(scaled, s_max=s_max))

    def total_of(m):
        return None if m.s_bar is None else m.s_bar * total

    return DesignMargins(total_of(mh), total_of(ms), mh, ms)
