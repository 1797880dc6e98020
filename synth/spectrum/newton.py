"""Newton refinement of characteristic roots on ``[Delta(lam) v; c^H v - 1] = 0``."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..systems import DelaySystem

__all__ = ["refine_root", "null_vectors"]


def null_vectors(system: DelaySystem, lam: complex) -> tuple[np.ndarray, np.ndarray]:
    """Right and left null vectors ``v, w`` of ``Delta(lam)`` (smallest singular pair)."""
    U, s, Vh = np.linalg.svd(system.char_matrix(lam))
    return Vh[-1].conj(), U[:, -1]


def refine_root(
    system: DelaySystem, lam0: complex, *, tol: float = 1e-13, maxiter: int = 30
) -> tuple[complex, np.ndarray, float, bool]:
    """Refine ``lam0`` to a root of ``det Delta``.

    Returns ``(lam, v, residual, converged)`` where ``residual`` is the smallest
    singular value of ``Delta(lam)`` relative to ``1 + |lam| + sum ||A_k||``.
    """
    n = system.n
    lam = complex(lam0)
    v, _ = null_vectors(system, lam)
    c = v.copy()
    scale = 1.0 + np.linalg.norm(system.A0, 2) + sum(np.linalg.norm(A, 2) for A in system.matrices)
    converged = False
    for _ in range(maxiter):
        F = np.concatenate([system.char_matrix(lam) @ v, [c.conj() @ v - 1.0]])
        J = np.zeros((n + 1, n + 1), dtype=complex)
        J[:n, :n] = system.char_matrix(lam)
        J[:n, n] = system.char_matrix_derivative(lam) @ v
        J[n, :n] = c.conj()
        try:
            step = sla.solve(J, -F, check_finite=False)
        except (sla.LinAlgError, ValueError):
            break
        v = v + step[:n]
        lam = lam + step[n]
        if not np.isfinite(lam):
            break
        if abs(step[n]) <= tol * max(1.0, abs(lam)):
            converged = True
            break
    if not np.isfinite(lam):
        return complex(lam0), v, np.inf, False
    sv = np.linalg.svd(system.char_matrix(lam), compute_uv=False)[-1]
    return lam, v / np.linalg.norm(v), float(sv / (scale + abs(lam))), converged
