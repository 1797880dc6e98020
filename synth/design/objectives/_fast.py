"""Search-side evaluator for loops ``p(s) + q(s) e^{-s d t}`` (one delay, rank-one delayed term).

A single-input loop with one delay ``x' = A0 x + A1 x(t - d t)`` whose
``A1`` has rank one has the characteristic quasi-polynomial
``p(s) + q(s) e^{-s d t}`` with ``p = det(sI - A0)`` and
``q = det(sI - A0 - A1) - p`` (the determinant is affine in ``e^{-s d t}``).
For such loops the search does not need spectra at all:

* :func:`crossing_margin` -- the delay margin from the Walton-Marshall
  crossing set ``|p(jw)| = |q(jw)|`` (polynomial roots in ``w^2``) and the
  phase at each crossing;
* :func:`decay_reach` -- the first loop delay ``T`` at which a root reaches
  the line ``Re s = -decay``: on ``s = -decay + jw`` the root condition is
  ``e^{decay d t} = |R(w)|``, ``-w d t = arg R(w)`` (mod ``2 pi``) with
  ``R = -p/q``, so ``t(w) = ln|R(w)| / (decay d)`` and the phase residual
  ``h(w) = w d t(w) + arg R(w)`` is a multiple of ``2 pi``; sign changes of
  ``h`` on a frequency grid, polished by Brent's method, plus the real root
  ``w = 0``.  ``alpha(t) < -decay`` on ``[0, T)`` when ``alpha(0) < -decay``
  (the loop is retarded: ``deg q < deg p``, roots enter from ``Re s = -inf``).

These numbers steer the optimizer only; the design is certified afterwards
by :mod:`.certify` (argument-principle root counts and the Chen-Gu-Nett
margin, no code shared with this module).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = ["QuasiPolynomial", "rank_one_loop", "crossing_margin", "decay_reach"]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class QuasiPolynomial:
    """``p(s) + q(s) e^{-s d t}`` (coefficients highest power first, ``p`` monic, ``deg q < deg p``).

    Examples
    --------
    ``x' = x + u(t - t)``, ``u = -2 x``: ``p = s - 1``, ``q = 2``.

    >>> qp = QuasiPolynomial.of(np.array([[1.0]]), np.array([[-2.0]]), 1.0)
    >>> qp.p.tolist(), qp.q.tolist()
    ([1.0, -1.0], [2.0])
    """

    p: np.ndarray
    q: np.ndarray
    d: float

    @classmethod
    def of(cls, A0: np.ndarray, A1: np.ndarray, d: float) -> "QuasiPolynomial":
        p = np.real(np.poly(A0))
        q = np.real(np.poly(A0 + A1)) - p
        return cls(p, np.trim_zeros(q[1:], "f") if np.any(q[1:]) else np.zeros(1), float(d))

    def abscissa0(self) -> float:
        """Largest real part of the roots at loop delay 0 (``p + q``)."""
        c = self.p.copy()
        c[-self.q.size:] += self.q
        return float(np.max(np.roots(c).real)) if c.size > 1 else -math.inf


def rank_one_loop(single) -> QuasiPolynomial | None:
    """``QuasiPolynomial`` of ``single = (A0, A1, d)`` when ``rank A1 <= 1`` and the loop is retarded; else None."""
    if single is None:
        return None
    A0, A1, d = single
    sv = np.linalg.svd(A1, compute_uv=False)
    if sv.size > 1 and sv[1] > 1e-12 * max(sv[0], 1.0):
        return None
    return QuasiPolynomial.of(A0, A1, d)


def _at(c: np.ndarray, s):
    return np.polyval(c, s)


def crossing_margin(qp: QuasiPolynomial) -> float:
    """First loop delay ``t > 0`` with a root on the imaginary axis (``inf``: none).

    Examples
    --------
    ``x' = 2 x - 2.1 x(t - t)``: ``arccos(2/2.1) / sqrt(2.1^2 - 4) = 0.4839``.

    >>> round(crossing_margin(QuasiPolynomial(np.array([1.0, -2.0]), np.array([2.1]), 1.0)), 4)
    0.4839
    """
    p, q = qp.p, qp.q
    neg = lambda c: c * (-1.0) ** np.arange(c.size - 1, -1, -1)  # coefficients of c(-s)
    E = np.polysub(np.polymul(p, neg(p)), np.polymul(q, neg(q)))  # even in s
    ev = E[::-1][0::2]  # coefficients of s^0, s^2, ... ; s^2 = -w
    W = np.roots((ev * (-1.0) ** np.arange(ev.size))[::-1])
    best = math.inf
    for w2 in W:
        if abs(w2.imag) <= 1e-9 * (1.0 + abs(w2)) and w2.real > 0.0:
            w = math.sqrt(w2.real)
            r = -_at(p, 1j * w) / _at(q, 1j * w)  # = e^{-j w d t}
            best = min(best, float((-np.angle(r)) % _TWO_PI) / (w * qp.d))
    return best


def _omega_max(qp: QuasiPolynomial, C: float, decay: float) -> float:
    """Fujiwara bound on ``|s|`` for roots of ``p + z q``, ``|z| <= C``, plus ``decay``."""
    N = qp.p.size - 1
    c = np.abs(qp.p[1:]).copy()
    c[-qp.q.size:] += C * np.abs(qp.q)
    return 2.0 * float(np.max(c ** (1.0 / np.arange(1, N + 1)))) + decay + 1.0


def decay_reach(qp: QuasiPolynomial, decay: float, t_cap: float, *, per_wrap: int = 24) -> float:
    """First loop delay in ``[0, t_cap]`` with a root on ``Re s = -decay`` (``inf``: none up to ``t_cap``).

    Needs ``decay > 0`` and ``qp.abscissa0() < -decay`` (module docstring).

    Examples
    --------
    Static gain ``k = -2`` on ``x' = x + u``: the root ``1 + W(-2 t e^{-t})/t``
    leaves ``-1`` and reaches ``-0.5`` at ``t = 0.461`` (Lambert W oracle in the tests).

    >>> qp = QuasiPolynomial(np.array([1.0, -1.0]), np.array([2.0]), 1.0)
    >>> round(decay_reach(qp, 0.5, 5.0), 4)
    0.4611
    """
    d, C = qp.d, math.exp(decay * qp.d * t_cap)
    R = lambda w: -_at(qp.p, -decay + 1j * w) / _at(qp.q, -decay + 1j * w)
    best = math.inf
    r0 = R(0.0).real
    if r0 >= 1.0:  # real root at s = -decay
        best = math.log(r0) / (decay * d)
    wmax = _omega_max(qp, C, decay)
    n = int(min(max(per_wrap * wmax * d * t_cap / _TWO_PI, 400), 60000))
    w = np.linspace(0.0, wmax, n + 1)[1:]
    Rw = R(w)
    with np.errstate(divide="ignore"):
        t = np.log(np.abs(Rw)) / (decay * d)
    ph = np.unwrap(np.angle(Rw))
    k = np.floor((w * d * t + ph) / _TWO_PI)
    ok = (t >= 0.0) & (t <= min(best, t_cap))
    for i in np.nonzero((np.diff(k) != 0) & (ok[:-1] | ok[1:]))[0]:
        level, ref = _TWO_PI * max(k[i], k[i + 1]), ph[i]
        h = lambda x: (x * d * math.log(abs(R(x))) / (decay * d)
                       + ref + float(np.angle(R(x) * np.exp(-1j * ref))) - level)
        try:
            x = brentq(h, w[i], w[i + 1], xtol=1e-12)
        except ValueError:  # a phase jump (a zero of q near the line), not a crossing
            continue
        ti = math.log(abs(R(x))) / (decay * d)
        if 0.0 <= ti < best:
            best = ti
    return float(best) if best <= t_cap else math.inf
