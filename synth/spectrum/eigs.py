"""Eigenvalues of the collocation matrix: dense ``eig`` or shift-invert Arnoldi.

All characteristic roots in the region of interest ``Re(lam) >= sigma`` lie
in the disk ``|lam| <= rho(sigma)`` (:mod:`.degree`).  For small matrices a
dense ``eig`` returns every eigenvalue.  For large ones ARPACK's shift-invert
mode (``scipy.sparse.linalg.eigs`` with a real shift ``s0`` near 0, one
sparse LU of ``M - s0 I``) returns the ``k`` eigenvalues nearest ``s0``;
``k`` is doubled (up to ``k_max``) until the farthest one found lies outside
the disk, which proves (up to ARPACK's tolerance) that the disk is covered.
When the disk holds more than ``k_max`` eigenvalues the covered radius is
reported instead, and completeness then rests on the argument-principle
count of :mod:`.certificate`.

(A Cayley transform ``(M - a I)^{-1} (M - b I)``, which maps ``Re lam >
sigma`` outside the unit circle, was tried: its eigenvalues cluster at
``|mu| ~ 1`` and ARPACK converged in seconds or not at all on ``n = 20..50``.)
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from ..systems import DelaySystem
from .collocation import generator_matrix, generator_size, generator_sparse

__all__ = ["collocation_eigenvalues", "SPARSE_MIN_SIZE"]

#: Matrix size ``n (N + 1)`` from which ``method="auto"`` uses the Arnoldi path.  Measured
#: (``python -m synth.bench.spectrum``, one BLAS thread, shared 2-core machine): size 300
#: (n = 20) dense 28 ms vs sparse 48 ms; size 480 (n = 30) 77 vs 63 ms; size 850 (n = 50)
#: 345 vs 108 ms.
SPARSE_MIN_SIZE = 400


def _dense(system: DelaySystem, N: int) -> np.ndarray:
    return np.linalg.eigvals(generator_matrix(system, N))


def collocation_eigenvalues(
    system: DelaySystem, N: int, *, sparse: bool = False, radius: float = np.inf, k0: int = 16, k_max: int = 64
) -> tuple[np.ndarray, float, str]:
    """Eigenvalues of the degree-``N`` collocation matrix of ``system``.

    Parameters
    ----------
    system : DelaySystem
    N : int
        Collocation degree.
    sparse : bool
        Use shift-invert Arnoldi (module docstring) instead of a dense ``eig``.
    radius : float
        Sparse mode: try to find every eigenvalue with ``|lam| <= radius``.
    k0, k_max : int
        Sparse mode: initial and largest number of eigenvalues requested.

    Returns
    -------
    eigenvalues : ndarray of complex
    covered : float
        Every eigenvalue with ``|lam| < covered`` is included (``inf`` for dense).
    method : str
        ``"dense"`` or ``"sparse"`` (sparse falls back to dense on ARPACK failure).

    Examples
    --------
    >>> s = DelaySystem(np.diag([-1.0, -2.0, -3.0]), [(0.1 * np.eye(3), 1.0)])
    >>> ev_d, _, _ = collocation_eigenvalues(s, 20)
    >>> ev_s, cov, how = collocation_eigenvalues(s, 20, sparse=True, radius=3.0)
    >>> inner = lambda ev: np.sort_complex(ev[np.abs(ev) < 3.0])
    >>> how, bool(cov > 3.0), bool(np.allclose(inner(ev_d), inner(ev_s)))
    ('sparse', True, True)
    """
    size = generator_size(system, N)
    if not sparse or size < 50:
        return _dense(system, N), np.inf, "dense"
    M = generator_sparse(system, N)
    s0 = _shift(system, radius)
    kcap = min(size - 2, max(k_max, 1))
    k = min(max(k0, 1), kcap)
    try:
        while True:
            vals = spla.eigs(M, k=k, sigma=s0, which="LM", return_eigenvectors=False, tol=1e-10,
                             ncv=min(size - 1, max(2 * k + 1, 40)))
            far = float(np.max(np.abs(vals - s0))) - abs(s0)
            if far > radius or k >= kcap:
                return vals, far, "sparse"
            k = min(2 * k, kcap)
    except (RuntimeError, spla.ArpackNoConvergence, spla.ArpackError):
        pass
    return _dense(system, N), np.inf, "dense"


def _shift(system: DelaySystem, radius: float) -> float:
    """A real shift near 0 that is far from any characteristic root.

    ``M - s0 I`` is (nearly) singular when ``s0`` is (near) a root, e.g. the
    origin in chapter-3 loops with ``det(A0 + sum A_k) = 0``; pick among a few
    points the one with the largest relative ``sigma_min(Delta(s0))``.
    """
    r = 1.0 + (radius if np.isfinite(radius) else 1.0)
    best, val = 0.0, -1.0
    for c in np.array([0.0, 0.05, -0.05, 0.1, -0.1]) * r:
        sv = np.linalg.svd(system.char_matrix(c), compute_uv=False)
        rel = sv[-1] / max(sv[0], 1e-300)
        if rel > val:
            best, val = float(c), rel
        if rel > 1e-3:
            break
    return best
