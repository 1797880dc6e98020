"""Shared helpers of the chapter-2 designers: the Lemma 2.1 interval of a controller.

Every number here comes from :func:`synth.verify.tolerable_interval` (Lemma
2.1) applied to the closed loop built by :func:`synth.uncertain_closed_loop`;
the designers never trust their own optimizer's view of stability.

Two entry points with the same algorithm and different error policies:

* :func:`verified_bound` -- for reported numbers: ``None`` only when the
  nominal loop is not Hurwitz (the meaning of "no interval"); any other
  failure (a singular test matrix, non-finite entries) raises.
* :func:`quick_bound` -- for search objectives (never reported): a point at
  which the interval cannot be evaluated is treated like an unstable one
  (``None``), so an optimizer can step away from it.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...controllers import uncertain_closed_loop
from ...errors import NotHurwitzError, SolverError
from ...verify.lemma21 import _guardian_pairs, crossing_candidates, first_crossing, tolerable_interval

_CHECK_TOL = 1e-7   # tolerable_interval's default check_tol

__all__ = ["verified_bound", "quick_bound", "symmetric", "jsonable_end", "spectral_abscissa_matrix"]


def spectral_abscissa_matrix(M: np.ndarray) -> float:
    """``max Re eig(M)`` (the one matrix spectral abscissa of the chapter-2 designers).

    Examples
    --------
    >>> spectral_abscissa_matrix(np.array([[-1.0, 2.0], [0.0, -3.0]]))
    -1.0
    """
    return float(np.max(np.linalg.eigvals(M).real))


def verified_bound(plant, controller) -> tuple[float, float] | None:
    """Lemma 2.1 interval ``(r_min, r_max)`` of the closed loop, ``None`` if ``M0`` is not Hurwitz.

    Raises
    ------
    SolverError
        The Lemma 2.1 eigen-solve failed (``LinAlgError``) on a Hurwitz ``M0``.
    InvalidValueError
        The closed loop has non-finite entries.

    Examples
    --------
    >>> from synth import UncertainPlant, StaticGain
    >>> p = UncertainPlant(A=[[-1.0]], B=[[1.0]], dB=[[1.0]])
    >>> verified_bound(p, StaticGain([[-1.0]]))    # x' = (-2 - r) x: Hurwitz for r > -2
    (-2.0, inf)
    >>> verified_bound(p, StaticGain([[2.0]])) is None   # x' = (1 + 2 r) x
    True
    """
    M0, M1 = uncertain_closed_loop(plant, controller)
    try:
        iv = tolerable_interval(M0, M1)
    except NotHurwitzError:
        return None
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"Lemma 2.1 eigen-solve failed on a Hurwitz closed loop: {exc}") from None
    return iv.r_min, iv.r_max


def quick_bound(plant, controller) -> tuple[float, float] | None:
    """:func:`verified_bound` for *search* objectives: ``None`` also where it cannot be evaluated.

    The same Lemma 2.1 functions as the verified one
    (:func:`synth.verify.lemma21.crossing_candidates`, Kronecker form, which
    for ``n <= 4`` costs a fifth of the bialternate form's Python overhead;
    :func:`~synth.verify.lemma21.first_crossing`), without re-validating the
    inputs; numerical warnings of ill-conditioned trial points are silenced,
    and a trial point whose eigen-solve fails counts as "no interval" -- the
    worst objective value -- instead of stopping the search.  Never reported.

    Examples
    --------
    >>> from synth import UncertainPlant, StaticGain
    >>> p = UncertainPlant(A=[[-1.0]], B=[[1.0]], dB=[[1.0]])
    >>> quick_bound(p, StaticGain([[-1.0]]))
    (-2.0, inf)
    """
    M0, M1 = uncertain_closed_loop(plant, controller)
    if not np.all(np.isfinite(M0)) or not np.all(np.isfinite(M1)) or spectral_abscissa_matrix(M0) >= 0:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # ill-conditioned trial points near optima
            cands = crossing_candidates(M0, M1, method="kronecker")
            pencils = _guardian_pairs(M0, M1)  # both ends share the guardian pencils
            r_min, _ = first_crossing(M0, M1, cands[cands < 0], _CHECK_TOL, -1.0, pencils=pencils)
            r_max, _ = first_crossing(M0, M1, cands[cands > 0], _CHECK_TOL, +1.0, pencils=pencils)
    except np.linalg.LinAlgError:
        return None
    return r_min, r_max


def symmetric(bound: tuple[float, float] | None) -> float:
    """``min(-r_min, r_max)``, 0 for ``None``.

    Examples
    --------
    >>> symmetric((-1.1709, 1.2655))
    1.1709
    """
    if bound is None:
        return 0.0
    return float(min(-bound[0], bound[1]))


def jsonable_end(x: float) -> float | None:
    """``None`` for an infinite end (JSON null), else the float."""
    return None if not math.isfinite(x) else float(x)
