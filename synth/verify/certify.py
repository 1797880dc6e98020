"""Certification entry points: one per kind of object, each returning a :class:`Certificate`.

* :func:`certify_delay_loop` -- spectral abscissa and stability (with a
  required decay rate) of a delay system ``x' = A0 x + sum_k A_k x(t - tau_k)``;
* :func:`certify_interval` -- a tolerable interval ``(r_min, r_max)`` of
  ``M0 + r M1`` (chapter 2).

The proofs use root counts and eigenvalues only (:mod:`synth.spectrum`,
NumPy); nothing here calls an optimizer or trusts one's numbers.
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import as_matrix, as_scalar
from ..errors import DimensionError, InvalidValueError
from ..spectrum import rightmost_roots, unstable_root_count
from ..systems import DelaySystem
from .certificate import Certificate, Status

__all__ = ["certify_delay_loop", "certify_interval", "abscissa_tolerance"]


def abscissa_tolerance(alpha: float) -> float:
    """Half-width ``eps = 1e-6 (1 + |alpha|)`` of the interval in which an abscissa is certified."""
    return 1e-6 * (1.0 + abs(alpha))


def certify_delay_loop(
    system: DelaySystem, *, decay: float = 0.0, count: int = 6, max_points: int = 20000
) -> Certificate:
    """Certify the spectral abscissa ``alpha`` of ``system`` and its stability verdict.

    The abscissa is located by :func:`synth.rightmost_roots`; it is then
    proven to lie in ``[alpha - eps, alpha + eps]`` (:func:`abscissa_tolerance`)
    by two argument-principle counts: no root in ``Re(lam) >= alpha + eps``, at
    least one in ``Re(lam) >= alpha - eps``.  Neither count needs a root to be
    resolved, so the proof holds at multiple roots too.  The loop is
    *stable with decay* ``decay`` when ``alpha + eps < -decay`` (every root
    has ``Re(lam) < -decay``).

    Parameters
    ----------
    system : DelaySystem
    decay : float
        Required decay rate ``>= 0`` (default 0: plain exponential stability).
    count : int
        Rightmost roots located before counting.
    max_points : int
        Sample budget of each count.

    Returns
    -------
    Certificate
        ``kind="delay-loop"``, ``value`` = abscissa; ``figures`` has
        ``abscissa``, ``eps``, ``count_above`` (roots in ``Re >= alpha + eps``,
        must be 0), ``count_below`` (in ``Re >= alpha - eps``, must be >= 1),
        ``decay``, ``stable`` (True/False, None when within ``eps`` of
        ``-decay``), ``degree``, ``roots_certified``.  ``CERTIFIED`` when both
        counts came out as required and the verdict is decided;
        ``INACCURATE`` when a count was not resolved, disagrees, or the
        verdict is marginal.

    Raises
    ------
    InvalidValueError
        ``system`` is not a DelaySystem, or ``decay`` is negative or not finite.

    Examples
    --------
    ``x' = -x(t - 1)``: rightmost pair ``-0.3181 +- 1.3372j`` (Lambert W):

    >>> c = certify_delay_loop(DelaySystem([[0.0]], [([[-1.0]], 1.0)]))
    >>> c.status.value, round(c.value, 4), c.figures["stable"]
    ('certified', -0.3181, True)
    >>> certify_delay_loop(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), decay=0.5).figures["stable"]
    False
    """
    if not isinstance(system, DelaySystem):
        raise InvalidValueError(f"system must be a synth.DelaySystem; got {type(system).__name__}")
    decay = as_scalar("decay", decay, nonnegative=True)
    try:
        rr = rightmost_roots(system, count=count, certify=True)
    except (np.linalg.LinAlgError, ArithmeticError) as exc:
        return Certificate("delay-loop", Status.FAILED, None, f"rightmost roots failed: {exc}", {"decay": decay})
    alpha = rr.abscissa
    figures = {"abscissa": alpha, "decay": decay, "degree": rr.degree, "roots_certified": rr.certified}
    if not math.isfinite(alpha):
        return Certificate("delay-loop", Status.FAILED, None, f"no root located: {rr.message}", figures)
    eps = abscissa_tolerance(alpha)
    above = unstable_root_count(system, sigma=alpha + eps, max_points=max_points)
    below = unstable_root_count(system, sigma=alpha - eps, max_points=max_points)
    stable = True if alpha + eps < -decay else (False if alpha - eps > -decay else None)
    figures.update(eps=eps, count_above=above.count, count_below=below.count, stable=stable)
    problems = []
    if above.count is None:
        problems.append(f"count in Re >= {alpha + eps:.6g} unresolved ({above.message})")
    elif above.count != 0:
        problems.append(f"{above.count} root(s) in Re >= {alpha + eps:.6g}: the located abscissa is not the rightmost")
    if below.count is None:
        problems.append(f"count in Re >= {alpha - eps:.6g} unresolved ({below.message})")
    elif below.count < 1:
        problems.append(f"no root in Re >= {alpha - eps:.6g}: the located root is spurious")
    if stable is None:
        problems.append(f"marginal: abscissa {alpha:.3g} is within {eps:.1e} of -decay = {-decay:.3g}")
    if problems:
        return Certificate("delay-loop", Status.INACCURATE, alpha, "; ".join(problems), figures)
    verdict = f"stable with decay {decay:g}" if stable else f"not stable with decay {decay:g}"
    msg = f"abscissa in [{alpha - eps:.10g}, {alpha + eps:.10g}] by root counts (0 above, {below.count} below); {verdict}"
    return Certificate("delay-loop", Status.CERTIFIED, alpha, msg, figures)


def _abscissa(M: np.ndarray) -> float:
    return float(np.max(np.linalg.eigvals(M).real))


def certify_interval(M0, M1, r_min: float, r_max: float, *, samples: int = 201, rel_step: float = 1e-6) -> Certificate:
    """Certify that ``M0 + r M1`` is Hurwitz on ``(r_min, r_max)`` and loses it at each finite end.

    Independent of Lemma 2.1's eigen-solve: (i) every eigenvalue of
    ``M(r) = M0 + r M1`` has negative real part on a grid of ``samples``
    points strictly inside (Chebyshev-spaced towards the ends); (ii) the
    Hurwitz determinant test on the grid sees no sign change of
    ``det(-M(r))`` (a real crossing between samples would flip it); (iii) at
    ``r (1 + rel_step)`` beyond each finite end ``M`` has an eigenvalue with
    ``Re >= -rel_step``-scale, i.e. the end is a genuine crossing.

    The grid check is a necessary condition, not a proof of the open interval
    (a pair could dip and return between samples); its resolution is in
    ``figures["grid_spacing"]``.  ``CERTIFIED`` means all three held.

    Examples
    --------
    >>> c = certify_interval([[-1, 0], [0, -2]], [[1, 0], [0, 0]], -math.inf, 1.0)
    >>> c.status.value, c.figures["ends_cross"]
    ('certified', [None, True])
    """
    M0 = as_matrix("M0", M0, square=True)
    M1 = as_matrix("M1", M1, square=True)
    if M0.shape != M1.shape:
        raise DimensionError(f"M0 and M1 must have the same shape; got {M0.shape} and {M1.shape}")
    lo, hi = float(r_min), float(r_max)
    if not (lo < 0.0 < hi):
        raise InvalidValueError(f"need r_min < 0 < r_max; got ({lo}, {hi})")
    value = min(-lo, hi)
    # a finite stand-in for infinite ends: scan far enough that every crossing of modulus < 1e6 would show
    far = 1e6
    a, b = (max(lo, -far), min(hi, far))
    t = 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, samples)))[1:-1]
    left = a * t[::-1]
    grid = np.concatenate([left, [0.0], b * t])
    alph = np.array([_abscissa(M0 + r * M1) for r in grid])
    inside_ok = bool(np.all(alph < 0))
    dets = np.array([np.linalg.det(-(M0 + r * M1)) for r in grid])
    det_ok = bool(np.all(dets > 0))
    ends = []
    for end in (lo, hi):
        if not math.isfinite(end):
            ends.append(None)
            continue
        beyond = end * (1.0 + rel_step)
        ends.append(bool(_abscissa(M0 + beyond * M1) >= -rel_step * (1.0 + np.linalg.norm(M1, 2) * abs(end))))
    figures = {"r_min": lo, "r_max": hi, "samples": int(grid.size), "max_inside_abscissa": float(alph.max()),
               "det_positive": det_ok, "ends_cross": ends,
               "grid_spacing": float(np.max(np.diff(grid)))}
    problems = []
    if not inside_ok:
        problems.append(f"M(r) not Hurwitz at a grid point inside (max abscissa {alph.max():.3g})")
    if not det_ok:
        problems.append("det(-M(r)) changes sign inside: a real eigenvalue crosses")
    if any(e is False for e in ends):
        problems.append("M(r) still clearly Hurwitz just beyond a finite end: the end is not a crossing")
    if problems:
        return Certificate("uncertain-interval", Status.INACCURATE, value, "; ".join(problems), figures)
    return Certificate("uncertain-interval", Status.CERTIFIED, value,
                       f"Hurwitz on {grid.size} points of ({lo:.6g}, {hi:.6g}); every finite end crosses", figures)
