"""Shared helpers of the chapter-2 designers: the verified bound of a controller.

Every number here comes from :func:`synth.verify.tolerable_bound` (Lemma 2.1)
applied to the closed loop built by :func:`synth.uncertain_closed_loop`; the
designers never trust their own optimizer's view of stability.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...controllers import uncertain_closed_loop
from ...errors import NotHurwitzError
from ...verify import tolerable_bound
from ...verify.lemma21 import first_crossing

__all__ = ["verified_bound", "quick_bound", "symmetric", "jsonable_end", "spectral_abscissa_matrix"]


def spectral_abscissa_matrix(M: np.ndarray) -> float:
    """``max Re eig(M)``."""
    return float(np.max(np.linalg.eigvals(M).real))


def verified_bound(plant, controller) -> tuple[float, float] | None:
    """Lemma 2.1 interval ``(r_min, r_max)`` of the closed loop, ``None`` if ``M0`` is not Hurwitz.

    Examples
    --------
    >>> from synth import UncertainPlant, StaticGain
    >>> p = UncertainPlant(A=[[-1.0]], B=[[1.0]], dB=[[1.0]])
    >>> verified_bound(p, StaticGain([[-1.0]]))    # x' = (-2 - r) x: Hurwitz for r > -2
    (-2.0, inf)
    """
    M0, M1 = uncertain_closed_loop(plant, controller)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # ill-conditioned test matrices near optima
            return tolerable_bound(M0, M1)
    except NotHurwitzError:
        return None
    except (np.linalg.LinAlgError, ValueError):
        return None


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


def quick_bound(plant, controller, *, zero_tol: float = 1e-9, check_tol: float = 1e-7) -> tuple[float, float] | None:
    """Fast Lemma 2.1 interval for *search* objectives (never reported; see :func:`verified_bound`).

    Crossing candidates ``r = 1/lambda`` from the real eigenvalues of
    ``-(M0 (+) M0)^{-1} (M1 (+) M1)`` and of ``-M0^{-1} M1``; on each side the
    candidate of smallest ``|r|`` beyond which ``M0 + r M1`` is not clearly Hurwitz
    (abscissa ``>= -check_tol (1 + ||M||)``), refined by bisection, is the end
    (:func:`synth.verify.lemma21.first_crossing`).  ``None`` if ``M0``
    is not Hurwitz.

    Examples
    --------
    >>> from synth import UncertainPlant, StaticGain
    >>> p = UncertainPlant(A=[[-1.0]], B=[[1.0]], dB=[[1.0]])
    >>> quick_bound(p, StaticGain([[-1.0]]))
    (-2.0, inf)
    """
    M0, M1 = uncertain_closed_loop(plant, controller)
    if spectral_abscissa_matrix(M0) >= 0:
        return None
    n = M0.shape[0]
    eye = np.eye(n)
    cands = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for K0, K1 in ((np.kron(M0, eye) + np.kron(eye, M0), np.kron(M1, eye) + np.kron(eye, M1)), (M0, M1)):
            try:
                ev = np.linalg.eigvals(-np.linalg.solve(K0, K1))
            except np.linalg.LinAlgError:
                return None
            rho = float(np.max(np.abs(ev))) if ev.size else 0.0
            if rho == 0.0:
                continue
            real = ev[np.abs(ev.imag) <= 1e-6 * np.abs(ev)].real
            real = real[np.abs(real) > zero_tol * rho]
            cands.extend((1.0 / real).tolist())
    cands = np.array(cands)
    r_min, _ = first_crossing(M0, M1, cands[cands < 0], check_tol, -1.0)
    r_max, _ = first_crossing(M0, M1, cands[cands > 0], check_tol, +1.0)
    return r_min, r_max
