"""The closed loop as a function of the *loop delay*, and its delay margin.

The plant's delays ``(tau_a, tau_s)`` fix a direction ``(r_a, r_s)``,
``r_a + r_s = 1`` (input delay only, ``(1, 0)``, when both are zero); the
loop delay ``t >= 0`` is the total round-trip delay, ``tau_a = r_a t``,
``tau_s = r_s t``.  An artificial controller delay ``tau_c`` is part of the
controller and is held.  :class:`LoopFamily` closes the loop at any ``t``;
:func:`loop_margin` returns the first ``t > 0`` at which a root reaches the
imaginary axis:

* one delay, proportional to ``t`` (static gain; dynamic controller with
  input delay only or sensing delay only): the exact Chen-Gu-Nett margin of
  ``(A0, A1)`` (:func:`synth.verify.margin.delay_margin`);
* several delays: the ray margin (:func:`synth.verify.ray.ray_delay_margin`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..controllers import delay_closed_loop
from ..errors import NotHurwitzError
from ..spectrum import rightmost_roots
from ..systems import DelayedFeedbackPlant, DelaySystem
from .margin import DelayMarginResult, delay_margin
from .ray import ray_delay_margin

__all__ = ["LoopFamily", "LoopMargin", "loop_margin", "abscissa", "ZERO_TOL"]

#: a loop whose abscissa at ``t = 0`` is above ``-ZERO_TOL (1 + ||M||)`` is not counted as
#: stable: a root at ``s = 0`` within rounding is a root at 0 for every delay, and the
#: margin verifiers (crossings with ``omega > 0``) do not see roots passing through it
ZERO_TOL = 1e-9


@dataclass(frozen=True)
class LoopFamily:
    """Closed loops of ``plant`` along the loop delay ``t`` (module docstring).

    Examples
    --------
    >>> from synth.controllers import StaticGain
    >>> fam = LoopFamily.of(DelayedFeedbackPlant.scalar(a=1.0, b=1.0, tau_a=0.3))
    >>> fam.system(StaticGain([[-2.0]]), 0.5).delays
    (0.5,)
    """

    plant: DelayedFeedbackPlant
    r_a: float
    r_s: float

    @classmethod
    def of(cls, plant: DelayedFeedbackPlant) -> "LoopFamily":
        total = plant.tau_a + plant.tau_s
        if total == 0.0:
            return cls(plant, 1.0, 0.0)
        return cls(plant, plant.tau_a / total, plant.tau_s / total)

    def system(self, controller, t: float) -> DelaySystem:
        """The closed loop at loop delay ``t``."""
        t = float(t)
        return delay_closed_loop(self.plant.with_delays(self.r_a * t, self.r_s * t), controller)

    def single_delay(self, controller) -> tuple[np.ndarray, np.ndarray, float] | None:
        """``(A0, A1, d)`` when the loop at ``t`` is ``x' = A0 x + A1 x(t - d t)``; else None."""
        s1, s2 = self.system(controller, 1.0), self.system(controller, 2.0)
        if len(s1.delays) != 1 or len(s2.delays) != 1:
            return None
        if not math.isclose(s2.delays[0], 2.0 * s1.delays[0], rel_tol=1e-12):
            return None
        if not (np.array_equal(s1.A0, s2.A0) and np.array_equal(s1.matrices[0], s2.matrices[0])):
            return None
        return np.array(s1.A0), np.array(s1.matrices[0]), s1.delays[0]


@dataclass(frozen=True)
class LoopMargin:
    """Delay margin in loop delay: stable for every ``t`` in ``[0, tau)``.

    Attributes
    ----------
    tau : float
        Margin (``inf``: no crossing; for ``method="ray"``, none up to ``s_max``).
    omega : float
        Crossing frequency (``nan`` when ``tau`` is infinite).
    method : str
        ``"exact"`` or ``"ray"``.
    success : bool
        The verifier's own flag (every crossing polished / located).
    stable_at_zero : bool
        The loop at ``t = 0`` is exponentially stable (else ``tau = 0``).
    raw : DelayMarginResult or None
    """

    tau: float
    omega: float
    method: str
    success: bool
    stable_at_zero: bool
    raw: DelayMarginResult | None = None


def abscissa(system: DelaySystem, count: int = 3) -> float:
    """Spectral abscissa of ``system`` (uncertified, for the optimizer)."""
    return rightmost_roots(system, count=count, certify=False).abscissa


def loop_margin(family: LoopFamily, controller, *, s_max: float, method: str = "exact") -> LoopMargin:
    """Delay margin of ``controller`` in loop delay (module docstring).

    A loop whose abscissa at ``t = 0`` is not below ``-ZERO_TOL (1 + ||M||)``
    (``M`` the loop matrix at ``t = 0``) gets ``stable_at_zero=False``.
    ``method`` is the single-delay verifier (``"exact"`` or ``"fst"``); a loop
    with several delays always uses the ray margin up to ``s_max``.

    Examples
    --------
    ``x' = 2 x - 2.1 x(t - t)``: ``arccos(2/2.1) / sqrt(2.1^2 - 4) = 0.4839``.

    >>> from synth.controllers import StaticGain
    >>> fam = LoopFamily.of(DelayedFeedbackPlant.scalar(a=2.0, b=1.0))
    >>> m = loop_margin(fam, StaticGain([[-2.1]]), s_max=5.0)
    >>> round(m.tau, 4), m.method
    (0.4839, 'exact')
    """
    sys0 = family.system(controller, 0.0)  # an ODE unless an artificial delay is held
    a0 = abscissa(sys0) if sys0.delays else float(np.max(np.linalg.eigvals(sys0.A0).real))
    if not a0 < -ZERO_TOL * (1.0 + np.linalg.norm(sys0.A0, 2)):
        return LoopMargin(0.0, math.nan, method, True, False)
    single = family.single_delay(controller)
    if single is not None:
        A0, A1, d = single
        try:
            r = delay_margin(A0, A1, method=method)
        except NotHurwitzError:
            return LoopMargin(0.0, math.nan, method, True, False)
        return LoopMargin(r.tau / d, r.omega, method, r.success, True, r)
    try:
        r = ray_delay_margin(lambda t: family.system(controller, t), s_max=s_max)
    except NotHurwitzError:
        return LoopMargin(0.0, math.nan, "ray", True, False)
    return LoopMargin(r.tau, r.omega, "ray", r.success, True, r)
