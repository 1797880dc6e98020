"""``det Delta`` of a ``4 x 4`` one-delay system in closed form (the ``n = 4`` analogue of :mod:`.three`).

The cofactors ``C_ij`` from the twelve ``2 x 2`` minors of rows ``(0, 1)`` and ``(2, 3)``: the
``3 x 3`` minor that drops row ``i`` and column ``j`` is expanded along the row paired with ``i``
(``1 - i`` or ``5 - i``) against the minors of the other pair.  ``f = det Delta = sum_j Delta_0j
C_0j``, ``f' = sum_i C_ii + tau e sum_ij C_ij (A1)_ij`` (Jacobi), ``e = exp(-tau z)``.  The residual
bound: ``sigma_min = |det| / ||adj Delta||_2 <= 2 |det| / ||adj Delta||_F`` (``adj Delta`` has rank
at most 4), so a root accepted on it is accepted on the exact residual.
"""

from __future__ import annotations

import cmath
from itertools import combinations
from operator import mul

import numpy as np

from ..systems import DelaySystem
from .three import jacobi_terms, newton_starts, residual_bound, sampled_delta

__all__ = ["refine4", "terms4"]

_PAIRS = list(combinations(range(4), 2))  # column pairs of the 2 x 2 minors


def _tables():
    # minors: k < 6 rows (0, 1), k >= 6 rows (2, 3), columns _PAIRS[k % 6]
    P, Q, R, S = [], [], [], []
    for rows in ((0, 1), (2, 3)):
        for a, b in _PAIRS:
            P.append(4 * rows[0] + a)
            Q.append(4 * rows[1] + b)
            R.append(4 * rows[0] + b)
            S.append(4 * rows[1] + a)
    E, K, G = [], [], []  # per cofactor (row-major) and term t: entry, minor, sign
    for i in range(4):
        for j in range(4):
            cols = [c for c in range(4) if c != j]
            r, base = (1 - i, 6) if i < 2 else (5 - i, 0)
            pos = sorted([c for c in range(4) if c != i]).index(r)  # position of row r in the 3 x 3
            e, k, g = [], [], []
            for t, c in enumerate(cols):
                rest = tuple(x for x in cols if x != c)
                e.append(4 * r + c)
                k.append(base + _PAIRS.index(rest))
                g.append((-1) ** (pos + t) * (-1) ** (i + j))
            E.append(e)
            K.append(k)
            G.append(g)
    return (np.array(P), np.array(Q), np.array(R), np.array(S), np.array(E).T.copy(), np.array(K).T.copy(),
            np.array(G, dtype=float).T.copy())


_P, _Q, _R, _S, _E, _K, _G = _tables()


def _cof(d):
    """The 16 cofactors ``C_ij`` (row-major) of the row-major ``4 x 4`` ``d``: the minors of rows (0, 1)
    and (2, 3) (``m0 .. m11``), then each cofactor along the paired row (unrolled from the tables)."""
    d0, d1, d2, d3, d4, d5, d6, d7, d8, d9, d10, d11, d12, d13, d14, d15 = d
    m0 = d0 * d5 - d1 * d4
    m1 = d0 * d6 - d2 * d4
    m2 = d0 * d7 - d3 * d4
    m3 = d1 * d6 - d2 * d5
    m4 = d1 * d7 - d3 * d5
    m5 = d2 * d7 - d3 * d6
    m6 = d8 * d13 - d9 * d12
    m7 = d8 * d14 - d10 * d12
    m8 = d8 * d15 - d11 * d12
    m9 = d9 * d14 - d10 * d13
    m10 = d9 * d15 - d11 * d13
    m11 = d10 * d15 - d11 * d14
    return (d5 * m11 - d6 * m10 + d7 * m9,
            -d4 * m11 + d6 * m8 - d7 * m7,
            d4 * m10 - d5 * m8 + d7 * m6,
            -d4 * m9 + d5 * m7 - d6 * m6,
            -d1 * m11 + d2 * m10 - d3 * m9,
            d0 * m11 - d2 * m8 + d3 * m7,
            -d0 * m10 + d1 * m8 - d3 * m6,
            d0 * m9 - d1 * m7 + d2 * m6,
            d13 * m5 - d14 * m4 + d15 * m3,
            -d12 * m5 + d14 * m2 - d15 * m1,
            d12 * m4 - d13 * m2 + d15 * m0,
            -d12 * m3 + d13 * m1 - d14 * m0,
            -d9 * m5 + d10 * m4 - d11 * m3,
            d8 * m5 - d10 * m2 + d11 * m1,
            -d8 * m4 + d9 * m2 - d11 * m0,
            d8 * m3 - d9 * m1 + d10 * m0)


def refine4(system: DelaySystem, lam0: list, real: list, tol: float, maxiter: int, norms):
    """:func:`.three.refine3` for ``n = 4`` (the same steps, stops and residual bound, with ``2`` for ``sqrt(3)``).

    Examples
    --------
    >>> s = DelaySystem(np.diag([-1.0, -2.0, -3.0, 0.0]), [(np.diag([0.0, 0.0, 0.0, -1.0]), 1.0)])
    >>> lam, res, ok = refine4(s, [-0.3 + 1.3j], [False], 1e-13, 30, (3.0, [1.0]))
    >>> round(lam[0].real, 6), round(lam[0].imag, 6), ok[0], res[0] < 1e-14
    (-0.318132, 1.337236, True, True)
    """
    a = system.A0.reshape(-1).tolist()
    m = system.matrices[0].reshape(-1).tolist()
    tau = system.delays[0]
    a0, ak0 = float(norms[0]), float(np.asarray(norms[1], dtype=float).reshape(-1)[0])

    def entries(z):
        e = cmath.exp(-tau * z)
        d = [-x - e * y for x, y in zip(a, m)]
        for k in (0, 5, 10, 15):
            d[k] += z
        return e, d

    residual = residual_bound(entries, _cof, 4, 2.0, a0, ak0, tau)

    def step(z):
        e, d = entries(z)
        c = _cof(d)
        return -(d[0] * c[0] + d[1] * c[1] + d[2] * c[2] + d[3] * c[3]) / (
            c[0] + c[5] + c[10] + c[15] + tau * e * sum(map(mul, c, m)))

    return newton_starts(lam0, real, step, residual, tol, maxiter)


def terms4(system: DelaySystem, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``det Delta(z)`` and its derivative for ``n = 4``, one delay (vectorized; may overflow to inf/nan).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> s = DelaySystem(rng.standard_normal((4, 4)), [(rng.standard_normal((4, 4)), 0.7)])
    >>> z = np.array([0.3 + 2.0j, -1.0 + 0.5j])
    >>> f, df = terms4(s, z)
    >>> bool(np.allclose(f, [np.linalg.det(s.char_matrix(x)) for x in z]))
    True
    >>> dz = 1e-6
    >>> bool(np.allclose(df, (terms4(s, z + dz)[0] - terms4(s, z - dz)[0]) / (2 * dz), rtol=1e-6))
    True
    """
    tau, m, e, D = sampled_delta(system, z)
    mn = D[_P] * D[_Q]
    mn -= D[_R] * D[_S]
    c = _G[0][:, None] * D[_E[0]] * mn[_K[0]]
    c += _G[1][:, None] * D[_E[1]] * mn[_K[1]]
    c += _G[2][:, None] * D[_E[2]] * mn[_K[2]]
    return jacobi_terms(D, c, m, e, tau)
