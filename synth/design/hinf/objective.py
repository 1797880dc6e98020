"""The optimizers' inner (uncertified) evaluation of the closed-loop H-infinity norm and its gradient.

At the peak frequency ``w*`` with top singular triple ``G(jw*) v = sigma u``
(``sigma`` simple), ``d sigma / d p_j = Re(u^H dG_j(jw*) v)`` (the peak
frequency's own variation drops out: ``w*`` is stationary), and with ``R =
M(jw)^{-1}``, ``M(jw) = jw I - A(jw)``::

    dG_j = dC_j R B + C R dA_j R B + C R dB_j + dD_j

(the resolvent's derivative is ``dR = R dA R``).  The closed loop is affine
in the parameters, so ``dA_j, dB_j, dC_j, dD_j`` are the exact derivative
systems of :func:`synth.generalized.hinf_closed_loop_parts`.  Where the
norm is approached at ``w -> inf`` (``sigma_max(D)`` above every finite
peak) the gradient is that of ``sigma_max(D)``.  This is the gradient HIFOO
uses (Burke, Henrion, Lewis & Overton, IFAC 2006); nothing here is
certified: the final norm comes from :func:`synth.hinf_norm`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ...generalized import ClosedLoopParts
from ...spectrum import abscissa_gradient
from ..delay.methods.evaluate import INNER_DEGREE

__all__ = ["PeakEval", "peak_and_gradient", "abscissa_and_gradient", "sigma_max_grid"]


@dataclass(frozen=True)
class PeakEval:
    """Inner evaluation: the norm estimate, where it peaks, and its gradient."""

    value: float
    frequency: float
    gradient: np.ndarray
    smooth: bool


def _mats(parts: ClosedLoopParts, w: np.ndarray):
    """Batched ``A(jw)``, ``B(jw)``, ``C(jw)`` (shapes ``(N, ., .)``)."""
    jw = 1j * w[:, None, None]
    A = parts.A0 + 0j * jw
    for M, h in parts.A_terms:
        A = A + M * np.exp(-jw * h)
    B = parts.B + 0j * jw
    for M, h in parts.B_terms:
        B = B + M * np.exp(-jw * h)
    C = parts.C + 0j * jw
    for M, h in parts.C_terms:
        C = C + M * np.exp(-jw * h)
    return A, B, C


def sigma_max_grid(parts: ClosedLoopParts, w: np.ndarray) -> np.ndarray:
    """``sigma_max(G(jw))`` on a grid (batched)."""
    w = np.asarray(w, dtype=float)
    A, B, C = _mats(parts, w)
    n = parts.A0.shape[0]
    G = C @ np.linalg.solve(1j * w[:, None, None] * np.eye(n) - A, B) + parts.D
    return np.linalg.svd(G, compute_uv=False)[:, 0]


def _scale(parts: ClosedLoopParts) -> float:
    return float(np.linalg.norm(parts.A0, 2) + sum(np.linalg.norm(M, 2) for M, _ in parts.A_terms)) + 1.0


def peak_and_gradient(parts: ClosedLoopParts, derivatives, hints=()) -> PeakEval:
    """Peak of ``sigma_max(G(jw))`` (grid + local refinement) and its gradient (module docstring)."""
    W = 10.0 * _scale(parts)
    grid = np.concatenate([[0.0], np.geomspace(1e-4, W, 240), np.abs(np.asarray(list(hints), dtype=float))])
    g = sigma_max_grid(parts, grid)
    order = np.argsort(grid)
    grid, g = grid[order], g[order]
    best_w, best = float(grid[np.argmax(g)]), float(np.max(g))
    top = float(np.max(g))
    for i in np.argsort(g)[::-1][:3]:  # the top local maximum, and others within 5 % of it
        if g[i] < 0.95 * top:
            break
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        if hi <= lo:
            continue
        res = minimize_scalar(lambda x: -float(sigma_max_grid(parts, np.array([x]))[0]), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-9 * (1.0 + hi)})
        if -res.fun > best:
            best_w, best = float(res.x), float(-res.fun)
    dnorm = float(np.linalg.norm(parts.D, 2)) if parts.D.size else 0.0
    grad = np.zeros(len(derivatives))
    if dnorm >= best:  # approached at w -> inf: the gradient of sigma_max(D)
        U, S, Vh = np.linalg.svd(parts.D)
        u, v = U[:, 0], Vh[0].conj()
        for j, d in enumerate(derivatives):
            grad[j] = float(np.real(u.conj() @ d.D @ v))
        smooth = S.size < 2 or S[0] - S[1] > 1e-8 * (1.0 + S[0])
        return PeakEval(dnorm, float("inf"), grad, bool(smooth))
    w = np.array([best_w])
    A, B, C = (x[0] for x in _mats(parts, w))
    n = parts.A0.shape[0]
    M = 1j * best_w * np.eye(n) - A
    RB = np.linalg.solve(M, B)
    G = C @ RB + parts.D
    U, S, Vh = np.linalg.svd(G)
    u, v = U[:, 0], Vh[0].conj()
    CR = np.linalg.solve(M.T, C.T).T  # C R
    for j, d in enumerate(derivatives):
        dA, dB, dC = (x[0] for x in _mats(d, w))
        dG = dC @ RB + CR @ dA @ RB + CR @ dB + d.D
        grad[j] = float(np.real(u.conj() @ dG @ v))
    smooth = S.size < 2 or S[0] - S[1] > 1e-8 * (1.0 + S[0])
    return PeakEval(float(S[0]), best_w, grad, bool(smooth))


def abscissa_and_gradient(parts: ClosedLoopParts, derivatives, count: int = 6, state_derivatives=None):
    """Spectral abscissa of the closed loop and its gradient (uncertified, fixed degree).

    ``state_derivatives``: ``[d.state_system() for d in derivatives]`` if already built.
    Returns ``(alpha, gradient, root imaginary parts)``; ``alpha = inf`` when the roots fail.
    """
    ders = [d.state_system() for d in derivatives] if state_derivatives is None else state_derivatives
    try:
        ag = abscissa_gradient(parts.state_system(), ders, count=count, degree=INNER_DEGREE)
    except (np.linalg.LinAlgError, ArithmeticError, ValueError):
        return float("inf"), np.full(len(derivatives), np.nan), ()
    return float(ag.abscissa), np.asarray(ag.gradient, float), tuple(float(z.imag) for z in ag.roots.roots)
