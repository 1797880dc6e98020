"""Spectral (Chebyshev) collocation of the infinitesimal generator.

Breda, Maset & Vermiglio, SIAM J. Sci. Comput. 27 (2005): the generator of
``x' = A0 x + sum_k A_k x(t - tau_k)`` acting on ``C([-tau_max, 0], R^n)`` is
discretised on the ``N + 1`` Chebyshev extremal points of ``[-tau_max, 0]``.
Its eigenvalues approximate the characteristic roots; they are accurate for
roots of moderate modulus (see :mod:`.degree`) and are refined by Newton
(:mod:`.newton`).

Node sets, differentiation matrices and interpolation rows depend only on
``N`` and on the ratios ``tau_k / tau_max``; they are cached, so building the
generator of a small system costs a few Kronecker products.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from ..systems import DelaySystem

__all__ = ["chebyshev_nodes", "generator_matrix", "generator_sparse", "generator_size"]


@lru_cache(maxsize=256)
def _unit_nodes(N: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev extremal nodes of ``[-1, 0]`` (``theta[0] = 0``) and ``D``."""
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)  # 1 .. -1
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c = c * (-1.0) ** j
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(N + 1))
    D = D - np.diag(D.sum(axis=1))
    theta = 0.5 * (x - 1.0)
    D = 2.0 * D
    theta.setflags(write=False)
    D.setflags(write=False)
    return theta, D


def chebyshev_nodes(N: int, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev extremal nodes on ``[-tau, 0]`` and the differentiation matrix.

    Returns ``theta`` (``theta[0] = 0``, ``theta[N] = -tau``) and ``D`` with
    ``(D f)(theta_i) ~ f'(theta_i)``, exact for polynomials of degree ``N``.

    Examples
    --------
    >>> theta, D = chebyshev_nodes(4, 2.0)
    >>> bool(np.allclose(D @ theta**3, 3 * theta**2))
    True
    """
    theta, D = _unit_nodes(int(N))
    return tau * theta, D / tau


@lru_cache(maxsize=1024)
def _interp_row(N: int, ratio: float) -> np.ndarray:
    """Lagrange basis on the unit nodes evaluated at ``-ratio`` (barycentric)."""
    theta, _ = _unit_nodes(N)
    t = -ratio
    hit = np.abs(theta - t) <= 1e-14
    if hit.any():
        row = np.zeros(N + 1)
        row[np.argmax(hit)] = 1.0
    else:
        w = (-1.0) ** np.arange(N + 1)
        w[0] *= 0.5
        w[-1] *= 0.5
        q = w / (t - theta)
        row = q / q.sum()
    row.setflags(write=False)
    return row


@lru_cache(maxsize=256)
def _lower_block(N: int, n: int) -> np.ndarray:
    """``kron(D, I_n)`` of the unit nodes (read-only; block row 0 is overwritten by the caller's copy)."""
    _, D = _unit_nodes(N)
    M = D.copy() if n == 1 else (D[:, None, :, None] * np.eye(n)[None, :, None, :]).reshape(n * (N + 1), n * (N + 1))
    M.setflags(write=False)
    return M


def generator_size(system: DelaySystem, N: int) -> int:
    """Dimension ``n (N + 1)`` of the collocation matrix (``n`` for an ODE)."""
    return system.n if not system.delays else system.n * (N + 1)


def _boundary_row(system: DelaySystem, N: int) -> np.ndarray:
    """Block row 0: ``u'(0) = A0 u(0) + sum_k A_k u(-tau_k)`` as an ``n x n(N+1)`` matrix."""
    n = system.n
    T = system.tau_max
    # coefficient (N+1) x n x n tensor: C[j] multiplies u(theta_j)
    if len(system.delays) == 1:  # one delay: an outer product
        C = np.multiply.outer(_interp_row(N, 1.0), system.matrices[0])
    else:
        rows = np.array([_interp_row(N, tk / T) for tk in system.delays])  # (K, N+1)
        C = np.einsum("kj,kab->jab", rows, np.array(system.matrices))
    C[0] += system.A0
    return C.transpose(1, 0, 2).reshape(n, n * (N + 1))


def generator_matrix(system: DelaySystem, N: int) -> np.ndarray:
    """Dense collocation matrix of size ``n (N + 1)`` for ``system``.

    Block row 0 is the boundary condition ``u'(0) = A0 u(0) + sum A_k u(-tau_k)``;
    block rows ``1..N`` are ``u'(theta_i) = sum_j D_ij u(theta_j)``.  An ODE
    (no delays) gives ``A0`` itself.

    Examples
    --------
    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> generator_matrix(s, 8).shape
    (9, 9)
    """
    n = system.n
    if not system.delays:
        return np.array(system.A0, dtype=float)
    M = _lower_block(int(N), n) * (1.0 / system.tau_max)  # a fresh array
    M[:n, :] = _boundary_row(system, N)
    return M


def generator_sparse(system: DelaySystem, N: int) -> sp.csc_matrix:
    """The collocation matrix of :func:`generator_matrix` in sparse (CSC) form.

    Examples
    --------
    >>> s = DelaySystem([[0.0, 1.0], [-1.0, 0.0]], [([[0.0, 0.0], [0.5, 0.0]], 1.0)])
    >>> bool(np.allclose(generator_sparse(s, 6).toarray(), generator_matrix(s, 6)))
    True
    """
    n = system.n
    if not system.delays:
        return sp.csc_matrix(system.A0)
    _, D = _unit_nodes(N)
    lower = sp.kron(sp.csr_matrix(D[1:] / system.tau_max), sp.identity(n, format="csr"), format="csr")
    top = sp.csr_matrix(_boundary_row(system, N))
    return sp.vstack([top, lower], format="csc")
