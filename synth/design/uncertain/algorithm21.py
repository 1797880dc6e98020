"""Algorithm 2.1 and Remark 2.1 of the thesis, and an LP check of the static limit.

The thesis's class (2.4) is ``x' = A x + (b + r e1) u`` with ``A = [[a1, a2],
[a3, a4]]``, ``b = (b1, b2)``.  Algorithm 2.1 lists when "the method of
contradiction" applies:

1. ``trace(A) = det(A)``;
2. ``a4 = +1``;
3. ``a2 != (a4 + 1) / (a4 - 1 - a3 (a4 + 1))``;
4. ``a1 = (a4 + a2 a3) / (a4 - 1)`` and ``b2 = 2 a3 b1 / ((a1 - 1)(a4 + 1) - a2 a3)``;

and Remark 2.1 gives the static bound ``|r| < (b1 (a4 - 1) - a2 b2) / (1 + a4)``.
Condition 2 makes condition 4 divide by zero, and both thesis examples have
``a4 != 1`` (Example 2.1: ``a4 = 2``; Example 2.2: ``a4 = 3``), so the
conditions are evaluated one by one and reported separately.  Both examples
have ``a1 = 1``, and (2.11) gives ``r = b1`` exactly when ``a1 = 1``: the
likely reading of condition 2 is a typo for ``a1 = +1``.  The algorithm is
also evaluated under that reading (``conditions["2_a1_eq_1"]``,
``applies_typo_reading``).

Independently of the thesis's algebra, :func:`static_limit_lp` decides, for a
single-input plant, whether some static gain makes every characteristic
polynomial coefficient of ``A(r) + B(r) K`` positive at ``r = -R`` and
``r = +R`` simultaneously.  For ``u = K x`` with one input these coefficients
are affine in ``K`` at fixed ``r`` (a rank-one update), so this is a linear
program.  Positive coefficients at both ends are *necessary* for robust
stability on ``[-R, R]``; an infeasible LP (with its Farkas multipliers)
proves that no static gain tolerates ``|r| <= R``.  For ``n = 2`` with the
uncertainty in ``B`` only, the coefficients are also affine in ``r`` and the
test is *exact*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ..._validate import as_scalar
from ...controllers import StaticGain, uncertain_closed_loop
from ...errors import DimensionError, InvalidValueError
from ...systems import UncertainPlant

__all__ = ["Algorithm21Result", "algorithm21", "StaticLimitLP", "static_limit_lp",
           "char_coefficients_affine", "static_supremum_lp", "farkas_certificate"]


@dataclass(frozen=True)
class Algorithm21Result:
    """Conditions of Algorithm 2.1 and the Remark 2.1 bound.

    Attributes
    ----------
    conditions : dict
        ``{"1_trace_eq_det", "2_a4_eq_1", "3_a2_excluded", "4a_a1", "4b_b2"}`` -> bool
        (``None`` where the formula divides by zero).
    applies : bool
        All conditions hold (the thesis's literal reading).
    applies_except_a4 : bool
        Conditions 1, 3 and 4 hold (condition 2 ignored).
    applies_typo_reading : bool
        Conditions 1, 3 and 4 hold and ``a1 = +1`` (condition 2 read as a typo
        for ``a1 = +1``, the value for which (2.11) gives ``r = b1``).
    remark_bound : float
        ``|(b1 (a4 - 1) - a2 b2) / (1 + a4)|`` (``nan`` if ``a4 = -1``).
    coefficients : dict
        ``a1..a4, b1, b2``.
    """

    conditions: dict
    applies: bool
    applies_except_a4: bool
    remark_bound: float
    coefficients: dict
    applies_typo_reading: bool = False


def _close(x, y, tol):
    return bool(abs(x - y) <= tol * max(1.0, abs(x), abs(y)))


def algorithm21(plant: UncertainPlant, *, tol: float = 1e-9) -> Algorithm21Result:
    """Evaluate Algorithm 2.1 and Remark 2.1 for a plant of the class (2.4).

    Parameters
    ----------
    plant : UncertainPlant
        Second-order, single-input, ``dA = 0`` and ``dB = (1, 0)^T``.
    tol : float
        Relative tolerance of the equalities.

    Raises
    ------
    DimensionError
        The plant is not 2-state single-input.
    InvalidValueError
        The uncertainty is not ``dB = e1`` with ``dA = 0``.

    Examples
    --------
    Example 2.1: every condition except ``a4 = 1`` holds; the bound is 1.

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> res = algorithm21(p)
    >>> res.applies, res.applies_except_a4, res.applies_typo_reading, round(res.remark_bound, 12)
    (False, True, True, 1.0)
    """
    if plant.n != 2 or plant.m != 1:
        raise DimensionError(f"algorithm21 needs a 2-state single-input plant; got n={plant.n}, m={plant.m}")
    if np.any(plant.dA) or not np.array_equal(plant.dB, np.array([[1.0], [0.0]])):
        raise InvalidValueError("algorithm21 needs dA = 0 and dB = [[1], [0]] (uncertainty b1 + r)")
    (a1, a2), (a3, a4) = (map(float, row) for row in plant.A)
    b1, b2 = (float(v) for v in plant.B[:, 0])
    cond: dict = {"1_trace_eq_det": _close(a1 + a4, a1 * a4 - a2 * a3, tol),
                  "2_a4_eq_1": _close(a4, 1.0, tol), "2_a1_eq_1": _close(a1, 1.0, tol)}
    den3 = a4 - 1 - a3 * (a4 + 1)
    cond["3_a2_excluded"] = True if den3 == 0 else not _close(a2, (a4 + 1) / den3, tol)
    cond["4a_a1"] = None if a4 == 1 else _close(a1, (a4 + a2 * a3) / (a4 - 1), tol)
    den4 = (a1 - 1) * (a4 + 1) - a2 * a3
    cond["4b_b2"] = None if den4 == 0 else _close(b2, 2 * a3 * b1 / den4, tol)
    others = [cond[k] for k in ("1_trace_eq_det", "3_a2_excluded", "4a_a1", "4b_b2")]
    ok = all(c is True for c in others)
    bound = float("nan") if a4 == -1 else abs((b1 * (a4 - 1) - a2 * b2) / (1 + a4))
    return Algorithm21Result(
        conditions=cond, applies=ok and cond["2_a4_eq_1"], applies_except_a4=ok,
        remark_bound=bound,
        coefficients={"a1": a1, "a2": a2, "a3": a3, "a4": a4, "b1": b1, "b2": b2},
        applies_typo_reading=ok and cond["2_a1_eq_1"],
    )


def char_coefficients_affine(plant: UncertainPlant, r: float) -> tuple[np.ndarray, np.ndarray]:
    """``(c, G)`` with ``det(sI - A(r) - B(r) K) = s^n + sum_i (c + G K^T)_i s^(n-1-i)``.

    Exact for one input: the coefficients of ``A + b K`` are affine in ``K``.
    The map is read off at ``K = 0`` and ``K = e_j`` (closed loops built by
    :func:`synth.uncertain_closed_loop`).

    Examples
    --------
    >>> p = UncertainPlant(A=[[0.0]], B=[[1.0]], dB=[[1.0]])
    >>> c, G = char_coefficients_affine(p, 0.5)   # s - 1.5 k
    >>> c.tolist(), G.tolist()
    ([0.0], [[-1.5]])
    """
    if plant.m != 1:
        raise DimensionError(f"char_coefficients_affine needs a single-input plant; got m={plant.m}")
    n = plant.n

    def coeffs(K):
        M0, M1 = uncertain_closed_loop(plant, StaticGain(np.reshape(K, (1, n))))
        return np.poly(M0 + r * M1)[1:].real

    c = coeffs(np.zeros(n))
    G = np.column_stack([coeffs(np.eye(n)[j]) - c for j in range(n)])
    return c, G


@dataclass(frozen=True)
class StaticLimitLP:
    """LP ``max t s.t. c_i(+-R, K) >= t, |K_j| <= k_max, t <= 1``.

    Attributes
    ----------
    R : float
    feasible : bool
        ``t* > margin``: positive coefficients at both ends are possible.
    t : float
        Optimal slack.
    K : ndarray
        Maximizing gain.
    farkas : ndarray or None
        When infeasible: multipliers ``y >= 0`` (one per inequality) with
        ``y^T G ~ 0`` and ``y^T c <= 0`` -- the contradiction certificate.
    exact : bool
        The test is necessary and sufficient (``n = 2``, ``dA = 0``).
    k_max : float
        Box on the gain entries of the LP.
    """

    R: float
    feasible: bool
    t: float
    K: np.ndarray
    farkas: np.ndarray | None
    exact: bool
    k_max: float = 1e6


def static_limit_lp(plant: UncertainPlant, R: float, *, k_max: float = 1e6,
                    margin: float = 1e-9) -> StaticLimitLP:
    """Can one static gain keep all characteristic coefficients positive at ``r = +-R``?

    Parameters
    ----------
    plant : UncertainPlant
        Single-input.
    R : float
        Half-width, ``R > 0``.
    k_max : float
        Box on the gain entries (keeps the LP bounded).
    margin : float
        ``t* <= margin`` counts as infeasible.

    Examples
    --------
    Example 2.1 at ``R = 1``: (2.21) and (2.24) contradict each other.

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> static_limit_lp(p, 1.0).feasible, static_limit_lp(p, 0.99).feasible
    (False, True)
    """
    R = as_scalar("R", R, positive=True)
    rows_c, rows_G = [], []
    for r in (-R, R):
        c, G = char_coefficients_affine(plant, r)
        rows_c.append(c)
        rows_G.append(G)
    c = np.concatenate(rows_c)
    G = np.vstack(rows_G)
    n = plant.n
    scale = np.maximum(1.0, np.abs(np.column_stack([c, G])).max(axis=1))
    c_s, G_s = c / scale, G / scale[:, None]
    # variables (K, t): maximize t s.t. -(G K) + t <= c
    A_ub = np.column_stack([-G_s, np.ones(len(c))])
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=A_ub, b_ub=c_s,
                  bounds=[(-k_max, k_max)] * n + [(None, 1.0)], method="highs")
    if res.status != 0:
        raise InvalidValueError(f"static_limit_lp: LP failed ({res.message})")
    t = float(res.x[-1])
    feasible = t > margin
    farkas = None
    if not feasible:
        y = -np.asarray(res.ineqlin.marginals)
        farkas = y / scale / max(np.sum(y), 1e-300)
    exact = n == 2 and not np.any(plant.dA)
    return StaticLimitLP(R=R, feasible=feasible, t=t, K=res.x[:n].copy(), farkas=farkas, exact=exact,
                         k_max=float(k_max))


def static_supremum_lp(plant: UncertainPlant, *, r_hi: float = 1e3, rtol: float = 1e-10,
                       k_max: float = 1e6) -> float:
    """Bisection on :func:`static_limit_lp`: the largest ``R`` still feasible.

    An upper bound on every static symmetric bound (exact for ``n = 2``, ``dA = 0``).
    Returns ``inf`` if the LP is feasible at ``r_hi``.

    Examples
    --------
    >>> p = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
    >>> round(static_supremum_lp(p), 6)
    1.0
    """
    if static_limit_lp(plant, r_hi, k_max=k_max).feasible:
        return float("inf")
    lo, hi = 0.0, r_hi
    while hi - lo > rtol * max(1.0, hi):
        mid = 0.5 * (lo + hi)
        if static_limit_lp(plant, mid, k_max=k_max).feasible:
            lo = mid
        else:
            hi = mid
    return hi


def farkas_certificate(plant: UncertainPlant, lp: StaticLimitLP):
    """Check the Farkas multipliers of an infeasible :func:`static_limit_lp` from scratch.

    With the characteristic coefficients ``c + G K`` at ``r = -R`` and
    ``r = +R`` recomputed here, multipliers ``y >= 0`` with ``y^T c <= 0``
    prove that no gain with ``max_j |K_j| <= K_proven = -y^T c / ||y^T G||_1``
    makes every coefficient positive at both ends: ``y^T (c + G K) <= y^T c +
    ||y^T G||_1 max|K_j| <= 0``.  Positive coefficients being necessary for
    Hurwitz stability, no such static gain tolerates ``|r| <= R``.

    Returns
    -------
    Certificate
        ``kind="static-limit"``, ``value = R``; ``CERTIFIED`` when the proof
        covers every gain of the LP's box (``K_proven >= k_max``),
        ``INACCURATE`` when it covers only smaller gains, ``FAILED`` when the
        LP was feasible or the multipliers prove nothing.

    Examples
    --------
    Example 2.1: no static gain tolerates ``|r| <= 1.0001``:

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> farkas_certificate(p, static_limit_lp(p, 1.0001)).status.value
    'certified'
    """
    from ...verify.certificate import Certificate, Status

    figures = {"R": lp.R, "exact": lp.exact, "k_max": lp.k_max}
    if lp.farkas is None:
        return Certificate("static-limit", Status.FAILED, None, f"the LP is feasible at R = {lp.R:.6g}", figures)
    rows = [char_coefficients_affine(plant, r) for r in (-lp.R, lp.R)]
    c = np.concatenate([cr for cr, _ in rows])
    G = np.vstack([Gr for _, Gr in rows])
    y = np.asarray(lp.farkas, dtype=float)
    neg = float(min(0.0, y.min())) / max(float(np.abs(y).max()), 1e-300)
    y = np.clip(y, 0.0, None)
    yc, yg = float(y @ c), float(np.abs(y @ G).sum())
    proven = math.inf if yg == 0 else (-yc / yg if yc <= 0 else 0.0)
    figures.update(y_dot_c=yc, y_G_norm1=yg, K_proven=proven, relative_negative_multiplier=neg)
    if yc > 0 or not np.any(y > 0):
        return Certificate("static-limit", Status.FAILED, None, "the multipliers prove nothing (y^T c > 0)", figures)
    msg = (f"Farkas multipliers: no static gain with max|K_j| <= {proven:.3g} keeps every characteristic "
           f"coefficient positive at r = +-{lp.R:.10g}")
    status = Status.CERTIFIED if proven >= lp.k_max else Status.INACCURATE
    if status is Status.INACCURATE:
        msg += f" (the LP box was max|K_j| <= {lp.k_max:g})"
    return Certificate("static-limit", status, lp.R, msg, figures)
