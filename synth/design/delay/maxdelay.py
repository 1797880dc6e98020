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

from typing import Any, Callable

from ...controllers import ArtificialDelayController
from ...errors import InvalidValueError
from ...systems import DelayedFeedbackPlant
from .bracket import BracketSearch
from .loops import DelayRay
from .methods import DEFAULT_METHOD, MINIMIZE, StabilizationResult, stabilize
from .search_types import GAIN_BOUND as GAIN_BOUND
from .search_types import MaxDelayResult as MaxDelayResult
from .search_types import MaxDelayStatus as MaxDelayStatus
from .search_types import SearchSettings as SearchSettings

__all__ = ["MaxDelayStatus", "MaxDelayResult", "SearchSettings", "minimize_abscissa", "max_known_delay",
           "max_tolerable_delay", "GAIN_BOUND"]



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
        ``secant`` (True), ``free`` (None: the back-end's default free
        parameters), ``windows_scan`` (False: after the first window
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
    if not isinstance(ray, DelayRay):
        raise InvalidValueError(f"ray must be a DelayRay; got {type(ray).__name__}")
    s = SearchSettings(t_start=t_start, **settings)
    return BracketSearch(plant, controller0, ray, s, progress).run()


#: former name of :func:`max_known_delay` (the public ``synth.max_known_delay``), kept for callers inside synth
max_tolerable_delay = max_known_delay
