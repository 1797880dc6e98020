"""Eigenvalues of the collocation matrix: dense ``eig`` or shift-invert Arnoldi.

All characteristic roots in the region of interest ``Re(lam) >= sigma`` lie
in the disk ``|lam| <= rho(sigma)`` (:mod:`.degree`).  For small matrices a
dense ``eig`` returns every eigenvalue.  For large ones the *upper half* of
the region ``{Re lam >= sigma, |lam| <= rho, Im lam >= 0}`` (the matrix is
real, so the lower half holds the conjugates) is covered by shift-invert
Arnoldi runs (``scipy.sparse.linalg.eigs``, one sparse LU of ``M - s I`` per
shift ``s``): a run with ``k`` eigenvalues returns every eigenvalue within
``r = max |mu_i - s|`` of ``s``.  The region is tiled by square cells of side
``h`` (about ``rho / 8``); a cell counts as covered when a run's disk contains
it entirely, and shifts are placed at the centres of uncovered cells, with
``k`` doubled (up to ``k_max``) where a disk was too small to cover its own
cell.  The returned ``covered`` flag says whether every cell was covered;
completeness then rests, up to ARPACK's tolerance, on the tiling, and in any
case on the argument-principle count of :mod:`.certificate`.

(One real shift near 0, the earlier design, covered ``|lam| < 5.9`` of a disk
``|lam| <= 63`` on a random ``n = 12`` system with three delays and missed six
roots in ``Re > 0``.  A Cayley transform ``(M - a I)^{-1} (M - b I)`` was
tried too: its eigenvalues cluster at ``|mu| ~ 1`` and ARPACK converged in
seconds or not at all on ``n = 20..50``.)
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dgeev as _dgeev

from ..systems import DelaySystem
from .collocation import generator_matrix, generator_size, generator_sparse

__all__ = ["collocation_eigenvalues", "dense_eigvals", "SPARSE_MIN_SIZE", "DENSE_MAX_SIZE"]

#: Matrix size ``n (N + 1)`` from which ``method="auto"`` uses the Arnoldi path.  Measured on
#: the shared 2-core machine, one BLAS thread: a dense ``eigvals`` costs 0.06 / 0.35 / 0.87 /
#: 1.3 s at size 400 / 800 / 1200 / 1500, the tiled cover 0.38 s at size 372 (n = 12, one
#: system of ``tests/test_spectrum.py``) where the dense one took 0.07 s; at n = 100 with three
#: delays (size 2100) the certified call took 105 s on the tiled cover and 20 s dense (loaded machine).
SPARSE_MIN_SIZE = 2500
#: Largest size for which an uncertified sparse result is retried with a dense ``eig``
#: (size 1500: about 1.3 s on one core of the shared machine, size 3000 about 8x that).
DENSE_MAX_SIZE = 3000


def dense_eigvals(M: np.ndarray) -> np.ndarray:
    """All eigenvalues of a real matrix ``M``.

    Up to size 400 LAPACK ``dgeev`` (no vectors) is called directly, sparing numpy's wrapper
    (about 9 us at size 12); it is the routine ``numpy.linalg.eigvals`` calls, with the same
    result.  A non-finite matrix, a larger one, or a ``dgeev`` failure go to
    ``numpy.linalg.eigvals``, which
    raises ``LinAlgError`` where it fails.  (Before, a failed ``dgeev`` had already
    overwritten the matrix that ``eigvals`` then read.)

    Examples
    --------
    >>> dense_eigvals(np.array([[0.0, 1.0], [-2.0, -3.0]])).real.round(6).tolist()
    [-1.0, -2.0]
    """
    if M.shape[0] <= 400 and np.isfinite(M).all():
        wr, wi, _, _, info = _dgeev(M, compute_vl=0, compute_vr=0)  # works on a copy: M stays intact
        if info == 0:
            return wr + 1j * wi
    return np.linalg.eigvals(M).astype(complex)


def _dense(system: DelaySystem, N: int) -> np.ndarray:
    """All eigenvalues of the collocation matrix (:func:`dense_eigvals`)."""
    return dense_eigvals(generator_matrix(system, N))


def _cells(sigma: float, radius: float, per_side: int) -> tuple[np.ndarray, float]:
    """Centres of square cells of side ``h`` tiling ``{Re >= sigma, |z| <= radius, Im >= 0}``."""
    lo = max(sigma, -radius)
    h = max(radius - lo, radius) / per_side
    xs = lo + h * (np.arange(math.ceil((radius - lo) / h)) + 0.5)
    ys = h * (np.arange(math.ceil(radius / h)) + 0.5)
    X, Y = np.meshgrid(xs, ys)
    z = (X + 1j * Y).ravel()
    # keep cells that meet the disk (nearest point of the cell within radius)
    near = np.maximum(np.abs(z.real) - h / 2, 0) + 1j * np.maximum(np.abs(z.imag) - h / 2, 0)
    return z[np.abs(near) <= radius], h


def _run(Mc, s: complex, k: int, size: int) -> np.ndarray | None:
    """The ``k`` eigenvalues of ``Mc`` nearest ``s`` (None if ARPACK failed)."""
    for nudge in (1e-9, 1e-4):  # off any exact eigenvalue; larger if the LU was singular
        try:
            return spla.eigs(Mc, k=k, sigma=s + nudge * (1 + abs(s)) * (0.6 + 0.8j), which="LM",
                             return_eigenvectors=False, tol=1e-8, maxiter=max(300, 10 * k),
                             ncv=min(size - 1, max(2 * k + 1, 40)))
        except spla.ArpackNoConvergence:
            return None
        except (RuntimeError, spla.ArpackError):
            continue
    return None


def _cover(system: DelaySystem, N: int, sigma: float, radius: float, k0: int, k_max: int,
           max_runs: int) -> tuple[np.ndarray, bool, int]:
    """Tile the upper half region with shift-invert runs (module docstring)."""
    size = generator_size(system, N)
    Mc = generator_sparse(system, N).astype(complex)
    cells, h = _cells(sigma, radius, 8)
    half = h / math.sqrt(2.0)
    todo = np.ones(cells.size, bool)
    kcell = np.full(cells.size, min(k0, size - 2))
    found: list[np.ndarray] = []
    runs = 0
    while todo.any() and runs < max_runs:
        i = int(np.flatnonzero(todo)[np.argmax(cells[todo].real)])
        s = cells[i]
        k = int(kcell[i])
        vals = _run(Mc, s, k, size)
        runs += 1
        if vals is None:
            todo[i] = False  # left uncovered: reported below
            kcell[i] = -1
            continue
        found.append(vals)
        r = float(np.max(np.abs(vals - s)))
        hit = np.abs(cells - s) + half <= r
        todo &= ~hit
        kcell[hit] = 0
        if todo[i]:  # the disk did not even cover its own cell: more eigenvalues there
            if k >= min(k_max, size - 2):
                todo[i] = False
                kcell[i] = -1
            else:
                kcell[i] = min(2 * k, k_max, size - 2)
    complete = not todo.any() and not np.any(kcell < 0)
    ev = np.concatenate(found) if found else np.zeros(0, complex)
    return ev, complete, runs


def collocation_eigenvalues(
    system: DelaySystem, N: int, *, sparse: bool = False, radius: float = np.inf, sigma: float | None = None,
    k0: int = 24, k_max: int = 96, max_runs: int = 60,
) -> tuple[np.ndarray, float, str]:
    """Eigenvalues of the degree-``N`` collocation matrix of ``system``.

    Parameters
    ----------
    system : DelaySystem
    N : int
        Collocation degree.
    sparse : bool
        Use tiled shift-invert Arnoldi (module docstring) instead of a dense ``eig``.
    radius : float
        Sparse mode: find every eigenvalue with ``|lam| <= radius`` (and ``Re lam >= sigma``).
    sigma : float, optional
        Sparse mode: left edge of the region (default ``-radius``: the whole disk).
    k0, k_max : int
        Sparse mode: initial and largest number of eigenvalues per shift.
    max_runs : int
        Sparse mode: most shift-invert runs.

    Returns
    -------
    eigenvalues : ndarray of complex
        Dense: all of them.  Sparse: those found in the upper half and their
        conjugates (up to ``1e-9`` relative duplicates from overlapping runs).
    covered : float
        Dense: ``inf``.  Sparse: ``radius`` when every cell of the region was
        covered, else ``0.0``.
    method : str
        ``"dense"`` or ``"sparse"`` (sparse falls back to dense when no run succeeded).

    Examples
    --------
    >>> s = DelaySystem(np.diag([-1.0, -2.0, -3.0]), [(0.1 * np.eye(3), 1.0)])
    >>> ev_d, _, _ = collocation_eigenvalues(s, 20)
    >>> ev_s, cov, how = collocation_eigenvalues(s, 20, sparse=True, radius=3.0)
    >>> inner = lambda ev: np.sort_complex(ev[np.abs(ev) < 3.0])
    >>> how, cov == 3.0, bool(np.allclose(inner(ev_d), inner(ev_s)))
    ('sparse', True, True)
    """
    size = generator_size(system, N)
    if not sparse or size < 50 or not math.isfinite(radius):
        return _dense(system, N), np.inf, "dense"
    sig = -radius if sigma is None else max(float(sigma), -radius)
    ev, complete, runs = _cover(system, N, sig, radius, k0, k_max, max_runs)
    if runs and ev.size == 0:
        return _dense(system, N), np.inf, "dense"
    snap = np.abs(ev.imag) <= 1e-8 * (1.0 + np.abs(ev))  # real eigenvalues found in complex arithmetic
    up = np.where(snap, ev.real + 0j, ev)
    up = np.sort_complex(up[up.imag >= 0])
    if up.size:  # drop duplicates of overlapping runs (neighbours after sorting)
        keep = np.ones(up.size, bool)
        keep[1:] = np.abs(np.diff(up)) > 1e-8 * (1.0 + np.abs(up[1:]))
        up = up[keep]
    out = np.concatenate([up, up[up.imag > 0].conj()])
    return out, (float(radius) if complete else 0.0), "sparse"
