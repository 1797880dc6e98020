"""``det Delta`` of a ``3 x 3`` one-delay system in closed form: Newton in Python complex arithmetic and
vectorized samples for the count (:mod:`.fast`).

``Delta(z) = z I - A0 - e A1``, ``e = exp(-tau z)``, ``Delta' = I + tau e A1``.  With the cofactors
``C_ij`` of ``Delta``: ``f = det Delta = sum_j Delta_0j C_0j`` and ``f' = tr(adj(Delta) Delta') =
sum_ij C_ij Delta'_ij = sum_i C_ii + tau e sum_ij C_ij (A1)_ij`` (Jacobi's formula).

The relative residual is bounded from above without an SVD: ``sigma_min = |det| / (sigma_1 sigma_2)``
and ``sigma_1 sigma_2 = ||adj Delta||_2 >= ||adj Delta||_F / sqrt(3)`` (``adj Delta`` has rank at
most 3), so ``sigma_min <= sqrt(3) |det| / ||adj Delta||_F``; a root accepted on this bound
(``<= 1e-9`` of the scale of :func:`.newton.relative_residuals`) is accepted on the exact one.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from ..systems import DelaySystem

__all__ = ["newton_starts", "refine3", "terms3", "residual_bound", "sampled_delta", "jacobi_terms"]

_SQRT3 = math.sqrt(3.0)
# entry indices of the cofactor products of _cof: C_k = D[_P[k]] D[_Q[k]] - D[_P[k + 9]] D[_Q[k + 9]]
_P = np.array([4, 5, 3, 2, 0, 1, 1, 2, 0, 5, 3, 4, 1, 2, 0, 2, 0, 1])
_Q = np.array([8, 6, 7, 7, 8, 6, 5, 3, 4, 7, 8, 6, 8, 6, 7, 4, 5, 3])


def _cof(d):
    d0, d1, d2, d3, d4, d5, d6, d7, d8 = d
    return (d4 * d8 - d5 * d7, d5 * d6 - d3 * d8, d3 * d7 - d4 * d6,
            d2 * d7 - d1 * d8, d0 * d8 - d2 * d6, d1 * d6 - d0 * d7,
            d1 * d5 - d2 * d4, d2 * d3 - d0 * d5, d0 * d4 - d1 * d3)


def refine3(system: DelaySystem, lam0: list, real: list, tol: float, maxiter: int, norms):
    """Determinant Newton ``lam <- lam - f / f'`` of :func:`.newton.refine_roots_det` for ``n = 3``, one delay,
    start by start: three lists ``(lam, residual bound, converged)``.

    The stopping rule of :func:`.newton.refine_roots_det` (step at most ``tol max(1, |lam|)``, at
    most ``maxiter`` steps, real starts kept real); the residual is the upper bound of the module
    docstring (``inf`` on overflow); a start that did not converge reports the better of the start
    and the last iterate.

    Examples
    --------
    >>> s = DelaySystem(np.diag([-1.0, -2.0, 0.0]), [(np.diag([0.0, 0.0, -1.0]), 1.0)])
    >>> lam, res, ok = refine3(s, [-0.3 + 1.3j], [False], 1e-13, 30, (2.0, [1.0]))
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
        d[0] += z
        d[4] += z
        d[8] += z
        return e, d

    residual = residual_bound(entries, _cof, 3, _SQRT3, a0, ak0, tau)

    a0_, a1_, a2_, a3_, a4_, a5_, a6_, a7_, a8_ = a
    m0, m1, m2, m3, m4, m5, m6, m7, m8 = m
    mtau = -tau

    def step(z):  # entries and _cof written out (no lists: the hot loop)
        e = cmath.exp(mtau * z)
        d0, d1, d2 = z - a0_ - e * m0, -a1_ - e * m1, -a2_ - e * m2
        d3, d4, d5 = -a3_ - e * m3, z - a4_ - e * m4, -a5_ - e * m5
        d6, d7, d8 = -a6_ - e * m6, -a7_ - e * m7, z - a8_ - e * m8
        c0, c1, c2 = d4 * d8 - d5 * d7, d5 * d6 - d3 * d8, d3 * d7 - d4 * d6
        c3, c4, c5 = d2 * d7 - d1 * d8, d0 * d8 - d2 * d6, d1 * d6 - d0 * d7
        c6, c7, c8 = d1 * d5 - d2 * d4, d2 * d3 - d0 * d5, d0 * d4 - d1 * d3
        return -(d0 * c0 + d1 * c1 + d2 * c2) / (c0 + c4 + c8 + tau * e * (
            c0 * m0 + c1 * m1 + c2 * m2 + c3 * m3 + c4 * m4 + c5 * m5 + c6 * m6 + c7 * m7 + c8 * m8))

    return newton_starts(lam0, real, step, residual, tol, maxiter)


