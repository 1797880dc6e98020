"""Polish a fixed-order controller on the ``p + r q`` structure of its characteristic polynomial.

For a single-input plant and a controller of order ``nc`` with transfer row
``C(s) = N(s) / a(s)``, the closed-loop characteristic polynomial is
``chi(s, r) = p_theta(s) + r q_theta(s)`` with ``(p, q)`` *affine* in the
coefficients ``theta`` of ``(a, N)`` (:mod:`.limits`).  The symmetric bound of
a design is then exact and cheap: ``p`` Hurwitz, and ``R(theta)`` the smallest
``|r|`` at which ``p + r q`` has a root on the imaginary axis -- at ``s = 0``
(``r = -p(0)/q(0)``) or at ``s = j w`` with ``Im(p(jw) conj q(jw)) = 0``
(``r = -p(jw)/q(jw)`` real).  :func:`polynomial_bound` computes it from the
roots of that polynomial in ``w``.

:func:`polish_fixed_order` maximizes ``R(theta)`` by Nelder-Mead restarted from
its best point until a restart improves the bound by less than ``rtol``
("converge, then round"), realizing every candidate as a controller with
entries bounded by ``p_max`` (observable canonical form balanced by a diagonal
similarity, :func:`balanced_realization`); candidates beyond ``p_max`` are
penalized and never returned.  The returned bound is re-verified by
:func:`synth.verify.tolerable_bound` (Lemma 2.1) on the realized controller.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..._validate import as_scalar
from ...controllers import DynamicController, uncertain_closed_loop
from ...errors import DimensionError, InvalidValueError
from ...systems import UncertainPlant
from ...verify.lemma21 import tolerable_bound
from .limits import _adjugate_times_b, _coefficient_map, canonical_controller

__all__ = ["PolishResult", "polynomial_bound", "controller_theta", "balanced_realization", "polish_fixed_order"]

_R_CAP = 1e6


def _maps(plant, order):
    c0, G0 = _coefficient_map(plant, order, 0.0)
    c1, G1 = _coefficient_map(plant, order, 1.0)
    return c0, G0, c1 - c0, G1 - G0


def _bound(maps, theta) -> float:
    c0, G0, dc, dG = maps
    P = np.r_[1.0, c0 + G0 @ theta]
    Q = np.r_[0.0, dc + dG @ theta]
    if not np.all(np.isfinite(P)) or np.max(np.roots(P).real) >= 0:
        return 0.0
    N = len(P) - 1
    pw = (1j) ** (N - np.arange(N + 1))
    prod = np.polymul(P * pw, np.conj(Q * pw))
    im = np.trim_zeros(np.where(np.abs(prod.imag) > 1e-15 * np.max(np.abs(prod)), prod.imag, 0.0), "f")
    cands = [-P[-1] / Q[-1]] if Q[-1] != 0 else []
    if len(im) > 1:
        for w in np.roots(im):
            if abs(w.imag) <= 1e-7 * (1 + abs(w)) and w.real > 0:
                q = np.polyval(Q, 1j * w.real)
                if q != 0:
                    cands.append((-np.polyval(P, 1j * w.real) / q).real)
    return float(min([abs(r) for r in cands] + [_R_CAP]))


def polynomial_bound(plant: UncertainPlant, order: int, theta) -> float:
    """Exact symmetric bound ``R`` of ``p_theta + r q_theta`` (0 if ``p`` is not Hurwitz; capped at 1e6).

    Examples
    --------
    Ex 2.1 with the thesis's controller (2.25) (Lemma 2.1 gives 1.17093):

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> c = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    >>> round(polynomial_bound(p, 1, controller_theta(p, c)), 5)
    1.17093
    """
    return _bound(_maps(plant, order), np.asarray(theta, dtype=float))


def controller_theta(plant: UncertainPlant, controller: DynamicController) -> np.ndarray:
    """Coefficients ``theta = (a_(nc-1..0), nu_nc, ..., nu_0)`` of ``C(s) = N(s)/a(s)`` (layout of :mod:`.limits`)."""
    nc, n = controller.order, plant.n
    a = np.poly(controller.Ac).real
    N = np.zeros((n, nc + 1))
    for j in range(n):
        _, W = _adjugate_times_b(controller.Ac, controller.Bc[:, j])  # W[k]: coefficient of s^(nc-1-k)
        N[j, 1:] = controller.Cc[0] @ W.T
        N[j] += controller.Dc[0, j] * a
    return np.r_[a[1:], N.T.ravel()]


def balanced_realization(plant: UncertainPlant, order: int, theta) -> DynamicController:
    """Observable canonical realization of ``theta`` with ``Bc`` rows and ``Cc`` columns balanced by scaling."""
    c = canonical_controller(plant, order, theta)
    scale = np.array([np.sqrt(max(np.max(np.abs(c.Bc[i])), 1e-300) / max(abs(c.Cc[0, i]), 1e-300))
                      for i in range(order)])
    return DynamicController(Ac=c.Ac * scale[None, :] / scale[:, None], Bc=c.Bc / scale[:, None],
                             Cc=c.Cc * scale[None, :], Dc=c.Dc)


@dataclass(frozen=True)
class PolishResult:
    """Result of :func:`polish_fixed_order`.

    Attributes
    ----------
    controller : DynamicController
        Best realized controller (the start if nothing better was found).
    symmetric_bound : float
        Its Lemma 2.1 bound (:func:`synth.verify.tolerable_bound`).
    start_bound : float
        The start's Lemma 2.1 bound.
    max_abs_entry : float
    rounds : int
        Nelder-Mead restarts run.
    converged : bool
        The last restart improved ``R(theta)`` by less than ``rtol`` (relative).
    history : tuple of float
        Best ``R(theta)`` after each restart.
    evaluations : int
    seconds : float
    """

    controller: DynamicController
    symmetric_bound: float
    start_bound: float
    max_abs_entry: float
    rounds: int
    converged: bool
    history: tuple
    evaluations: int
    seconds: float


def _lemma(plant, ctrl) -> float:
    M0, M1 = uncertain_closed_loop(plant, ctrl)
    if np.max(np.linalg.eigvals(M0).real) >= 0:
        return 0.0
    lo, hi = tolerable_bound(M0, M1)
    return float(min(-lo, hi))


def polish_fixed_order(plant: UncertainPlant, controller: DynamicController, *, p_max: float = 1000.0,
                       maxfev: int = 2000, max_rounds: int = 12, rtol: float = 1e-9) -> PolishResult:
    """Raise the symmetric bound of ``controller`` (same order) on the ``p + r q`` structure.

    Parameters
    ----------
    plant : UncertainPlant
        Single input (``m = 1``).
    controller : DynamicController
        Start (e.g. the chapter-2 runner's design of that order).
    p_max : float
        Bound on every entry of the realized ``(Ac, Bc, Cc, Dc)``.
    maxfev : int
        Evaluations per Nelder-Mead round.
    max_rounds : int
        Restarts from the best point at most.
    rtol : float
        Stop when a round improves ``R`` by less than ``rtol R``.

    Returns
    -------
    PolishResult
        Never worse than the start (its bound is Lemma 2.1's on the realized controller).

    Examples
    --------
    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> c = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    >>> res = polish_fixed_order(p, c, p_max=200.0, maxfev=200, max_rounds=2)
    >>> bool(res.symmetric_bound > res.start_bound), bool(res.max_abs_entry <= 200.0)
    (True, True)
    """
    if plant.m != 1:
        raise DimensionError(f"polish_fixed_order needs a single-input plant; got m={plant.m}")
    if not isinstance(controller, DynamicController):
        raise InvalidValueError(f"controller must be a DynamicController; got {type(controller).__name__}")
    p_max = as_scalar("p_max", p_max, positive=True)
    rtol = as_scalar("rtol", rtol, positive=True)
    t0 = time.perf_counter()
    order = controller.order
    maps = _maps(plant, order)
    start = _lemma(plant, controller)
    theta = controller_theta(plant, controller)
    best = {"theta": None, "R": -1.0}
    evals = [0]

    def merit(th):
        evals[0] += 1
        R = _bound(maps, th)
        if R <= 0:
            return 1.0
        try:
            ent = float(np.max(np.abs(balanced_realization(plant, order, th).parameters)))
        except (ValueError, FloatingPointError, ZeroDivisionError):
            return 1.0
        if not np.isfinite(ent):
            return 1.0
        if ent <= p_max and R > best["R"]:
            best.update(theta=np.array(th), R=R)
        return -R + (0.0 if ent <= p_max else 1e-2 * (ent / p_max - 1.0))

    merit(theta)
    history, converged, rounds = [], False, 0
    x = theta
    for rounds in range(1, max_rounds + 1):
        before = best["R"]
        res = minimize(merit, x, method="Nelder-Mead",
                       options={"maxfev": maxfev, "xatol": 1e-12, "fatol": 1e-14, "adaptive": True})
        x = best["theta"] if best["theta"] is not None else res.x
        history.append(best["R"])
        if before > 0 and best["R"] - before <= rtol * before:
            converged = True
            break
    out, value = controller, start
    if best["theta"] is not None:
        cand = balanced_realization(plant, order, best["theta"])
        v = _lemma(plant, cand)
        if v > start and float(np.max(np.abs(cand.parameters))) <= p_max:
            out, value = cand, v
    return PolishResult(out, value, start, float(np.max(np.abs(out.parameters))), rounds, converged,
                        tuple(history), evals[0], time.perf_counter() - t0)
