"""Upper bounds on the tolerable uncertainty of *any* controller of a given order.

For a single-input plant ``x' = A(r) x + B(r) u`` and a dynamic controller of
order ``nc`` with transfer row ``C(s) = N(s) / a(s)`` (``a`` monic of degree
``nc``, ``N`` a row of polynomials of degree ``<= nc``; every such pair is
realised by a :class:`~synth.DynamicController` in observable canonical form),
the closed-loop characteristic polynomial is::

    chi(s, r) = a(s) det(sI - A(r)) - N(s) adj(sI - A(r)) B(r)

which is *affine in the coefficients of (a, N)* for each fixed ``r``.  A
Hurwitz polynomial has positive coefficients, so if no ``(a, N)`` keeps every
coefficient of ``chi(., r)`` positive at the points ``r in [-R, R]`` sampled,
no controller of order ``nc`` tolerates ``|r| < R``.  That is a linear
programme; bisection on ``R`` gives an upper bound :func:`order_limit` on
the symmetric bound of every order-``nc`` controller (``nc = 0``: static).

It is only a necessary condition (coefficient positivity, not the Hurwitz
determinants), so it bounds from above; the verified designs bound from below.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ..._validate import as_scalar
from ...controllers import DynamicController, StaticGain
from ...errors import DimensionError, InvalidValueError
from ...systems import UncertainPlant

__all__ = ["OrderLimit", "closed_loop_polynomial", "canonical_controller", "order_limit"]


def _adjugate_times_b(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(chi, W)``: ``det(sI - A)`` (highest power first) and ``adj(sI - A) b``.

    ``W`` has shape ``(n, n)``: row ``k`` holds the coefficient of ``s^(n-1-k)``
    (Faddeev-LeVerrier: ``adj(sI - A) = sum_k s^(n-1-k) N_k``,
    ``N_0 = I``, ``N_k = A N_(k-1) + c_k I``).
    """
    n = A.shape[0]
    c = np.poly(A).real
    Nk = np.eye(n)
    rows = [Nk @ b]
    for k in range(1, n):
        Nk = A @ Nk + c[k] * np.eye(n)
        rows.append(Nk @ b)
    return c, np.array(rows)


def _coefficient_map(plant: UncertainPlant, order: int, r: float) -> tuple[np.ndarray, np.ndarray]:
    """``(c0, G)`` with ``chi(., r)`` coefficients (below the leading 1) ``= c0 + G theta``.

    ``theta = (a_(nc-1), ..., a_0, nu_nc, ..., nu_0)`` where ``a(s) = s^nc +
    sum a_i s^i`` and ``N(s) = sum_i nu_i s^i`` (``nu_i`` in R^n).
    """
    A, B = plant.at(r)
    n = plant.n
    chi, W = _adjugate_times_b(A, B[:, 0])  # W[k] = coeff of s^(n-1-k), vector in R^n
    deg = n + order
    size = deg + 1
    # constant part: s^nc * chi(s)
    const = np.zeros(size)
    const[: n + 1] = chi
    cols = []
    for i in range(order - 1, -1, -1):  # a_i s^i * chi(s)
        col = np.zeros(size)
        shift = order - i
        col[shift: shift + n + 1] = chi
        cols.append(col)
    for i in range(order, -1, -1):  # nu_i (component j) s^i * W_j(s), with a minus sign
        for j in range(n):
            col = np.zeros(size)
            prod = np.zeros(n + i)  # s^i * W_j(s): degree n-1+i, highest power first
            prod[:n] = W[:, j]
            col[size - len(prod):] -= prod
            cols.append(col)
    G = np.column_stack(cols) if cols else np.zeros((size, 0))
    return const[1:], G[1:]


def closed_loop_polynomial(plant: UncertainPlant, order: int, theta, r: float) -> np.ndarray:
    """Monic ``chi(s, r)`` (highest power first) for the parameters ``theta``."""
    c0, G = _coefficient_map(plant, order, r)
    return np.r_[1.0, c0 + G @ np.asarray(theta, dtype=float)]


