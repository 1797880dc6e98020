"""Lemma 2.1 of the thesis (Fu & Barmish 1988): tolerable uncertainty interval.

For Hurwitz ``M0``, ``M0 + r M1`` is Hurwitz for every ``r`` in
``(r_min, r_max)`` with::

    H     = -(M0 (+) M0)^{-1} (M1 (+) M1)          ((+) the Kronecker sum)
    r_max = 1 / lambda_max^+(H),   r_min = 1 / lambda_min^-(H)

where ``lambda_max^+`` is the largest positive real eigenvalue of ``H``
(``0+`` if none: ``r_max = +inf``) and ``lambda_min^-`` the most negative
real eigenvalue (``0-`` if none: ``r_min = -inf``).  An eigenvalue of ``M0 +
r M1`` crossing the imaginary axis makes ``M(r) (+) M(r)`` singular, which
is what the real eigenvalues of ``H`` detect.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._validate import as_matrix
from ..errors import DimensionError, NotHurwitzError

__all__ = ["tolerable_bound", "kronecker_sum"]


def kronecker_sum(M: np.ndarray) -> np.ndarray:
    """``M (+) M = M (x) I + I (x) M``."""
    n = M.shape[0]
    eye = np.eye(n)
    return np.kron(M, eye) + np.kron(eye, M)


def tolerable_bound(M0, M1, *, imag_tol: float = 1e-9, zero_tol: float = 1e-12) -> tuple[float, float]:
    """Largest interval ``(r_min, r_max)`` around 0 on which ``M0 + r M1`` is Hurwitz.

    Parameters
    ----------
    M0 : (n, n) array_like
        Hurwitz matrix (nominal closed loop).
    M1 : (n, n) array_like
        Direction of the uncertainty.
    imag_tol : float
        Eigenvalues of ``H`` with ``|Im| <= imag_tol * max(1, |lam|)`` are real.
    zero_tol : float
        Eigenvalues with ``|lam| <= zero_tol * ||H||`` are "no crossing".

    Returns
    -------
    (r_min, r_max) : tuple of float
        ``r_min < 0 < r_max``; ``-inf`` / ``+inf`` where no crossing exists.

    Raises
    ------
    DimensionError
        ``M0`` and ``M1`` are not square matrices of the same size.
    NotHurwitzError
        ``M0`` is not Hurwitz.

    Examples
    --------
    ``diag(-1, -2) + r diag(1, 0)`` is Hurwitz exactly for ``r < 1``:

    >>> tolerable_bound([[-1, 0], [0, -2]], [[1, 0], [0, 0]])
    (-inf, 1.0)
    """
    M0 = as_matrix("M0", M0, square=True)
    M1 = as_matrix("M1", M1, square=True)
    if M0.shape != M1.shape:
        raise DimensionError(f"M0 and M1 must have the same shape; got {M0.shape} and {M1.shape}")
    alpha = float(np.max(np.linalg.eigvals(M0).real))
    if alpha >= 0:
        raise NotHurwitzError(f"M0 must be Hurwitz; its spectral abscissa is {alpha:.6g} >= 0")
    K0 = kronecker_sum(M0)
    K1 = kronecker_sum(M1)
    H = -sla.solve(K0, K1)
    ev = np.linalg.eigvals(H)
    scale = max(1.0, float(np.max(np.abs(ev)))) if ev.size else 1.0
    real = ev[np.abs(ev.imag) <= imag_tol * np.maximum(1.0, np.abs(ev))].real
    real = real[np.abs(real) > zero_tol * scale]
    pos = real[real > 0]
    neg = real[real < 0]
    r_max = 1.0 / pos.max() if pos.size else np.inf
    r_min = 1.0 / neg.min() if neg.size else -np.inf
    return float(r_min), float(r_max)
