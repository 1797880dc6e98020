"""Certificate of a tolerable interval ``(r_min, r_max)`` of ``M(r) = M0 + r M1`` (chapter 2).

The proof shares no step with Lemma 2.1's eigen-solve (:mod:`.lemma21`: solve
plus ``eig`` of the test matrix, zero filter, candidate polishing):

1. **Guardian roots by QZ.**  An eigenvalue of ``M(r)`` reaches the imaginary
   axis only at a real root of ``det M(r)`` (a real eigenvalue at 0) or of
   ``det(M(r) (.) M(r))`` (``mu_i + mu_j = 0``, a pair ``+-j w``).  Their
   roots are the generalized eigenvalues of the pencils ``(M0, -M1)`` and
   ``(M0 (.) M0, -(M1 (.) M1))``, computed by the QZ algorithm (no inverse,
   no zero filter).
2. **Inside: one spectrum per piece.**  Between consecutive guardian roots no
   eigenvalue meets the axis, so Hurwitz-ness is constant on each piece.  The
   interval ``[r_min (1 - gap), r_max (1 - gap)]`` is cut at every root inside
   it; ``M(r)`` is checked Hurwitz (spectral abscissa ``< -HURWITZ_TOL (1 +
   ||M(r)||)``, ``HURWITZ_TOL = 1e-12``) at every inside root and at the
   midpoint of every piece.
   On an infinite side the last piece runs to infinity and is sampled at
   twice the largest root (or at ``+-1`` if there is none).
3. **At each finite end, a crossing.**  ``M(end)`` has an eigenvalue with
   ``|Re mu| <= axis_tol (1 + ||M(end)||)`` -- no larger interval is
   tolerable -- and ``ends_cross`` records whether ``M(end (1 + gap))`` is
   unstable (a genuine crossing rather than a touch).

Limits, stated in the figures: the relative ``gap`` next to each finite end
is not examined (the certified symmetric bound is ``value (1 - gap)`` at
worst); guardian roots with ``|r| > far`` are not trusted (rounding turns an
infinite eigenvalue of a singular pencil into a huge finite one), so an
infinite end is proven for ``|r| <= far`` only (``figures["far"]``).
Tried and dropped: covering the interval by segments with a common Lyapunov
matrix (a rigorous convexity argument) needed more than 4,000 segments on
the thesis's Example 2.1 loop -- non-normal loops have tiny quadratic
stability margins.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from .._validate import as_matrix, as_scalar
from ..errors import DimensionError, InvalidValueError
from .certificate import Certificate, Status
from .lemma21 import bialternate_sum

__all__ = ["certify_interval"]

#: ``M(r)`` counts as Hurwitz at a sample when its abscissa is below ``-HURWITZ_TOL (1 + ||M(r)||)``
#: (a few hundred rounding units: eigenvalues are computed with backward error ``~ eps ||M||``).
HURWITZ_TOL = 1e-12


def _guardian_roots(M0, M1) -> np.ndarray:
    """Real roots of ``det M(r)`` and ``det(M(r) (.) M(r))``, by QZ on the pencils."""
    roots = []
    pencils = [(M0, M1)]
    if M0.shape[0] > 1:
        pencils.append((bialternate_sum(M0), bialternate_sum(M1)))
    for K0, K1 in pencils:
        al, be = sla.eig(K0, -K1, right=False, homogeneous_eigvals=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = al / be
        z = z[np.isfinite(z)]
        roots.extend(z[np.abs(z.imag) <= 1e-6 * np.maximum(1.0, np.abs(z))].real.tolist())
    return np.array(roots)


def _clearly_hurwitz(M0, M1, r: float, tol: float) -> tuple[bool, float]:
    M = M0 + r * M1
    alpha = float(np.max(np.linalg.eigvals(M).real))
    return alpha < -tol * (1.0 + np.linalg.norm(M, 2)), alpha


def _side(M0, M1, end: float, sign: float, gap: float, axis_tol: float, far: float, groots):
    """Proof for one side (``sign`` of ``r``): ``(problems, figures)``."""
    problems: list[str] = []
    finite = math.isfinite(end)
    limit = abs(end) * (1.0 - gap) if finite else far
    inside = np.sort(np.abs(groots[(np.sign(groots) == sign) & (np.abs(groots) < limit)]))
    if finite:
        samples = np.concatenate([0.5 * (np.concatenate([[0.0], inside]) + np.concatenate([inside, [limit]])),
                                  inside])
    else:
        tail = 2.0 * inside[-1] if inside.size else 1.0
        samples = np.concatenate([0.5 * (np.concatenate([[0.0], inside[:-1]]) + inside), inside, [tail]])
    worst = -math.inf
    for x in sign * samples:
        ok, alpha = _clearly_hurwitz(M0, M1, float(x), HURWITZ_TOL)
        worst = max(worst, alpha)
        if not ok:
            problems.append(f"M({x:.6g}) is not Hurwitz (abscissa {alpha:.3g}) inside the interval")
            break
    fig: dict = {"guardian_roots_inside": int(inside.size), "points_checked": int(samples.size),
                 "max_abscissa_checked": worst}
    if not finite:
        fig["far"] = far
        fig["crosses"] = None
        return problems, fig
    M = M0 + end * M1
    axis = float(np.min(np.abs(np.linalg.eigvals(M).real)))
    fig["axis_distance"] = axis
    fig["crosses"] = bool(np.max(np.linalg.eigvals(M0 + end * (1.0 + gap) * M1).real) > 0)
    if axis > axis_tol * (1.0 + np.linalg.norm(M, 2)):
        problems.append(f"M({end:.6g}) has no eigenvalue on the imaginary axis (nearest |Re| = {axis:.3g}):"
                        " the end is not a crossing")
    return problems, fig


def certify_interval(M0, M1, r_min: float, r_max: float, *, gap: float = 1e-8, axis_tol: float = 1e-7,
                     far: float = 1e8) -> Certificate:
    """Certify that ``M0 + r M1`` is Hurwitz on ``(r_min, r_max)`` and not at either finite end.

    Proof: QZ roots of the guardian polynomials ``det M(r)`` and ``det(M(r)
    (.) M(r))`` cut the interval into pieces on which Hurwitz-ness cannot
    change; ``M(r)`` is clearly Hurwitz at every root inside and at one point
    per piece; each finite end has an imaginary-axis eigenvalue (module
    docstring).

    Parameters
    ----------
    M0, M1 : (n, n) array_like
    r_min, r_max : float
        Claimed interval, ``r_min < 0 < r_max`` (``-inf`` / ``inf`` allowed).
    gap : float
        Relative gap left unproven next to each finite end.
    axis_tol : float
        Relative tolerance of the axis-eigenvalue test at the ends.
    far : float
        Guardian roots beyond ``|r| > far`` are not trusted; an infinite end is
        proven up to ``far``.

    Returns
    -------
    Certificate
        ``kind="uncertain-interval"``, ``value = min(-r_min, r_max)``;
        ``figures``: ``r_min``, ``r_max``, ``gap``, per side (``lower``,
        ``upper``) ``guardian_roots_inside``, ``points_checked``,
        ``max_abscissa_checked``, ``axis_distance`` and ``crosses`` (finite
        end) or ``far`` (infinite end); ``ends_cross`` (``[lo, hi]``, ``None``
        at an infinite end).
        ``CERTIFIED`` when every step held, ``INACCURATE`` otherwise (the
        message says which).

    Raises
    ------
    DimensionError
        Shapes differ, not square, or 0x0.
    InvalidValueError
        ``r_min < 0 < r_max`` violated, NaN, or bad options.

    Examples
    --------
    >>> c = certify_interval([[-1, 0], [0, -2]], [[1, 0], [0, 0]], -math.inf, 1.0)
    >>> c.status.value, c.figures["ends_cross"]
    ('certified', [None, True])
    >>> certify_interval([[-1, 0], [0, -2]], [[1, 0], [0, 0]], -math.inf, 0.9).status.value
    'inaccurate'
    """
    M0 = as_matrix("M0", M0, square=True)
    M1 = as_matrix("M1", M1, square=True)
    if M0.shape != M1.shape:
        raise DimensionError(f"M0 and M1 must have the same shape; got {M0.shape} and {M1.shape}")
    if M0.shape[0] == 0:
        raise DimensionError("M0 and M1 must be at least 1x1; got 0x0 matrices")
    lo, hi = float(r_min), float(r_max)
    if math.isnan(lo) or math.isnan(hi) or not (lo < 0.0 < hi):
        raise InvalidValueError(f"need r_min < 0 < r_max; got ({lo}, {hi})")
    gap = as_scalar("gap", gap, positive=True)
    if gap >= 0.5:
        raise InvalidValueError(f"gap must be below 0.5; got {gap}")
    as_scalar("axis_tol", axis_tol, positive=True)
    far = as_scalar("far", far, positive=True)
    value = min(-lo, hi)
    groots = _guardian_roots(M0, M1)
    p_lo, f_lo = _side(M0, M1, lo, -1.0, gap, axis_tol, far, groots)
    p_hi, f_hi = _side(M0, M1, hi, +1.0, gap, axis_tol, far, groots)
    figures = {"r_min": lo, "r_max": hi, "gap": gap, "lower": f_lo, "upper": f_hi,
               "ends_cross": [f_lo.get("crosses"), f_hi.get("crosses")]}
    problems = p_lo + p_hi
    if problems:
        return Certificate("uncertain-interval", Status.INACCURATE, value, "; ".join(problems), figures)
    pts = f_lo["points_checked"] + f_hi["points_checked"]
    return Certificate("uncertain-interval", Status.CERTIFIED, value,
                       f"Hurwitz on ({lo:.6g}, {hi:.6g}) up to a relative gap {gap:g} at finite ends and |r| <= {far:g} "
                       f"(guardian roots by QZ, {pts} spectra checked); every finite end has an axis eigenvalue",
                       figures)