def canonical_controller(plant: UncertainPlant, order: int, theta):
    """Realise ``C(s) = N(s)/a(s)`` (parameters ``theta``) as a controller.

    Order 0 gives a :class:`~synth.StaticGain` ``K = nu_0``; order ``nc >= 1``
    an observable-canonical :class:`~synth.DynamicController`.
    """
    n = plant.n
    theta = np.asarray(theta, dtype=float)
    a_low = theta[:order]  # a_(nc-1) .. a_0
    nu = theta[order:].reshape(order + 1, n)  # nu_nc .. nu_0
    if order == 0:
        return StaticGain(nu[0][None, :])
    Dc = nu[0][None, :]
    a_full = np.r_[1.0, a_low]  # highest first
    # N'(s) = N(s) - Dc a(s): degree <= nc - 1, coefficients of s^(nc-1) .. s^0
    Nprime = nu[1:] - np.outer(a_full[1:], Dc[0])
    Ac = np.zeros((order, order))
    Ac[:, -1] = -a_full[1:][::-1]
    Ac[1:, :-1] = np.eye(order - 1)
    Bc = Nprime[::-1]  # rows for s^0 .. s^(nc-1)
    Cc = np.zeros((1, order))
    Cc[0, -1] = 1.0
    return DynamicController(Ac=Ac, Bc=Bc, Cc=Cc, Dc=Dc)


@dataclass(frozen=True)
class OrderLimit:
    """Upper bound on the symmetric tolerable bound of order-``nc`` controllers.

    Attributes
    ----------
    order : int
    bound : float
        No controller of this order keeps every closed-loop coefficient
        positive on ``[-R, R]`` for ``R > bound`` (``inf``: none found up to ``r_hi``).
    r_points : int
        Points of ``[-R, R]`` at which positivity is imposed.
    theta : ndarray
        LP solution just below ``bound`` (positive coefficients; not
        necessarily Hurwitz).
    """

    order: int
    bound: float
    r_points: int
    theta: np.ndarray


def _feasible(plant, order, R, r_points, theta_max):
    rows_c, rows_G = [], []
    for r in np.linspace(-R, R, r_points):
        c0, G = _coefficient_map(plant, order, r)
        rows_c.append(c0)
        rows_G.append(G)
    c0 = np.concatenate(rows_c)
    G = np.vstack(rows_G)
    scale = np.maximum(1.0, np.abs(np.column_stack([c0, G])).max(axis=1))
    nv = G.shape[1]
    # maximize t s.t. c0 + G theta >= t (scaled), t <= 1, |theta| <= theta_max
    A_ub = np.column_stack([-G / scale[:, None], np.ones(len(c0))])
    res = linprog(np.r_[np.zeros(nv), -1.0], A_ub=A_ub, b_ub=c0 / scale,
                  bounds=[(-theta_max, theta_max)] * nv + [(None, 1.0)], method="highs")
    if res.status != 0:
        raise InvalidValueError(f"order_limit: LP failed ({res.message})")
    return float(res.x[-1]) > 1e-12, res.x[:nv]


def order_limit(plant: UncertainPlant, order: int, *, r_hi: float = 100.0, rtol: float = 1e-8,
                r_points: int = 9, theta_max: float = 1e9) -> OrderLimit:
    """Upper bound on ``R`` such that some order-``order`` controller tolerates ``|r| < R``.

    Parameters
    ----------
    plant : UncertainPlant
        Single input (``m = 1``).
    order : int
        Controller order ``nc >= 0`` (0: static).
    r_hi : float
        Largest ``R`` tried.
    rtol : float
        Relative tolerance of the bisection.
    r_points : int
        Points of ``[-R, R]`` where coefficient positivity is imposed (>= 2;
        for uncertainty entering affinely the end points already decide).
    theta_max : float
        Box on the polynomial coefficients (keeps the LP bounded).

    Examples
    --------
    Example 2.1: no static gain beyond 1 (Remark 2.1), no first-order
    controller beyond 2:

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> round(order_limit(p, 0).bound, 6), round(order_limit(p, 1).bound, 6)
    (1.0, 2.0)
    """
    if plant.m != 1:
        raise DimensionError(f"order_limit needs a single-input plant; got m={plant.m}")
    if int(order) != order or order < 0:
        raise InvalidValueError(f"order must be a non-negative integer; got {order!r}")
    order = int(order)
    r_hi = as_scalar("r_hi", r_hi, positive=True)
    ok, theta = _feasible(plant, order, r_hi, r_points, theta_max)
    if ok:
        return OrderLimit(order, float("inf"), r_points, theta)
    lo, hi, best = 0.0, r_hi, None
    while hi - lo > rtol * max(1.0, hi):
        mid = 0.5 * (lo + hi)
        ok, th = _feasible(plant, order, mid, r_points, theta_max)
        if ok:
            lo, best = mid, th
        else:
            hi = mid
    return OrderLimit(order, hi, r_points, best if best is not None else np.zeros(0))
