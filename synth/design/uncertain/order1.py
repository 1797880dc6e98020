"""Order-1 controllers searched in closed-loop coefficient space (SLSQP) -- a cross-check of CasADi.

For ``z' = a z + Bc x, u = z + Dc x`` (``Cc = 1`` without loss of
generality) write ``theta = (a, alpha, beta)`` with ``Dc = alpha`` and
``Bc = beta + a alpha``.  Then the closed-loop characteristic polynomial is

    chi(s, r) = (s - a) det(sI - A(r)) - (alpha s + beta) adj(sI - A(r)) b(r),

which is *affine* in ``theta`` at fixed ``r``: ``coeffs = c(r) + G(r) theta``
(read off :func:`synth.uncertain_closed_loop` at ``theta = 0`` and the unit
vectors).  :func:`order1_search` maximizes ``R`` subject to the
Lienard-Chipart conditions (normalized by the coefficient size) at sampled
``r = R s_j`` with SLSQP from seeded starts over a wide range of scales,
and keeps the controller with the best Lemma 2.1 bound.  Different
parametrization, solver and starts than :mod:`.dynamic`, same verifier.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..._validate import as_scalar
from ...controllers import DynamicController, uncertain_closed_loop
from ...errors import DimensionError, InvalidValueError
from .common import symmetric, verified_bound

__all__ = ["Order1Result", "controller_from_theta", "order1_search"]


def controller_from_theta(theta, n: int) -> DynamicController:
    """``theta = (a, alpha (n), beta (n))`` -> ``Ac = a, Bc = beta + a alpha, Cc = 1, Dc = alpha``.

    Examples
    --------
    >>> controller_from_theta([-1.0, 2.0, 3.0, 0.5, 0.5], 2).Bc.tolist()
    [[-1.5, -2.5]]
    """
    th = np.asarray(theta, dtype=float)
    a, alpha, beta = th[0], th[1:1 + n], th[1 + n:1 + 2 * n]
    return DynamicController(Ac=[[a]], Bc=[beta + a * alpha], Cc=[[1.0]], Dc=[alpha])


def _affine(plant, r):
    n = plant.n

    def coeffs(th):
        M0, M1 = uncertain_closed_loop(plant, controller_from_theta(th, n))
        return np.poly(M0 + r * M1)[1:].real

    c = coeffs(np.zeros(2 * n + 1))
    G = np.column_stack([coeffs(e) - c for e in np.eye(2 * n + 1)])
    return c, G


def _hurwitz_margins(coef: np.ndarray) -> np.ndarray:
    """Lienard-Chipart quantities of ``s^N + coef[0] s^(N-1) + ...`` (all > 0 iff Hurwitz).

    Coefficients raw; each Hurwitz determinant ``Delta_k`` divided by ``(1 + max|coef|)^(k - 1)``.

    Examples
    --------
    >>> bool(np.all(_hurwitz_margins(np.poly([-1.0, -2.0, -3.0])[1:]) > 0))
    True
    """
    N = coef.size
    a = np.r_[1.0, coef]
    H = np.zeros((N, N))
    for i in range(N):
        for j in range(N):
            k = 2 * (j + 1) - (i + 1)
            H[i, j] = a[k] if 0 <= k <= N else 0.0
    scale = 1.0 + np.max(np.abs(coef))
    dets = [np.linalg.det(H[:k, :k]) / scale ** (k - 1) for k in range(N - 1, 1, -2)]
    return np.r_[coef, dets]


@dataclass(frozen=True)
class Order1Result:
    """Best order-1 controller of :func:`order1_search`.

    Attributes
    ----------
    success : bool
    controller : DynamicController or None
    r_min, r_max, symmetric_bound : float
        Lemma 2.1 (independent verifier).
    values : tuple of float
        Verified symmetric bound of every converged start.
    seconds : float
    """

    success: bool
    controller: DynamicController | None
    r_min: float
    r_max: float
    symmetric_bound: float
    values: tuple
    seconds: float


def order1_search(plant, *, starts: int = 60, seed: int = 0, coef_bound: float = 1e5, n_points: int = 61,
                  max_scale: float = 4.5, maxiter: int = 1000) -> Order1Result:
    """Maximize the symmetric bound over order-1 controllers in coefficient space.

    Parameters
    ----------
    plant : UncertainPlant
        Single-input.
    starts : int
        SLSQP starts, ``theta ~ 10^U(0, max_scale) N(0, 1)`` (``default_rng(seed)``).
    coef_bound : float
        Box on ``theta``.
    n_points : int
        Sampled ``s_j in [-1, 1]``.
    maxiter : int
        SLSQP iterations per start.

    Raises
    ------
    DimensionError
        The plant has more than one input.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> res = order1_search(p, starts=4, coef_bound=100.0)
    >>> res.success, res.symmetric_bound <= 1.0 + 1e-9
    (True, True)
    """
    if plant.m != 1:
        raise DimensionError(f"order1_search needs a single-input plant; got m={plant.m}")
    if not isinstance(starts, int) or starts < 1:
        raise InvalidValueError(f"starts must be a positive integer; got {starts!r}")
    coef_bound = as_scalar("coef_bound", coef_bound, positive=True)
    t0 = time.perf_counter()
    n = plant.n
    s_pts = np.linspace(-1.0, 1.0, n_points)
    # chi is affine in r too only when dA = 0; evaluate the affine maps per sampled r lazily via R
    def cons(v):
        th, R = v[:-1], v[-1]
        out = []
        for s in s_pts:
            c, G = _affine(plant, R * s)
            out.append(_hurwitz_margins(c + G @ th))
        return np.concatenate(out)

    if not np.any(plant.dA):      # exact shortcut: coefficients are affine in r as well
        c_m, G_m = _affine(plant, -1.0)
        c_p, G_p = _affine(plant, 1.0)
        c_0, G_0 = _affine(plant, 0.0)

        def cons(v):  # noqa: F811 - faster equivalent
            th, R = v[:-1], v[-1]
            base, slope = c_0 + G_0 @ th, 0.5 * ((c_p + G_p @ th) - (c_m + G_m @ th))
            return np.concatenate([_hurwitz_margins(base + R * s * slope) for s in s_pts])

    rng = np.random.default_rng(seed)
    best, values = None, []
    bounds = [(-coef_bound, coef_bound)] * (2 * n + 1) + [(0.0, 100.0)]
    for _ in range(starts):
        x0 = np.r_[rng.standard_normal(2 * n + 1) * 10 ** rng.uniform(0, max_scale), rng.uniform(0.1, 2.0)]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = minimize(lambda v: -v[-1], x0, constraints=[{"type": "ineq", "fun": cons}], bounds=bounds,
                           method="SLSQP", options={"maxiter": maxiter})
        if not np.all(np.isfinite(res.x)):
            continue
        ctrl = controller_from_theta(res.x[:-1], n)
        b = verified_bound(plant, ctrl)
        v = symmetric(b)
        values.append(v)
        if b is not None and (best is None or v > best[0]):
            best = (v, ctrl, b)
    if best is None:
        return Order1Result(False, None, float("nan"), float("nan"), 0.0, tuple(values), time.perf_counter() - t0)
    return Order1Result(True, best[1], float(best[2][0]), float(best[2][1]), best[0], tuple(values),
                        time.perf_counter() - t0)
