"""Delay margin along a ray of a parametric family of delay systems.

``family(s)`` is a :class:`~synth.systems.DelaySystem` for every scalar
``s >= 0`` (e.g. every loop delay multiplied by ``s``, or the loop delays
scaled while an artificial controller delay is held fixed).  The ray margin
is the smallest ``s`` in ``[0, s_max]`` at which a characteristic root lies on
the imaginary axis -- the first loss of stability; stability may be regained
later (stability switches), which does not matter here.

Method: the spectral abscissa ``alpha(s)`` of ``family(s)`` (rightmost roots
from :func:`synth.spectrum.rightmost_roots`) is followed on an adaptive grid
(first step ``s_max / (16 min_steps)``, then at most doubling, never above
``s_max / min_steps`` nor ``step_safety |alpha| / alpha'`` when ``alpha``
increases, so a root cannot cross and come back between two grid points
unless it moves faster than the local slope predicts); the first sign change is bracketed,
narrowed by bisection and refined by Newton on ``Delta(j w; s) v = 0`` with
unknowns ``w, s, v`` (:mod:`._crossing`; ``dDelta/ds`` by central differences
of ``family``).  A root that touches the axis without crossing between grid
points can be missed: this is a tracking method, not a certificate over the
whole ray.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .._validate import as_scalar
from ..errors import InvalidValueError, NotHurwitzError
from ..spectrum import rightmost_roots
from ..systems import DelaySystem
from ._crossing import refine_crossing
from .margin import DelayMarginResult

__all__ = ["ray_delay_margin"]


def _system(family, s: float) -> DelaySystem:
    sys_ = family(s)
    if not isinstance(sys_, DelaySystem):
        raise InvalidValueError(f"family(s) must return a synth.DelaySystem; got {type(sys_).__name__} at s={s!r}")
    return sys_


def _rightmost(family, s: float, count: int) -> tuple[complex, bool]:
    """Rightmost root of ``family(s)`` and whether it (the first listed root) Newton-converged."""
    r = rightmost_roots(_system(family, s), count=count, certify=False)
    if not r.roots.size:
        return complex(-np.inf), False
    return complex(r.roots[0]), bool(r.root_converged[0])


def _delta_of(family, fd_step: float):
    """``(Delta, dDelta/dlam, dDelta/ds)`` of ``family`` (``d/ds`` by central differences)."""
    def delta(l, s):
        sys_ = _system(family, s)
        d = fd_step * max(1.0, abs(s))
        lo = max(s - d, 0.0)
        dDs = (_system(family, s + d).char_matrix(l) - _system(family, lo).char_matrix(l)) / (s + d - lo)
        return sys_.char_matrix(l), sys_.char_matrix_derivative(l), dDs

    return delta


def _scale(sys_: DelaySystem) -> float:
    return 1.0 + float(np.linalg.norm(sys_.A0, 2)) + sum(float(np.linalg.norm(M, 2)) for M in sys_.matrices)


def _narrow(family, lo: float, hi: float, lam_hi: complex, count: int, steps: int, s_tol: float = 0.0):
    """Halve ``[lo, hi]`` on the sign of the rightmost real part (``steps`` at most, or until ``s_tol``).

    Returns ``(lo, hi, lam_hi, converged)``; ``converged``: every rightmost root evaluated converged.
    """
    conv_all = True
    for _ in range(steps):
        if hi - lo <= s_tol * max(1.0, hi):
            break
        mid = 0.5 * (lo + hi)
        lm, conv = _rightmost(family, mid, count)
        conv_all &= conv
        if lm.real >= 0:
            hi, lam_hi = mid, lm
        else:
            lo = mid
    return lo, hi, lam_hi, conv_all


def _bisect(family, lo: float, hi: float, lam_hi: complex, count: int, s_tol: float, res_tol: float):
    """Bisection on the sign of the rightmost real part; ``(s, omega, ok, note)`` with ``ok`` checked.

    ``ok`` requires: every evaluation converged, the bracket reached ``s_tol``,
    and the rightmost root at the end is a root on the axis to ``res_tol``
    (``sigma_min(Delta(j omega; s)) / scale``).
    """
    lo, hi, lam_hi, conv_all = _narrow(family, lo, hi, lam_hi, count, 200, s_tol)
    sys_ = _system(family, hi)
    omega = abs(lam_hi.imag)
    res = float(np.linalg.svd(sys_.char_matrix(1j * omega), compute_uv=False)[-1]) / (_scale(sys_) + omega)
    checks = {"converged": conv_all, "bracket": hi - lo <= s_tol * max(1.0, hi), "axis_residual": res <= res_tol}
    failed = [k for k, v in checks.items() if not v]
    note = "" if not failed else f"; bisection check failed: {', '.join(failed)} (axis residual {res:.2e})"
    return hi, omega, not failed, note


def ray_delay_margin(
    family: Callable[[float], DelaySystem],
    *,
    s_max: float,
    min_steps: int = 64,
    step_safety: float = 0.5,
    count: int = 4,
    s_tol: float = 1e-12,
    fd_step: float = 1e-7,
    res_tol: float = 1e-8,
) -> DelayMarginResult:
    """Smallest ``s`` in ``[0, s_max]`` at which ``family(s)`` has a root on the imaginary axis.

    Solves ``det Delta(j w; s) = 0``, ``Delta(lam; s) = lam I - A0(s) -
    sum_k A_k(s) e^{-lam tau_k(s)}``, for the first ``s`` reached from 0.

    Parameters
    ----------
    family : callable
        ``family(s) -> DelaySystem`` for ``s >= 0``; ``family(0)`` must be stable.
    s_max : float
        End of the ray (positive, finite).
    min_steps : int
        The grid step never exceeds ``s_max / min_steps``.
    step_safety : float
        Step bound ``step_safety |alpha(s)| / |alpha'(s)|`` (``alpha'`` from the
        last two grid points).
    count : int
        Rightmost roots computed at each grid point.
    s_tol : float
        Bisection / Newton tolerance on ``s`` (relative to ``max(1, s)``).
    fd_step : float
        Relative step of the central difference for ``dDelta/ds``.
    res_tol : float
        Newton solution accepted when ``sigma_min(Delta) / scale <= res_tol``.

    Returns
    -------
    DelayMarginResult
        ``method="ray"``; ``tau`` and ``scale`` hold the margin in the ray
        parameter ``s`` (not a delay: the delays at the margin are
        ``delays``); ``tau = inf`` with message "stable up to s_max" when no
        crossing was found.  ``success`` is derived from what ran: the
        rightmost root Newton-converged at every grid point, and the crossing was
        either Newton-refined (converged, residual ``<= res_tol``) or bisected
        to ``s_tol`` with an axis residual ``<= res_tol`` at the end.

    Raises
    ------
    InvalidValueError
        Bad ``s_max`` or options, or ``family`` not returning a DelaySystem.
    NotHurwitzError
        ``family(0)`` is not stable.

    Examples
    --------
    ``x' = 2 x - 2.1 x(t - s)`` (thesis Example 3.1 along the ray ``tau = s``):

    >>> fam = lambda s: DelaySystem([[2.0]], [([[-2.1]], s)])
    >>> r = ray_delay_margin(fam, s_max=2.0)
    >>> round(r.tau, 4), r.method
    (0.4839, 'ray')
    >>> ray_delay_margin(fam, s_max=0.3).message
    'stable up to s_max = 0.3'
    """
    s_max = as_scalar("s_max", s_max, positive=True)
    for name, val in (("step_safety", step_safety), ("s_tol", s_tol), ("fd_step", fd_step), ("res_tol", res_tol)):
        as_scalar(name, val, positive=True)
    if int(min_steps) != min_steps or min_steps < 2:
        raise InvalidValueError(f"min_steps must be an integer >= 2; got {min_steps!r}")
    if int(count) != count or count < 1:
        raise InvalidValueError(f"count must be a positive integer; got {count!r}")
    if not callable(family):
        raise InvalidValueError("family must be a callable s -> DelaySystem")

    lam0, conv0 = _rightmost(family, 0.0, count)
    if lam0.real >= 0:
        raise NotHurwitzError(f"family(0) must be stable; its spectral abscissa is {lam0.real:.6g} >= 0")
    unconverged = [] if conv0 else [0.0]

    h_max = s_max / min_steps
    h_min = h_max * 1e-4
    h = h_max / 16.0  # first step small; then at most doubling
    s_prev, a_prev, slope = 0.0, lam0.real, None
    bracket = None
    while s_prev < s_max:
        if slope is not None:
            h = min(h_max, 2.0 * h)
            if slope > 0:
                h = max(h_min, min(h, step_safety * abs(a_prev) / slope))
        s = min(s_max, s_prev + h)
        lam, conv = _rightmost(family, s, count)
        if not conv:
            unconverged.append(s)
        if lam.real >= 0:
            bracket = (s_prev, s)
            break
        slope = (lam.real - a_prev) / (s - s_prev)
        s_prev, a_prev = s, lam.real
    grid_note = "" if not unconverged else (
        f"; rightmost roots did not converge at {len(unconverged)} grid point(s) (first s = {unconverged[0]:.6g})")
    if bracket is None:
        return DelayMarginResult(np.inf, np.nan, "ray", (), not unconverged,
                                 f"stable up to s_max = {s_max:.6g}" + grid_note, scale=np.inf)

    lo, hi = bracket
    lam_hi, conv_hi = _rightmost(family, hi, count)
    lo, hi, lam_hi, conv_mid = _narrow(family, lo, hi, lam_hi, count, 8)  # narrow the bracket before Newton
    conv_all = conv_hi and conv_mid
    omega = abs(lam_hi.imag)
    newton = False
    if omega > 0:
        cp = refine_crossing(_delta_of(family, fd_step), omega, 0.5 * (lo + hi),
                             scale=_scale(_system(family, hi)), tol=s_tol)
        width = hi - lo
        if cp.converged and cp.residual <= res_tol and lo - width <= cp.p <= hi + width and cp.omega > 0:
            newton, s_star, omega = True, cp.p, cp.omega
    if newton:
        ok = conv_all and not unconverged
        msg = f"first crossing at s = {s_star:.10g} (Newton), omega = {omega:.10g}"
        if not conv_all:
            msg += "; rightmost roots did not converge while narrowing the bracket"
    else:  # a real root crossing, or Newton failed: bisection, whose result is checked
        s_star, omega, ok_b, note = _bisect(family, lo, hi, lam_hi, count, s_tol, res_tol)
        ok = ok_b and conv_all and not unconverged
        msg = f"first crossing at s = {s_star:.10g} (bisection), omega = {omega:.10g}" + note
    msg += grid_note
    return DelayMarginResult(float(s_star), float(omega), "ray", ((float(s_star), float(omega)),), bool(ok), msg,
                             scale=float(s_star), delays=tuple(_system(family, float(s_star)).delays))
