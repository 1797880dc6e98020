"""``det Delta`` and its derivative in closed form for ``n <= 2`` (any delays) and one-delay systems
(vectorized samples of the count of :mod:`.fast`).

``det(lam I - M) = lam^2 - lam tr M + det M`` for a ``2 x 2`` ``M = A0 + sum_k e_k A_k``; the one-delay
``n = 3, 4`` forms are the cofactors of :mod:`.three` and :mod:`.four`.
"""

from __future__ import annotations

import numpy as np

from ..systems import DelaySystem
from .four import terms4
from .three import terms3

__all__ = ["det_coefficients", "det_terms", "terms_one_delay"]


def det_coefficients(system: DelaySystem) -> tuple[np.ndarray, np.ndarray]:
    """``det Delta(lam) = sum_j p_j(lam) exp(-s_j lam)`` for ``n <= 2``: the exponents ``s`` and a matrix ``C``.

    ``det(lam I - M) = lam^2 - lam tr M + det M`` with ``M = A0 + sum_k e_k A_k``,
    ``e_k = exp(-lam tau_k)``: ``tr M = t0 + sum t_k e_k`` and ``det M = d0 + sum_k
    B(A0, A_k) e_k + sum_{k <= l} q_kl e_k e_l`` (``B(X, Y) = X00 Y11 + X11 Y00 - X01 Y10 -
    X10 Y01``, ``q_kk = det A_k``, ``q_kl = B(A_k, A_l)``), so the exponents are ``0``, the
    ``tau_k`` and the ``tau_k + tau_l``.  Column ``a`` of ``C`` (``a = 0 .. n``) holds the
    coefficients of ``lam^a`` in the ``p_j`` and column ``n + 1 + a`` those of ``lam^a`` in the
    ``p_j`` of ``d det Delta / d lam`` (``d/dlam lam^a e^{-s lam} = (a lam^{a-1} - s lam^a) e^{-s lam}``).
    """
    n, taus = system.n, list(system.delays)
    a = system.A0.reshape(-1).tolist()
    mats = [A.reshape(-1).tolist() for A in system.matrices]
    if n == 1:
        expo = [0.0] + taus
        P = [[-a[0], 1.0]] + [[-m[0], 0.0] for m in mats]
    else:
        def bil(x, y):
            return x[0] * y[3] + x[3] * y[0] - x[1] * y[2] - x[2] * y[1]

        expo = [0.0] + taus
        P = [[a[0] * a[3] - a[1] * a[2], -(a[0] + a[3]), 1.0]]
        P += [[bil(a, m), -(m[0] + m[3]), 0.0] for m in mats]
        for i in range(len(mats)):
            for j in range(i, len(mats)):
                expo.append(taus[i] + taus[j])
                P.append([bil(mats[i], mats[j]) * (0.5 if i == j else 1.0), 0.0, 0.0])
    rows = [p + [a * p[a] - e * p[a - 1] for a in range(1, n + 1)] + [-e * p[n]] for p, e in zip(P, expo)]
    return np.array([-e for e in expo]), np.array(rows, dtype=complex)


def det_terms(coef: tuple, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``det Delta(z)`` and its derivative from :func:`det_coefficients` (vectorized; may overflow to inf/nan).

    Examples
    --------
    >>> s = DelaySystem([[0.0, 1.0], [-2.0, -1.0]], [([[0.0, 0.0], [0.5, 0.3]], 1.0)])
    >>> z = np.array([0.3 + 2.0j])
    >>> f, df = det_terms(det_coefficients(s), z)
    >>> bool(np.isclose(f[0], np.linalg.det(s.char_matrix(z[0]))))
    True
    """
    ns, C = coef
    R = np.exp(z[:, None] * ns) @ C
    if C.shape[1] == 4:  # n = 1: p(lam) = c0 + c1 lam
        return R[:, 0] + z * R[:, 1], R[:, 2] + z * R[:, 3]
    return R[:, 0] + z * (R[:, 1] + z * R[:, 2]), R[:, 3] + z * (R[:, 4] + z * R[:, 5])


def terms_one_delay(system: DelaySystem, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``det Delta(z)`` and its derivative for one delay (closed forms; may overflow to inf/nan).

    Examples
    --------
    >>> s = DelaySystem([[0.0, 1.0], [-2.0, -1.0]], [([[0.0, 0.0], [0.5, 0.3]], 1.0)])
    >>> z = np.array([0.3 + 2.0j, -1.0 + 0.5j])
    >>> f, df = terms_one_delay(s, z)
    >>> bool(np.allclose(f, [np.linalg.det(s.char_matrix(x)) for x in z]))
    True
    """
    tau = system.delays[0]
    if system.n == 3:  # cofactors
        return terms3(system, z)
    if system.n == 4:
        return terms4(system, z)
    if system.n == 1:  # z - a - m e, 1 + tau m e
        c = np.array([-tau, float(system.matrices[0][0, 0]), float(system.A0[0, 0]), 1.0], dtype=complex)
        me = np.exp(z * c[0, ...])
        me *= c[1, ...]
        f = z - c[2, ...]
        f -= me
        me *= -c[0, ...]
        me += c[3, ...]
        return f, me
    (a0, a1), (a2, a3) = system.A0.tolist()
    (m0, m1), (m2, m3) = system.matrices[0].tolist()
    # det = z (z - t0) + d0 + e w, w = b - t1 z + q e; d/dz = 2 z - t0 - e (t1 + tau (w + q e)); the
    # constants as complex 0-d arrays (an operation with a Python scalar costs about twice as much)
    c = np.array([-tau, a0 + a3, m0 + m3, a0 * a3 - a1 * a2, a0 * m3 + a3 * m0 - a1 * m2 - a2 * m1,
                  m0 * m3 - m1 * m2, tau], dtype=complex)
    mtau, t0, t1, d0, b, q, tau_ = c[0, ...], c[1, ...], c[2, ...], c[3, ...], c[4, ...], c[5, ...], c[6, ...]
    e = np.exp(z * mtau)
    w = z * t1
    np.subtract(b, w, out=w)
    qe = e * q
    w += qe
    zt = z - t0
    f = zt * z
    f += d0
    df = e * w  # (e w, then the derivative's bracket in place)
    f += df
    np.add(w, qe, out=df)
    df *= tau_
    df += t1
    df *= e
    np.subtract(zt, df, out=df)
    df += z
    return f, df
