"""Spectral (Chebyshev) collocation of the infinitesimal generator.

Breda, Maset & Vermiglio, SIAM J. Sci. Comput. 27 (2005): the generator of
``x' = A0 x + sum_k A_k x(t - tau_k)`` acting on ``C([-tau_max, 0], R^n)`` is
discretised on the ``N + 1`` Chebyshev extremal points of ``[-tau_max, 0]``.
Its eigenvalues approximate the characteristic roots; they are accurate for
roots of moderate modulus and are refined by Newton (:mod:`.newton`).
"""

from __future__ import annotations

import numpy as np

from ..systems import DelaySystem

__all__ = ["chebyshev_nodes", "generator_matrix"]


def chebyshev_nodes(N: int, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev extremal nodes on ``[-tau, 0]`` and the differentiation matrix.

    Returns ``theta`` (``theta[0] = 0``, ``theta[N] = -tau``) and ``D`` with
    ``(D f)(theta_i) ~ f'(theta_i)``.
    """
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)  # 1 .. -1
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c = c * (-1.0) ** j
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(N + 1))
    D = D - np.diag(D.sum(axis=1))
    theta = tau / 2.0 * (x - 1.0)
    return theta, D * (2.0 / tau)


def _barycentric_row(theta: np.ndarray, t: float) -> np.ndarray:
    """Lagrange basis on the nodes ``theta`` evaluated at ``t`` (barycentric)."""
    N = theta.size - 1
    hit = np.isclose(theta, t, rtol=0.0, atol=1e-14 * max(1.0, abs(theta[-1])))
    if hit.any():
        row = np.zeros(N + 1)
        row[np.argmax(hit)] = 1.0
        return row
    w = (-1.0) ** np.arange(N + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    q = w / (t - theta)
    return q / q.sum()


def generator_matrix(system: DelaySystem, N: int) -> np.ndarray:
    """Dense collocation matrix of size ``n (N + 1)`` for ``system``.

    Block row 0 is the boundary condition ``u'(0) = A0 u(0) + sum A_k u(-tau_k)``;
    block rows ``1..N`` are ``u'(theta_i) = sum_j D_ij u(theta_j)``.
    """
    n = system.n
    if not system.delays:
        return np.array(system.A0, dtype=float)
    theta, D = chebyshev_nodes(N, system.tau_max)
    M = np.kron(D, np.eye(n))
    M[:n, :] = 0.0
    M[:n, :n] = system.A0
    for Ak, tk in zip(system.matrices, system.delays):
        row = _barycentric_row(theta, -tk)
        M[:n, :] += np.kron(row[None, :], Ak)
    return M
