"""Maximal tolerable delay: the largest delay at which a controller *structure* stabilizes.

Notion (i) of ``METHODS.md`` -- *stabilizable at a known delay within a given
controller structure* (the thesis's §3.5.1.3 notion).  For a ray of delays
``(tau_a, tau_s, tau_c)(t) = base + t * direction`` (:class:`~.loops.DelayRay`)
define ``f(t) = min_p alpha(p; t)``, the smallest spectral abscissa over the
controller parameters ``p``.  The maximal tolerable delay is
``t* = sup {t : f(t) < 0}``.  :func:`max_known_delay` grows ``t`` until
the minimization fails, then shrinks the bracket by safeguarded regula falsi /
bisection with warm starts (:mod:`.bracket`).  Inside the search a point counts
as stable by the fast :func:`~.loops.search_abscissa`; the returned design is
then certified (:func:`~.loops.certify_design`), and ``success`` requires the
certificate.  ``t_fail`` is where the search failed -- evidence, not proof, that
``t_fail`` is not stabilizable (a local minimizer can miss a better basin).

This is not the delay margin (notion ii, :mod:`.margins`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ...controllers import ArtificialDelayController
from ...errors import InvalidValueError
from ...systems import DelayedFeedbackPlant
from ...verify.certificate import Certificate
from .loops import DelayRay
from .methods import DEFAULT_METHOD, MINIMIZE, StabilizationResult, stabilize

__all__ = ["MaxDelayStatus", "MaxDelayResult", "SearchSettings", "minimize_abscissa", "max_known_delay",
           "max_tolerable_delay", "GAIN_BOUND"]

#: Default box ``|p_j| <= GAIN_BOUND`` on the controller parameters of a search
#: (the dynamic structure's supremum is approached only as ``a_c -> -inf``).
GAIN_BOUND = 1e5


def minimize_abscissa(plant: DelayedFeedbackPlant, controller0: Any, delays, *, method: str = DEFAULT_METHOD,
                      seed: int = 0, options: Any = None, max_gain: float | None = GAIN_BOUND,
                      free: Any = None) -> StabilizationResult:
    """Minimize the certified spectral abscissa over the controller parameters at fixed delays.

    :func:`~.methods.stabilize` with ``target="minimize"`` on the loop at
    ``delays = (tau_a, tau_s, tau_c)``.

    Examples
    --------
    >>> from synth import StaticGain
    >>> r = minimize_abscissa(DelayedFeedbackPlant.scalar(2.0, 1.0), StaticGain([[-2.0]]), (0.2, 0.2, 0.0))
    >>> r.certified, bool(r.abscissa < 0)
    (True, True)
    """
    ta, ts, tc = delays
    c0 = controller0.with_tau_c(tc) if isinstance(controller0, ArtificialDelayController) else controller0
    return stabilize(plant.with_delays(tau_a=ta, tau_s=ts), c0, method=method, target=MINIMIZE, options=options,
                     max_gain=max_gain, free=free, seed=seed)


class MaxDelayStatus(enum.Enum):
    """Outcome of :func:`max_known_delay`; the value is a message with the fix."""

    converged = "bracket narrower than tol; t is the largest delay found stabilizable, certified"
    not_certified = "bracket closed, but the certificate of the design at t could not be completed (see certificate)"
    no_stable_start = "no stabilizing controller found even at t_min; try another controller0 or method"
    not_bracketed = "still stabilizable at t_upper; raise t_upper"
    max_steps = "too many steps before the bracket closed; raise max_steps"


@dataclass(frozen=True)
class SearchSettings:
    """Settings of :func:`max_known_delay` (validated once).

    Attributes
    ----------
    t_start, t_min, t_upper, tol, grow, max_steps : search geometry (see :func:`max_known_delay`).
    method, options, seed, max_gain : passed to the back-end.
    certify_tol : float
        A point counts as stable when its abscissa is ``< -certify_tol``; the
        final certificate uses ``decay = certify_tol``.
    early_stop : float
        Each solve stops once the abscissa is below ``-early_stop``.
    scan_up, secant, windows_scan, scan_step : see :func:`max_known_delay`.
    """

    t_start: float
    t_min: float = 0.0
    t_upper: float = 10.0
    tol: float = 1e-4
    grow: float = 1.2
    method: str = DEFAULT_METHOD
    seed: int = 0
    certify_tol: float = 0.0
    max_steps: int = 120
    early_stop: float = 0.05
    scan_up: bool = True
    secant: bool = True
    windows_scan: bool = False
    scan_step: float | None = None
    options: Any = None
    max_gain: float | None = GAIN_BOUND

    def __post_init__(self) -> None:
        for name in ("tol", "t_upper", "t_start"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val > 0):
                raise InvalidValueError(f"{name} must be a positive finite number; got {val!r}")
        if not (np.isfinite(self.t_min) and 0 <= self.t_min < self.t_start <= self.t_upper):
            raise InvalidValueError(f"need 0 <= t_min < t_start <= t_upper; got t_min={self.t_min}, "
                                    f"t_start={self.t_start}, t_upper={self.t_upper}")
        if not (np.isfinite(self.grow) and self.grow > 1):
            raise InvalidValueError(f"grow must be > 1; got {self.grow!r}")
        if self.scan_step is not None and not (np.isfinite(self.scan_step) and self.scan_step > 0):
            raise InvalidValueError(f"scan_step must be a positive number or None; got {self.scan_step!r}")
        if not (np.isfinite(self.certify_tol) and self.certify_tol >= 0):
            raise InvalidValueError(f"certify_tol must be >= 0; got {self.certify_tol!r}")


@dataclass(frozen=True)
class MaxDelayResult:
    """Result of :func:`max_known_delay`.

    Attributes
    ----------
    status : MaxDelayStatus
    t : float
        Largest ray parameter at which a stabilizing controller was found (NaN if none).
    delays : tuple
        ``(tau_a, tau_s, tau_c)`` at ``t``.
    controller : controller at ``delays`` (``tau_c`` set), or None.
    abscissa : float
        Spectral abscissa at ``t`` (the certificate's value).
    certificate : Certificate or None
        :func:`~.loops.certify_design` of the design at ``t`` (``decay = certify_tol``).
    t_fail : float
        Smallest ``t`` above ``t`` at which the search failed (``inf`` if none).
    abscissa_fail : float
        Best abscissa the minimizer reached at ``t_fail``.
    tol : float
    evaluations : list of dict
        ``{"t", "abscissa", "stable", "iterations"}`` per tried ``t`` (fast, uncertified check).
    iterations : int
    seconds : float
    method : str
    ray : DelayRay
    windows : tuple of (t_first, t_lo, t_hi)
        Stabilizable windows found; more than one means the stabilizable set is
        not an interval (``t`` is then the upper end of the last window).
    max_gain : float or None
        The gain box of the search.
    """

    status: MaxDelayStatus
    t: float
    delays: tuple
    controller: Any
    abscissa: float
    certificate: Certificate | None
    t_fail: float
    abscissa_fail: float
    tol: float
    evaluations: list = field(default_factory=list)
    iterations: int = 0
    seconds: float = 0.0
    method: str = DEFAULT_METHOD
    ray: DelayRay | None = None
    windows: tuple = ()
    max_gain: float | None = GAIN_BOUND

    @property
    def success(self) -> bool:
        """Bracket closed and the design at ``t`` certified."""
        return self.status is MaxDelayStatus.converged

    @property
    def message(self) -> str:
        extra = f"; certificate: {self.certificate.message}" if self.certificate is not None else ""
        return self.status.value + extra


def max_known_delay(plant: DelayedFeedbackPlant, controller0: Any, ray: DelayRay, *, t_start: float,
                        progress: Callable[[dict], None] | None = None, **settings) -> MaxDelayResult:
    """Largest ``t`` on ``ray`` at which ``controller0``'s structure can be stabilized.

    Solves ``t* = sup {t : min_p alpha(p; ray(t)) < 0}`` by growth then
    bisection with warm starts; see the module docstring.

    Parameters
    ----------
    plant : DelayedFeedbackPlant
        Its own delays are ignored (the ray sets them).
    controller0 : StaticGain, DynamicController or ArtificialDelayController
        Structure and first guess.
    ray : DelayRay
    t_start : float
        First delay tried (> t_min).
    progress : callable, optional
        Called with each evaluation dict.
    **settings
        Fields of :class:`SearchSettings`: ``t_min`` (0), ``t_upper`` (10),
        ``tol`` (1e-4, final bracket width), ``grow`` (1.2), ``method``,
        ``seed``, ``options``, ``max_gain`` (:data:`GAIN_BOUND`),
        ``certify_tol`` (0), ``max_steps`` (120), ``early_stop`` (0.05),
        ``scan_up`` (True: if nothing below ``t_start`` is stable, scan upwards),
        ``secant`` (True), ``windows_scan`` (False: after the first window
        closes, scan for further windows), ``scan_step`` (None: geometric scans).

    Returns
    -------
    MaxDelayResult

    Raises
    ------
    InvalidValueError
        Invalid settings or ``ray`` not a DelayRay.

    Examples
    --------
    Static gain, ``x' = 2x + u(t - tau)``: the supremum is ``1/a = 0.5``.

    >>> from synth import StaticGain
    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0)
    >>> r = max_known_delay(p, StaticGain([[-2.0]]), DelayRay(direction=(1, 0, 0)),
    ...                         t_start=0.45, tol=1e-2)
    >>> r.success, r.certificate.status.value, bool(0.49 <= r.t < 0.5), bool(r.abscissa < 0)
    (True, 'certified', True, True)
    """
    from .bracket import BracketSearch

    if not isinstance(ray, DelayRay):
        raise InvalidValueError(f"ray must be a DelayRay; got {type(ray).__name__}")
    s = SearchSettings(t_start=t_start, **settings)
    return BracketSearch(plant, controller0, ray, s, progress).run()


#: former name of :func:`max_known_delay` (the public ``synth.max_known_delay``), kept for callers inside synth
max_tolerable_delay = max_known_delay
