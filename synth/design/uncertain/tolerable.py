"""The "max-uncertainty" objective: the largest tolerable interval for a controller of a given order.

:func:`maximize_tolerable_bound` is the public entry point (any plant
``x' = (A + r dA) x + (B + r dB) u``, any ``n``, ``m``): order 0 searches
static gains (:func:`~synth.design.uncertain.static.best_static_bound`),
order ``>= 1`` dynamic controllers (:func:`~synth.design.uncertain.dynamic.design_dynamic`,
started from the best static gain unless ``initial`` is given).  The answer
is re-verified by Lemma 2.1 and certified by
:func:`synth.verify.certify.certify_interval`; its ``status`` is the
certificate's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from ...controllers import StaticGain
from ...errors import InvalidValueError
from ...systems import UncertainPlant
from ...verify.certificate import Certificate, Status
from .dynamic import design_dynamic
from .records import certify_design
from .static import best_static_bound

__all__ = ["TolerableBoundResult", "maximize_tolerable_bound"]


@dataclass(frozen=True)
class TolerableBoundResult:
    """Best controller of one order for the tolerable interval, with its certificate.

    Attributes
    ----------
    status : Status
        The certificate's status; ``FAILED`` when no stabilizing controller was found.
    message : str
    order : int
        0 for a static gain.
    controller : StaticGain or DynamicController or None
    r_min, r_max : float
        Lemma 2.1 interval of ``controller`` (``nan`` when failed, ``+-inf`` for no crossing).
    symmetric_bound : float
        ``min(-r_min, r_max)`` (0 when failed).
    certificate : Certificate or None
        From :func:`synth.verify.certify.certify_interval`.
    seconds : float
    search : Any
        The search's own result (:class:`~synth.design.uncertain.static.StaticBoundResult`
        or :class:`~synth.design.uncertain.dynamic.DynamicResult`: starts, histories).
    """

    status: Status
    message: str
    order: int
    controller: Any
    r_min: float
    r_max: float
    symmetric_bound: float
    certificate: Certificate | None
    seconds: float
    search: Any = None

    @property
    def certified(self) -> bool:
        """True exactly when the certificate's status is ``CERTIFIED``."""
        return self.status is Status.CERTIFIED


def _failed(order, message, t0, search) -> TolerableBoundResult:
    nan = float("nan")
    return TolerableBoundResult(Status.FAILED, message, order, None, nan, nan, 0.0, None,
                                time.perf_counter() - t0, search)


def maximize_tolerable_bound(plant: UncertainPlant, order: int = 1, *, symmetric: bool = True, starts: int = 1,
                             seed: int = 0, initial=None, p_max: float = 1000.0, ladder=(10.0, 100.0),
                             r_cap: float = 100.0, max_rounds: int = 8, init_scale: float = 2.0,
                             static_starts: int = 4, static_maxfev: int = 500, k_max: float = 1e4,
                             floor=(), executor=None) -> TolerableBoundResult:
    """Maximize the tolerable uncertainty ``|r| < R`` over controllers of order ``order`` (certified).

    Parameters
    ----------
    plant : UncertainPlant
    order : int
        0: static gain ``u = K x``; ``>= 1``: ``z' = Ac z + Bc x, u = Cc z + Dc x``.
    symmetric : bool
        Maximize ``R`` with ``|r| < R`` (True) or the interval length ``R- + R+``.
    starts : int
        Seeded random dynamic starts (besides ``initial``).
    seed : int
        Seed of every random start.
    initial : sequence of controllers, optional
        Extra dynamic starts (a published controller, a lower-order design, a
        static gain).  Default: the best static gain (found first).
    floor : sequence of controllers, optional
        Designs the result may not fall below (order ``>= 1``: each one's
        exact embedding is a candidate, e.g. the quadratic LMI gain); the
        ``initial`` controllers are such candidates too.
    p_max, ladder, r_cap, max_rounds, init_scale
        Dynamic search: entry bound, continuation bounds, largest half-width
        sought, cutting-point rounds, spread of random starts
        (:func:`~synth.design.uncertain.dynamic.design_dynamic`).
    static_starts, static_maxfev, k_max
        Static search: starts, evaluations per local method, gain bound
        (:func:`~synth.design.uncertain.static.best_static_bound`).
    executor : object with ``.map``, optional
        Runs the starts; results do not depend on it.

    Returns
    -------
    TolerableBoundResult

    Raises
    ------
    InvalidValueError
        ``plant`` is not an :class:`~synth.UncertainPlant`, or a bad order or option.

    Examples
    --------
    ``x' = x + (1 + r) u``: a static gain ``k -> -inf`` tolerates ``|r| < 1`` (the supremum):

    >>> from synth import UncertainPlant
    >>> res = maximize_tolerable_bound(UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]]), 0,
    ...                                static_starts=2, static_maxfev=300, k_max=1e3)
    >>> res.status.value, 0.99 < res.symmetric_bound <= 1.0, res.certificate.kind
    ('certified', True, 'uncertain-interval')
    """
    if not isinstance(plant, UncertainPlant):
        raise InvalidValueError(f"plant must be a synth.UncertainPlant; got {type(plant).__name__}")
    if not isinstance(order, int) or isinstance(order, bool) or order < 0:
        raise InvalidValueError(f"order must be an integer >= 0; got {order!r}")
    t0 = time.perf_counter()
    static = None
    if order == 0 or initial is None:
        static = best_static_bound(plant, starts=static_starts, seed=seed, maxfev=static_maxfev, k_max=k_max,
                                   executor=executor)
    if order == 0:
        if not static.success:
            return _failed(0, static.message, t0, static)
        controller, search = StaticGain(static.K), static
    else:
        if initial is None:
            initial = [StaticGain(static.K)] if static.success else []
        search = design_dynamic(plant, order, starts=starts, seed=seed,
                                mode="symmetric" if symmetric else "asymmetric", p_max=p_max,
                                ladder=tuple(ladder), r_cap=r_cap, max_rounds=max_rounds,
                                init_scale=init_scale, initial=list(initial), floor=list(floor),
                                executor=executor)
        if not search.success:
            return _failed(order, search.message, t0, search)
        controller = search.controller
    got = certify_design(plant, controller)
    if got is None:   # the search re-verified it; a non-Hurwitz M0 here is a contradiction
        return _failed(order, "the chosen controller's nominal loop is not Hurwitz", t0, search)
    (r_min, r_max), cert = got
    return TolerableBoundResult(cert.status, cert.message, order, controller, float(r_min), float(r_max),
                                float(min(-r_min, r_max)), cert, time.perf_counter() - t0, search)
