"""Maximal tolerable delay: the largest delay at which a controller *structure* stabilizes.

Notion (i) of ``METHODS.md`` -- *stabilizable at a known delay within a given
controller structure* (the thesis's §3.5.1.3 notion).  For a ray of delays

    (tau_a, tau_s, tau_c)(t) = base + t * direction,    t >= 0,

define ``f(t) = min_p alpha(p; t)``, the smallest spectral abscissa of the
closed loop over the controller parameters ``p``.  The maximal tolerable
delay is ``t* = sup {t : f(t) < 0}``.  It is found by growing ``t`` until the
minimization fails, then shrinking the bracket by safeguarded regula falsi /
bisection with warm starts (each solve starts from the controller certified at
the largest stable ``t`` so far) until it is narrower than ``tol``.  The
stabilizable set need not be an interval: ``windows_scan`` looks for further
windows above the first failure.  The returned ``t`` is the largest *certified* delay
(a fresh collocation at two degrees gives ``alpha < -certify_tol``); the upper
end ``t_fail`` is where the search failed -- evidence, not proof, that
``t_fail`` is not stabilizable (a local minimizer can miss a better basin).

This is not the delay margin (notion ii, :mod:`.margins`): there the
controller is fixed and the delay varies.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.optimize import minimize

from ...controllers import ArtificialDelayController, DynamicController, StaticGain, delay_closed_loop
from ...errors import InvalidValueError
from ...spectrum import rightmost_roots
from ...spectrum.collocation import generator_matrix
from ...systems import DelayedFeedbackPlant, DelaySystem

__all__ = [
    "DelayRay",
    "MaxDelayStatus",
    "MaxDelayResult",
    "closed_loop_at",
    "verified_abscissa",
    "minimize_abscissa",
    "free_parameters",
    "surface_seeds",
    "max_tolerable_delay",
    "METHODS",
]

#: Back-ends accepted by :func:`minimize_abscissa`; all but ``"nelder-mead"``
#: are delegated to ``synth.design.delay.methods.stabilize``.
METHODS = ("nelder-mead", "casadi", "bfgs", "cpp")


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


def verified_abscissa(system: DelaySystem, *, degrees: tuple[int, ...] = (20, 40)) -> float:
    """Spectral abscissa by fresh collocation, the largest over ``degrees``.

    Taking the maximum over two discretisations guards against a root that
    one degree misses; it is the verifier's number, never the optimizer's.
    ``inf`` if the root computation fails (so nothing is certified by accident).

    Examples
    --------
    >>> s = DelaySystem([[2.0]], [([[-2.1]], 0.4)])
    >>> round(verified_abscissa(s), 4)  # Lambert W: 2 + Re W0(-0.84 exp(-0.8)) / 0.4
    -0.4572
    """
    try:
        return max(float(rightmost_roots(system, count=2, degree=N).abscissa) for N in degrees)
    except (ValueError, MemoryError, np.linalg.LinAlgError, FloatingPointError):
        return np.inf  # the verifier could not compute: never certified


def free_parameters(controller) -> np.ndarray:
    """Indices of the design parameters searched by default.

    All of them, except for a :class:`~synth.DynamicController`, where the
    thesis's structure (eq. 3.6) fixes ``Cc`` and ``Dc``: only ``Ac, Bc`` move.

    Examples
    --------
    >>> from synth import DynamicController
    >>> free_parameters(DynamicController([[-1.0]], [[-2.0]], [[1.0]], [[0.0]])).tolist()
    [0, 1]
    """
    if isinstance(controller, DynamicController):
        return np.arange(controller.Ac.size + controller.Bc.size)
    return np.arange(controller.parameters.size)


class _Objective:
    """Spectral abscissa of the closed loop as a function of the free parameters."""

    def __init__(self, plant, controller, delays, degree, gain_bound=np.inf):
        self.plant, self.controller, self.delays, self.degree = plant, controller, delays, degree
        self.gain_bound = gain_bound
        self.free = free_parameters(controller)
        self.nfev = 0

    def full(self, q) -> np.ndarray:
        p = self.controller.parameters.copy()
        p[self.free] = q
        return p

    def __call__(self, p) -> float:
        # the optimizer's cheap estimate: eigenvalues of the collocated generator
        # (no Newton refinement); every accepted point is re-verified separately
        self.nfev += 1
        if np.max(np.abs(p)) > self.gain_bound:
            return 1e6
        try:
            c = self.controller.with_parameters(self.full(p))
            M = generator_matrix(closed_loop_at(self.plant, c, self.delays), self.degree)
            val = np.max(np.linalg.eigvals(M).real)
        except (ValueError, np.linalg.LinAlgError):
            return 1e6
        return float(val) if np.isfinite(val) else 1e6


def surface_seeds(plant: DelayedFeedbackPlant, controller, *, scales=(1, 3, 10, 30),
                  offset: float = 1e-3) -> list[np.ndarray]:
    """Starting points just inside the surface ``det(A0 + sum_k A_k) = 0``.

    At ``lam = 0`` the characteristic matrix is ``-(A0 + sum_k A_k)`` for every
    delay; for the scalar loops of chapter 3 (``a``, ``b``; ``a_c``, ``b_c``)
    that determinant is ``a a_c - b b_c`` and the best designs sit just on its
    stable side (``METHODS.md``).  Seeds: ``a_c = -s``, ``b_c = (a a_c / b)(1 - offset)``.
    Empty unless plant and controller are scalar with an ``(a_c, b_c)`` pair.

    Examples
    --------
    >>> from synth import ArtificialDelayController
    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0)
    >>> surface_seeds(p, ArtificialDelayController.scalar(-1, -1), scales=(1,))[0].round(3).tolist()
    [-1.0, -1.998]
    """
    if plant.n != 1 or plant.m != 1 or not isinstance(controller, (ArtificialDelayController, DynamicController)):
        return []
    if controller.Ac.shape != (1, 1):
        return []
    a, b = float(plant.A[0, 0]), float(plant.B[0, 0])
    return [np.array([-s, a * (-s) / b * (1.0 - offset)]) for s in scales]


class _Stop(Exception):
    def __init__(self, p, f):
        self.p, self.f = p, f


def _nm(obj, start, *, xatol, fatol, maxiter, stop):
    """One Nelder-Mead run; stops early once the objective is below ``-stop``."""
    def f(q):
        v = obj(q)
        if v < -stop:
            raise _Stop(np.array(q, dtype=float), v)
        return v

    try:
        r = minimize(f, start, method="Nelder-Mead",
                     options={"xatol": xatol, "fatol": fatol, "maxiter": maxiter,
                              "adaptive": np.size(start) > 2})
    except _Stop as s:
        return s.p, float(s.f)
    return np.asarray(r.x), float(r.fun)


def _nelder_mead(obj: _Objective, p0, *, restarts: int, seed: int, xatol: float, fatol: float,
                 maxiter: int, seeds=(), early_stop: float = np.inf, polish_below: float = 0.05):
    rng = np.random.default_rng(seed)
    p0 = np.asarray(p0, dtype=float)
    opts = {"xatol": xatol, "fatol": fatol, "stop": early_stop}
    best_p, best_f = _nm(obj, p0, maxiter=maxiter, **opts)
    history = [best_f]
    if best_f >= 0:
        # warm start failed: short runs from the surface seeds and random starts
        starts = [np.asarray(s, dtype=float) for s in seeds]
        starts += [p0 * (1.0 + 0.5 * rng.standard_normal(p0.size)) + 0.5 * rng.standard_normal(p0.size)
                   for _ in range(restarts)]
        for s in starts:
            p, f = _nm(obj, s, maxiter=max(60, maxiter // 4), **opts)
            history.append(f)
            if f < best_f:
                best_p, best_f = p, f
            if best_f < 0:
                break
    if -early_stop < best_f < polish_below:
        p, f = _nm(obj, best_p, maxiter=maxiter, **opts)  # polish: NM stalls on the nonsmooth abscissa
        if f < best_f:
            best_p, best_f = p, f
        history.append(best_f)
    return best_p, best_f, history


def minimize_abscissa(plant: DelayedFeedbackPlant, controller0: Any, delays, *, method: str = "nelder-mead",
                      seed: int = 0, restarts: int = 1, xatol: float = 1e-9, fatol: float = 1e-11,
                      maxiter: int = 400, degree: int = 12, use_seeds: bool = True, early_stop: float = np.inf,
                      gain_bound: float = 1e5,
                      options: dict | None = None):
    """Minimize the spectral abscissa over the controller parameters at fixed delays.

    ``min_p alpha(p)``, ``alpha`` the largest real part of the roots of
    ``det(lam I - A0(p) - sum_k A_k(p) exp(-lam tau_k)) = 0``.

    Parameters
    ----------
    plant, controller0 : the loop and the starting controller.
    delays : (tau_a, tau_s, tau_c)
    method : {"nelder-mead", "casadi", "bfgs", "cpp"}
        ``"nelder-mead"``: scipy multistart on the collocation abscissa
        (restarts only if the warm start fails); others call
        ``synth.design.delay.methods.stabilize(..., mode="minimize")``.
    seed : int
        Seed of the restart perturbations.
    restarts : int
        Extra random starts (Nelder-Mead only).
    xatol, fatol, maxiter : Nelder-Mead tolerances.
    degree : int
        Collocation degree of the Nelder-Mead objective (eigenvalues of the
        collocated generator, unrefined).
    use_seeds : bool
        Nelder-Mead: when the warm start fails, also start from
        :func:`surface_seeds` before the random restarts.
    gain_bound : float
        Nelder-Mead: parameters are confined to ``|p_j| <= gain_bound`` (the
        dynamic structure's supremum is approached only as ``a_c -> -inf``).
    early_stop : float
        Nelder-Mead: stop as soon as the abscissa is below ``-early_stop``
        (a search for the stability boundary needs only the sign far from it).
    options : dict, optional
        Passed to ``stabilize`` for the other methods.

    Returns
    -------
    controller, abscissa (optimizer's value), iterations (function evaluations
    or solver iterations), history (list of float)

    Examples
    --------
    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0)
    >>> c, alpha, _, _ = minimize_abscissa(p, StaticGain([[-2.0]]), (0.2, 0.2, 0.0))
    >>> bool(alpha < 0)
    True
    """
    if method not in METHODS:
        raise InvalidValueError(f"method must be one of {METHODS}; got {method!r}")
    if method == "nelder-mead":
        obj = _Objective(plant, controller0, delays, degree, gain_bound)
        seeds = surface_seeds(plant, controller0) if use_seeds else []
        p, f, hist = _nelder_mead(obj, controller0.parameters[obj.free], restarts=restarts, seed=seed,
                                  xatol=xatol, fatol=fatol, maxiter=maxiter, seeds=seeds,
                                  early_stop=early_stop)
        return controller0.with_parameters(obj.full(p)), f, obj.nfev, hist
    from .methods import stabilize  # colleague's back-ends

    ta, ts, tc = delays
    c0 = controller0.with_tau_c(tc) if isinstance(controller0, ArtificialDelayController) else controller0
    free = None
    if isinstance(c0, DynamicController):
        mask = np.zeros(c0.parameters.size, dtype=bool)
        mask[free_parameters(c0)] = True
        free = tuple(bool(x) for x in mask)
    r = stabilize(plant.with_delays(tau_a=ta, tau_s=ts), c0, method=method, mode="minimize",
                  options=options, free=free, seed=seed)
    hist = [float(x) for x in getattr(r.history, "abscissa", [])]
    return r.controller, float(r.abscissa), int(r.iterations), hist


class MaxDelayStatus(enum.Enum):
    """Outcome of :func:`max_tolerable_delay`; the value is a message with the fix."""

    converged = "bracket narrower than tol; t is the largest certified delay"
    no_stable_start = "no certified stabilizing controller even at t_min; try another controller0 or method"
    not_bracketed = "still stabilizable at t_upper; raise t_upper"
    max_steps = "too many steps before the bracket closed; raise max_steps"


@dataclass(frozen=True)
class MaxDelayResult:
    """Result of :func:`max_tolerable_delay`.

    Attributes
    ----------
    success : bool
    status : MaxDelayStatus
    message : str
    t : float
        Largest ray parameter with a certified stabilizing controller.
    delays : tuple
        ``(tau_a, tau_s, tau_c)`` at ``t``.
    controller : controller certified at ``delays`` (``tau_c`` set).
    abscissa : float
        Verified spectral abscissa at ``t`` (< 0).
    t_fail : float
        Smallest ``t`` at which the search failed (``inf`` if none).
    abscissa_fail : float
        Best abscissa the minimizer reached at ``t_fail``.
    tol : float
    evaluations : list of dict
        ``{"t", "abscissa", "certified", "iterations"}`` per tried ``t``.
    iterations : int
        Total inner iterations / function evaluations.
    seconds : float
    method : str
    ray : DelayRay
    windows : tuple of (t_first, t_lo, t_hi)
        Stabilizable windows found: first certified ``t``, largest certified,
        failure above it.  More than one means the stabilizable set is not
        an interval; ``t`` is then the upper end of the last window.
    """

    success: bool
    status: MaxDelayStatus
    message: str
    t: float
    delays: tuple
    controller: Any
    abscissa: float
    t_fail: float
    abscissa_fail: float
    tol: float
    evaluations: list = field(default_factory=list)
    iterations: int = 0
    seconds: float = 0.0
    method: str = "nelder-mead"
    ray: DelayRay | None = None
    windows: tuple = ()


def max_tolerable_delay(plant: DelayedFeedbackPlant, controller0: Any, ray: DelayRay, *,
                        t_start: float, t_min: float = 0.0, t_upper: float = 10.0, tol: float = 1e-4,
                        grow: float = 1.2, method: str = "nelder-mead", seed: int = 0,
                        certify_tol: float = 0.0, max_steps: int = 120, early_stop: float = 0.05,
                        scan_up: bool = True, secant: bool = True, windows_scan: bool = False,
                        scan_step: float | None = None,
                        options: dict | None = None,
                        progress: Callable[[dict], None] | None = None) -> MaxDelayResult:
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
    t_min : float
        Smallest delay considered; the search fails if nothing below ``t_start`` down
        to ``t_min`` is certified.
    t_upper : float
        Largest delay considered.
    tol : float
        Width of the final bracket ``t_fail - t``.
    grow : float
        Growth factor of the first phase (> 1).
    method, seed, options : passed to :func:`minimize_abscissa`.
    certify_tol : float
        A point is certified when the verified abscissa is ``< -certify_tol``.
    max_steps : int
    scan_up : bool
        If nothing between ``t_min`` and ``t_start`` is certified, try
        ``t_start * grow**k`` up to ``t_upper`` (the stabilizable set need not
        reach down to ``t_min``; the search then finds the upper end of the
        first window it meets).
    windows_scan : bool
        After the first window closes, try ``t_fail * grow**k`` (or
        ``t_fail + k scan_step``) up to ``t_upper`` for further stabilizable windows.
    scan_step : float, optional
        Linear step of the upward scans (default: geometric with ``grow``).
    secant : bool
        Use the safeguarded secant step in the last phase (``False``: plain bisection).
    early_stop : float
        Nelder-Mead only: a solve stops once the abscissa is below ``-early_stop``.
    progress : callable, optional
        Called with each evaluation dict.

    Returns
    -------
    MaxDelayResult

    Raises
    ------
    InvalidValueError
        Non-positive ``tol``, ``grow <= 1``, or ``t_start`` outside ``(t_min, t_upper]``.

    Examples
    --------
    Static gain, ``x' = 2x + u(t - tau)``: the supremum is ``1/a = 0.5``.

    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0)
    >>> r = max_tolerable_delay(p, StaticGain([[-2.0]]), DelayRay(direction=(1, 0, 0)),
    ...                         t_start=0.45, tol=1e-2)
    >>> r.success, bool(0.49 <= r.t < 0.5), bool(r.abscissa < 0)
    (True, True, True)
    """
    for name, val in (("tol", tol), ("t_upper", t_upper), ("t_start", t_start)):
        if not (np.isfinite(val) and val > 0):
            raise InvalidValueError(f"{name} must be a positive finite number; got {val!r}")
    if not (np.isfinite(t_min) and 0 <= t_min < t_start <= t_upper):
        raise InvalidValueError(f"need 0 <= t_min < t_start <= t_upper; got t_min={t_min}, "
                                f"t_start={t_start}, t_upper={t_upper}")
    if not (np.isfinite(grow) and grow > 1):
        raise InvalidValueError(f"grow must be > 1; got {grow!r}")
    if scan_step is not None and not (np.isfinite(scan_step) and scan_step > 0):
        raise InvalidValueError(f"scan_step must be a positive number or None; got {scan_step!r}")
    if not isinstance(ray, DelayRay):
        raise InvalidValueError(f"ray must be a DelayRay; got {type(ray).__name__}")
    t0 = time.perf_counter()
    evals: list[dict] = []
    total_it = 0
    best: dict | None = None  # certified point with the largest t
    fail = (np.inf, np.nan)
    warm = controller0

    def attempt(t: float) -> bool:
        nonlocal total_it, best, warm, fail
        delays = ray.at(t)
        extra = {"early_stop": early_stop} if method == "nelder-mead" else {}
        c, alpha_opt, it, _ = minimize_abscissa(plant, warm, delays, method=method, seed=seed + len(evals),
                                                options=options, **extra)
        total_it += it
        alpha = verified_abscissa(closed_loop_at(plant, c, delays)) if alpha_opt < 0 else alpha_opt
        ok = bool(alpha < -certify_tol)
        ev = {"t": t, "abscissa": float(alpha), "certified": ok, "iterations": it}
        evals.append(ev)
        if progress is not None:
            progress(ev)
        if ok:
            if best is None or t > best["t"]:
                best = {"t": t, "controller": c, "abscissa": float(alpha), "delays": delays}
            warm = c
        elif t < fail[0]:
            fail = (t, float(alpha))
        return ok

    def finish(status: MaxDelayStatus, windows=()) -> MaxDelayResult:
        ok = status is MaxDelayStatus.converged
        b = best or {"t": np.nan, "controller": None, "abscissa": np.nan, "delays": (np.nan,) * 3}
        c = b["controller"]
        if isinstance(c, ArtificialDelayController):
            c = c.with_tau_c(b["delays"][2])
        return MaxDelayResult(ok, status, status.value, float(b["t"]), tuple(b["delays"]), c,
                              float(b["abscissa"]), float(fail[0]), float(fail[1]), tol, evals, total_it,
                              time.perf_counter() - t0, method, ray, tuple(windows))

    # phase 1: a certified lower end -- halve towards t_min, then (if the
    # stabilizable set does not reach down to t_min) scan upwards
    candidates = [t_start]
    t = t_start
    while t - t_min >= 2 * tol:
        t = 0.5 * (t + t_min)
        candidates.append(t)
    def above(t0):
        """Scan points above ``t0``: geometric (``grow``) or linear (``scan_step``)."""
        out, t = [], (t0 + scan_step if scan_step else t0 * grow)
        while t <= t_upper:
            out.append(t)
            t = t + scan_step if scan_step else t * grow
        return out

    if scan_up:
        candidates += above(t_start)
    for t in candidates:
        if attempt(t):
            break
        if len(evals) >= max_steps:
            return finish(MaxDelayStatus.max_steps)
    else:
        return finish(MaxDelayStatus.no_stable_start)
    lo = t
    fail = (np.inf, np.nan) if fail[0] < lo else fail  # failures below lo do not bound it
    hi = fail[0] if fail[0] > lo else np.inf

    def close():
        """Phases 2-3 from the certified ``lo``; returns a status to stop with, or None."""
        nonlocal lo, hi
        # phase 2: grow until failure
        while not np.isfinite(hi):
            if lo >= t_upper:
                return MaxDelayStatus.not_bracketed
            t = min(lo * grow, t_upper) if lo > 0 else t_start
            if attempt(t):
                lo = t
            else:
                hi = t
            if len(evals) >= max_steps:
                return MaxDelayStatus.max_steps
        # phase 3: safeguarded regula falsi on f(t) (the minimized abscissa is
        # continuous in t), warm-started from the certified lower end.  The trial
        # point is the secant root, nudged by tol/3 towards the end that moved
        # least recently and kept inside the bracket; a plain bisection step is
        # taken whenever the secant is unavailable or the bracket shrank < 50 %.
        f_of = {ev["t"]: ev["abscissa"] for ev in evals}
        last = "lo"
        while hi - lo > tol:
            w = hi - lo
            f_lo, f_hi = f_of.get(lo, np.nan), f_of.get(hi, np.nan)
            mid = 0.5 * (lo + hi)
            if secant and np.isfinite(f_lo) and np.isfinite(f_hi) and f_hi > 0 > f_lo:
                est = lo + w * (-f_lo) / (f_hi - f_lo)
                est += tol / 3 if last == "lo" else -tol / 3
                mid = min(max(est, lo + tol / 4), hi - tol / 4)
            ok = attempt(mid)
            f_of[mid] = evals[-1]["abscissa"]
            if ok:
                lo, last = mid, "lo"
            else:
                hi, last = mid, "hi"
            if secant and hi - lo > 0.5 * w and hi - lo > tol:  # poor secant step: bisect once
                mid = 0.5 * (lo + hi)
                ok = attempt(mid)
                f_of[mid] = evals[-1]["abscissa"]
                lo, hi = (mid, hi) if ok else (lo, mid)
            if len(evals) >= max_steps:
                return MaxDelayStatus.max_steps
        return None

    windows = []
    while True:
        first = lo
        stop = close()
        if stop is not None:
            return finish(stop, windows)
        windows.append((first, lo, hi))
        if not windows_scan:
            break
        # look for a further stabilizable window above the failure
        found = False
        for t in above(hi):
            if len(evals) >= max_steps:
                break
            if attempt(t):
                found = True
                break
        if not found:
            break
        lo, hi, fail = t, np.inf, (np.inf, np.nan)
    return finish(MaxDelayStatus.converged, windows)