def newton_starts(lam0: list, real: list, step, residual, tol: float, maxiter: int):
    """Newton ``lam <- lam + step(lam)`` start by start: three lists ``(lam, residual(lam), converged)``.

    At most ``maxiter`` steps, converged when a step is at most ``tol max(1, |lam|)``, real starts
    kept real; an overflow, a zero derivative (``step`` raising) or a non-finite iterate ends the
    start; a start that did not converge reports the better of the start and the last iterate.
    Shared by :func:`refine3` and :func:`.four.refine4`.

    Examples
    --------
    >>> lam, res, ok = newton_starts([1.0 + 0j], [True], lambda z: -(z * z - 2) / (2 * z), abs, 1e-14, 20)
    >>> abs(lam[0] - 2 ** 0.5) < 1e-15, ok[0]
    (True, True)
    """
    out, res, conv = [], [], []
    for z0, on_axis in zip(lam0, real):
        lam, ok = z0, False
        for _ in range(maxiter):
            try:
                dz = step(lam)
            except (OverflowError, ZeroDivisionError):
                break
            new = lam + dz
            if on_axis:
                new = complex(new.real, 0.0)
            if not (cmath.isfinite(new) and cmath.isfinite(dz)):
                break
            lam = new
            ok = abs(dz) <= tol * max(1.0, abs(new))
            if ok:
                break
        r = residual(lam)
        if not ok:
            r0 = residual(z0)
            if not r < r0:
                lam, r = z0, r0
        out.append(lam)
        res.append(r)
        conv.append(ok)
    return out, res, conv


def terms3(system: DelaySystem, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``det Delta(z)`` and its derivative for ``n = 3``, one delay (vectorized; may overflow to inf/nan).

    Examples
    --------
    >>> s = DelaySystem([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -1.0]], [(0.3 * np.ones((3, 3)), 0.7)])
    >>> z = np.array([0.3 + 2.0j, -1.0 + 0.5j])
    >>> f, df = terms3(s, z)
    >>> bool(np.allclose(f, [np.linalg.det(s.char_matrix(x)) for x in z]))
    True
    >>> dz = 1e-6
    >>> bool(np.allclose(df, (terms3(s, z + dz)[0] - terms3(s, z - dz)[0]) / (2 * dz), rtol=1e-6))
    True
    """
    tau, m, e, D = sampled_delta(system, z)
    c = D[_P] * D[_Q]  # the nine cofactors, row-major: c[:9] - c[9:]
    c = c[:9] - c[9:]
    return jacobi_terms(D, c, m, e, tau)


def residual_bound(entries, cof, n: int, factor: float, a0: float, ak0: float, tau: float):
    """The residual function of :func:`newton_starts` for ``n = 3`` and ``n = 4``: ``factor |det| /
    ||adj Delta||_F`` (module docstring; ``factor = sqrt(n - 1)`` bounds ``sqrt(rank adj)``) over the scale
    ``|z| + ||A0|| + ||A1|| e^{-tau Re z}``; ``inf`` on overflow or a non-finite bound.

    ``entries(z) -> (e, d)`` gives the row-major entries of ``Delta(z)``, ``cof(d)`` its cofactors.

    Examples
    --------
    >>> r = residual_bound(lambda z: (0.0, [z, 0, 0, 0, z - 1, 0, 0, 0, z - 2]), _cof, 3, _SQRT3, 0.0, 0.0, 1.0)
    >>> r(1.0 + 0j), r(3.0 + 0j) > 0
    (0.0, True)
    """
    def residual(z):
        try:
            _, d = entries(z)
            c = cof(d)
            af = abs(sum(d[j] * c[j] for j in range(n)))
            fro = math.sqrt(sum(abs(x) ** 2 for x in c))
            scale = abs(z) + a0 + ak0 * math.exp(-z.real * tau)
        except OverflowError:
            return math.inf
        r = (factor * af / fro if fro > 0 else (0.0 if af == 0 else math.inf)) / max(scale, 1e-300)
        return r if math.isfinite(r) else math.inf

    return residual


def sampled_delta(system: DelaySystem, z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """``(tau, A1 row-major, e = exp(-tau z), D)``: ``D[k]`` the row-major entry ``k`` of ``Delta(z)`` at every
    sample (shape ``(n * n, len(z))``), for :func:`terms3` and :func:`.four.terms4` (one delay)."""
    n = system.n
    tau = system.delays[0]
    m = system.matrices[0].reshape(-1)
    e = np.exp(z * -tau)
    D = np.multiply.outer(-m, e)
    D -= system.A0.reshape(-1)[:, None]
    D[::n + 1] += z
    return tau, m, e, D


def jacobi_terms(D: np.ndarray, c: np.ndarray, m: np.ndarray, e: np.ndarray, tau: float):
    """``(f, f')`` from the sampled entries ``D`` and cofactors ``c`` (row-major, shape ``(n * n, len(z))``):
    ``f = sum_j D_0j C_0j`` and Jacobi's ``f' = sum_i C_ii + tau e sum_ij C_ij (A1)_ij`` (module docstring)."""
    n = int(round(len(c) ** 0.5))
    f = (D[:n] * c[:n]).sum(axis=0)
    df = (m[:, None] * c).sum(axis=0)  # (not m @ c: a BLAS call may wake OpenBLAS threads, CPU time)
    df *= e
    df *= tau
    df += c[::n + 1].sum(axis=0)
    return f, df
