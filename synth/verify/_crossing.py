"""Newton refinement of an imaginary-axis characteristic root ``j w`` with a real parameter ``p``.

Solves, in real arithmetic, the square system of ``2n + 2`` real equations::

    Delta(j w; p) v = 0,      c^H v = 1

for ``w`` and ``p`` (real) and ``v`` (complex ``n``-vector), where
``Delta(lam; p)`` is supplied as a callable returning the characteristic
matrix together with ``dDelta/dlam`` and ``dDelta/dp``.  Used by
:mod:`synth.verify.margin` (``p`` = phase ``theta`` of ``z = e^{-j theta}``) and
:mod:`synth.verify.ray` (``p`` = the ray parameter ``s``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InvalidValueError

__all__ = ["CrossingPoint", "refine_crossing"]


@dataclass(frozen=True)
class CrossingPoint:
    """Result of :func:`refine_crossing`.

    Attributes
    ----------
    omega, p : float
        Crossing frequency and parameter.
    v : ndarray of complex
        Unit null vector of ``Delta(j omega; p)``.
    residual : float
        ``sigma_min(Delta(j omega; p)) / scale``.
    converged : bool
    """

    omega: float
    p: float
    v: np.ndarray
    residual: float
    converged: bool


def refine_crossing(
    delta: Callable[[complex, float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    omega0: float,
    p0: float,
    *,
    scale: float = 1.0,
    tol: float = 1e-13,
    maxiter: int = 40,
) -> CrossingPoint:
    """Newton on ``[Delta(j w; p) v; c^H v - 1] = 0`` from ``(omega0, p0)``.

    ``delta(lam, p)`` returns ``(Delta, dDelta/dlam, dDelta/dp)`` at ``lam``.
    ``c`` is the initial null vector (smallest right singular vector).

    Examples
    --------
    ``x' = -2 x(t - theta)`` with the phase as parameter: ``j w + 2 e^{-j theta} = 0``
    at ``w = 2, theta = pi/2``.

    >>> def d(lam, th):
    ...     e = np.exp(-1j * th)
    ...     return np.array([[lam + 2 * e]]), np.eye(1), np.array([[-2j * e]])
    >>> cp = refine_crossing(d, 1.9, 1.5)
    >>> bool(cp.converged), round(cp.omega, 12), round(cp.p, 12)
    (True, 2.0, 1.570796326795)
    """
    w, p = float(omega0), float(p0)
    D, _, _ = delta(1j * w, p)
    n = D.shape[0]
    v = np.linalg.svd(D)[2][-1].conj()
    c = v.copy()
    converged = False
    for _ in range(maxiter):
        try:
            D, Dl, Dp = delta(1j * w, p)
        except InvalidValueError:  # the iterate left the family's domain (e.g. a negative delay scale)
            return CrossingPoint(float(omega0), float(p0), c, np.inf, False)
        F = np.concatenate([D @ v, [c.conj() @ v - 1.0]])
        Jw = np.concatenate([1j * (Dl @ v), [0.0]])
        Jp = np.concatenate([Dp @ v, [0.0]])
        Jv = np.zeros((n + 1, n), dtype=complex)
        Jv[:n] = D
        Jv[n] = c.conj()
        # real unknowns: [w, p, Re v, Im v]
        Jc = np.column_stack([Jw, Jp, Jv, 1j * Jv])
        Jr = np.vstack([Jc.real, Jc.imag])
        Fr = np.concatenate([F.real, F.imag])
        try:
            step = np.linalg.solve(Jr, -Fr)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(Jr, -Fr, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            break
        w += step[0]
        p += step[1]
        v = v + step[2:2 + n] + 1j * step[2 + n:]
        if abs(step[0]) <= tol * max(1.0, abs(w)) and abs(step[1]) <= tol * max(1.0, abs(p)):
            converged = True
            break
    try:
        D, _, _ = delta(1j * w, p)
    except InvalidValueError:
        return CrossingPoint(float(omega0), float(p0), c, np.inf, False)
    if not (np.isfinite(w) and np.isfinite(p) and np.all(np.isfinite(D))):
        return CrossingPoint(float(omega0), float(p0), v, np.inf, False)
    sv = float(np.linalg.svd(D, compute_uv=False)[-1])
    return CrossingPoint(float(w), float(p), v / np.linalg.norm(v), sv / (scale + abs(w)), converged)
