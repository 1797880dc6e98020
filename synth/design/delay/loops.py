"""Chapter-3 loop geometry: delay rays, closed loops at given delays, controllers, checks.

* :class:`DelayRay` -- delays ``(tau_a, tau_s, tau_c) = base + t * direction``;
* :func:`closed_loop_at` -- the closed loop with the plant's delays and ``tau_c`` replaced;
* :func:`search_abscissa` -- the fast, *uncertified* abscissa used inside searches;
* :func:`certify_design` -- the certificate of a design at its delays
  (:func:`synth.verify.certify.certify_delay_loop`);
* :func:`controller_of` -- a controller of a family from its parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ...controllers import ArtificialDelayController, DynamicController, StaticGain, delay_closed_loop
from ...errors import InvalidValueError
from ...spectrum import rightmost_roots
from ...systems import DelayedFeedbackPlant, DelaySystem
from ...verify.certificate import Certificate
from ...verify.certify import certify_delay_loop
from .methods.evaluate import INNER_DEGREE, trusted_roots

__all__ = ["DelayRay", "closed_loop_at", "search_abscissa", "certify_design", "controller_of", "FAMILIES"]

FAMILIES = ("static", "dynamic", "artificial-delay")


@dataclass(frozen=True)
class DelayRay:
    """Delays ``(tau_a, tau_s, tau_c) = base + t * direction``.

    Parameters
    ----------
    base : (3,) tuple of float
        Delays at ``t = 0`` (non-negative).
    direction : (3,) tuple of float
        Non-negative, not all zero.

    Examples
    --------
    >>> DelayRay(direction=(1, 1, 1)).at(0.3565)
    (0.3565, 0.3565, 0.3565)
    >>> DelayRay(direction=(-1, 0, 0))
    Traceback (most recent call last):
    ...
    synth.errors.InvalidValueError: DelayRay.direction must be three non-negative finite numbers, not all zero; got (-1, 0, 0)
    """

    base: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        for name, val, allow_zero in (("base", self.base, True), ("direction", self.direction, False)):
            try:
                arr = np.asarray(val, dtype=float)
            except (TypeError, ValueError):
                arr = np.array([np.nan])
            bad = arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0)
            if not bad and not allow_zero and not np.any(arr > 0):
                bad = True
            if bad:
                what = "three non-negative finite numbers" + ("" if allow_zero else ", not all zero")
                raise InvalidValueError(f"DelayRay.{name} must be {what}; got {val!r}")
            object.__setattr__(self, name, tuple(float(x) for x in arr))

    def at(self, t: float) -> tuple[float, float, float]:
        """The delays ``(tau_a, tau_s, tau_c)`` at ray parameter ``t``."""
        return tuple(round(b + t * d, 15) for b, d in zip(self.base, self.direction))


def closed_loop_at(plant: DelayedFeedbackPlant, controller: Any, delays) -> DelaySystem:
    """Closed loop with the plant's delays and the controller's ``tau_c`` replaced.

    ``delays = (tau_a, tau_s, tau_c)``; ``tau_c`` is ignored unless the
    controller is an :class:`~synth.ArtificialDelayController`.
    """
    ta, ts, tc = delays
    p = plant.with_delays(tau_a=ta, tau_s=ts)
    if isinstance(controller, ArtificialDelayController):
        controller = controller.with_tau_c(tc)
    return delay_closed_loop(p, controller)


def search_abscissa(system: DelaySystem, *, degree: int = INNER_DEGREE) -> float:
    """Fast spectral abscissa for search decisions: fixed degree, Newton-refined, **not certified**.

    ``inf`` when the roots cannot be computed or trusted (an unconverged
    estimate right of the converged ones), so a failed computation never
    counts as stable.  Results of a search are certified afterwards with
    :func:`certify_design`.

    Examples
    --------
    >>> s = DelaySystem([[2.0]], [([[-2.1]], 0.4)])
    >>> round(search_abscissa(s), 4)  # Lambert W: 2 + Re W0(-0.84 exp(-0.8)) / 0.4
    -0.4572
    """
    try:
        rr = rightmost_roots(system, count=2, degree=degree, certify=False)
    except (np.linalg.LinAlgError, ArithmeticError, MemoryError):
        return np.inf
    roots, ok = trusted_roots(rr)
    return float(roots[0].real) if ok else np.inf


def certify_design(plant: DelayedFeedbackPlant, controller: Any, delays, *, decay: float = 0.0) -> Certificate:
    """:func:`~synth.verify.certify.certify_delay_loop` of the loop at ``delays``.

    Examples
    --------
    >>> c = certify_design(DelayedFeedbackPlant.scalar(2.0, 1.0), StaticGain([[-2.1]]), (0.4, 0.0, 0.0))
    >>> c.status.value, round(c.value, 4), c.figures["stable"]
    ('certified', -0.4572, True)
    """
    return certify_delay_loop(closed_loop_at(plant, controller, delays), decay=decay)


def _mat(d: Mapping, key: str, scalar: str | None = None) -> np.ndarray:
    if key in d:
        return np.atleast_2d(np.asarray(d[key], dtype=float))
    if scalar is not None and scalar in d:
        return np.atleast_2d(np.asarray(d[scalar], dtype=float))
    raise InvalidValueError(f"controller needs {key!r}" + (f" or {scalar!r}" if scalar else ""))


def controller_of(family: str, d: Mapping[str, Any], *, n: int = 1, m: int = 1):
    """Controller of ``family`` from parameters in ``d``.

    ``static``: ``K`` (``m x n``) or scalar ``k``.  ``dynamic``: ``Ac, Bc, Cc,
    Dc`` (any order; ``Dc != 0`` is biproper) or scalar ``a_c, b_c`` with the
    thesis's ``Cc = 1, Dc = 0``.  ``artificial-delay``: ``Ac, Bc`` (and
    ``Cc``) or scalar ``a_c, b_c``, plus ``tau_c``.

    Examples
    --------
    >>> controller_of("dynamic", {"a_c": -2.0, "b_c": -3.0}).parameters.tolist()
    [-2.0, -3.0, 1.0, 0.0]
    >>> controller_of("static", {"K": [[-1.0, 0.5]]}, n=2).K.shape
    (1, 2)
    """
    if family == "static":
        return StaticGain(_mat(d, "K", "k"))
    if family == "dynamic":
        Ac, Bc = _mat(d, "Ac", "a_c"), _mat(d, "Bc", "b_c")
        q = Ac.shape[0]
        Cc = _mat(d, "Cc") if "Cc" in d else np.eye(m, q)
        Dc = _mat(d, "Dc") if "Dc" in d else np.zeros((m, n))
        return DynamicController(Ac, Bc, Cc, Dc)
    if family == "artificial-delay":
        kw = {"Cc": _mat(d, "Cc")} if "Cc" in d else {}
        return ArtificialDelayController(Ac=_mat(d, "Ac", "a_c"), Bc=_mat(d, "Bc", "b_c"),
                                         tau_c=float(d.get("tau_c", 0.0)), **kw)
    raise InvalidValueError(f"controller family must be one of {FAMILIES}; got {family!r}")
