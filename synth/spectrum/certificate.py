"""Argument-principle count of characteristic roots in a rectangle.

The number of zeros (with multiplicity) of the entire function
``f(lam) = det Delta(lam)`` inside a positively oriented closed contour
``C`` that meets no zero is the winding number

    Z = (1 / 2 pi) [arg f]_C .

We sample ``f`` on the boundary of the rectangle ``[sigma, sigma_hi] x
[-rho, rho]``, unwrap its phase, and bisect every boundary segment over which
the phase moves by more than ``max_phase_step`` -- as sampled, or as allowed
by the local rate ``|d arg f / ds| <= |f'/f| = |tr(Delta^{-1} Delta')|`` times
the segment length -- until none does.  (Sampling the phase alone aliased on
an ``n = 20`` system: 3 zeros counted instead of 1.)  The count is
returned only if this resolution was reached within ``max_points`` samples
and no sample hit a zero; otherwise the result says why it is unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidValueError
from ..systems import DelaySystem

__all__ = ["ZeroCount", "count_zeros", "unstable_root_count"]


@dataclass(frozen=True)
class ZeroCount:
    """Result of :func:`count_zeros`.

    Attributes
    ----------
    count : int or None
        Zeros of ``det Delta`` inside the rectangle; None when not resolved.
    rectangle : tuple of float
        ``(sigma, sigma_hi, rho)``: the rectangle ``[sigma, sigma_hi] x [-rho, rho]``.
    points : int
        Boundary samples used.
    message : str
    """

    count: int | None
    rectangle: tuple[float, float, float]
    points: int
    message: str

    @property
    def success(self) -> bool:
        return self.count is not None


def _phase(system: DelaySystem, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Unit ``det Delta / |det Delta|``, ``|d log det Delta / d lam| = |tr(Delta^{-1} Delta')|``, all nonzero?"""
    n = system.n
    with np.errstate(all="ignore"):
        if n <= 2:  # closed forms on entry vectors (one product per matrix, not one per entry)
            taus = np.asarray(system.delays, dtype=float)
            Ek = np.exp(-lam[:, None] * taus)  # (m, K)
            mats = np.asarray(system.matrices).reshape(len(taus), n * n)
            S = Ek @ mats  # entries of sum_k A_k e^{-lam tau_k}
            Sd = (Ek * taus) @ mats  # entries of sum_k tau_k A_k e^{-lam tau_k}
            a = system.A0.reshape(-1)
            if n == 1:
                f, df = lam - a[0] - S[:, 0], 1.0 + Sd[:, 0]
            else:
                d00, d01, d10, d11 = lam - a[0] - S[:, 0], -a[1] - S[:, 1], -a[2] - S[:, 2], lam - a[3] - S[:, 3]
                e00, e11 = 1.0 + Sd[:, 0], 1.0 + Sd[:, 3]
                f = d00 * d11 - d01 * d10
                df = e00 * d11 + d00 * e11 - Sd[:, 1] * d10 - d01 * Sd[:, 2]
            af = np.abs(f)
            ok = bool(np.all(af > 1e-300) and np.all(np.isfinite(af)))
            sign = f / np.where(af > 0, af, 1.0)
            rate = np.abs(df / np.where(af > 0, f, 1.0)) if ok else np.zeros(lam.size)
        else:
            taus = np.asarray(system.delays, dtype=float)
            Ek = np.exp(-lam[:, None] * taus)
            mats = np.asarray(system.matrices).reshape(len(taus), n * n)
            eye = np.eye(n)
            D = lam[:, None, None] * eye - system.A0 - (Ek @ mats).reshape(-1, n, n)
            dD = eye + ((Ek * taus) @ mats).reshape(-1, n, n)
            ok = bool(np.all(np.isfinite(D)))
            sign, logabs = np.linalg.slogdet(D) if ok else (np.zeros(lam.size), np.zeros(lam.size))
            ok = ok and bool(np.all(np.isfinite(logabs)) and np.all(np.abs(sign) > 0.5))
            rate = np.abs(np.trace(np.linalg.solve(D, dD), axis1=1, axis2=2)) if ok else np.zeros(lam.size)
    ok = ok and bool(np.all(np.isfinite(rate)))
    return sign, rate, ok


def count_zeros(
    system: DelaySystem,
    sigma: float,
    sigma_hi: float,
    rho: float,
    *,
    max_phase_step: float = math.pi / 4,
    max_points: int = 20000,
) -> ZeroCount:
    """Count the roots of ``det Delta`` in ``(sigma, sigma_hi) x (-rho, rho)``.

    ``det Delta`` is real on the real axis (real matrices), so
    ``f(conj lam) = conj f(lam)`` and the phase change over the lower half of
    the boundary equals that over the upper half: only the upper half
    ``sigma_hi -> sigma_hi + i rho -> sigma + i rho -> sigma`` is sampled and
    the count is ``[arg f] / pi`` over it.

    Parameters
    ----------
    system : DelaySystem
    sigma, sigma_hi : float
        Left and right edges, ``sigma < sigma_hi``.
    rho : float
        Half-height, ``rho > 0``.
    max_phase_step : float
        Largest accepted change of ``arg det Delta`` between neighbouring
        samples (radians, default ``pi/4``).
    max_points : int
        Sample budget; beyond it the count is reported as unknown.

    Raises
    ------
    InvalidValueError
        Empty or non-finite rectangle.

    Examples
    --------
    ``x' = -x(t - 1)`` has exactly one pair of roots right of ``-1``
    (``-0.318 +- 1.337j``; the next pair is at ``-2.06 +- 7.59j``):

    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> count_zeros(s, -1.0, 3.0, 5.0).count
    2
    """
    sigma, sigma_hi, rho = float(sigma), float(sigma_hi), float(rho)
    if not all(map(math.isfinite, (sigma, sigma_hi, rho))):
        raise InvalidValueError(f"rectangle must be finite; got sigma={sigma}, sigma_hi={sigma_hi}, rho={rho}")
    if not sigma < sigma_hi:
        raise InvalidValueError(f"sigma_hi must exceed sigma; got sigma={sigma}, sigma_hi={sigma_hi}")
    if not rho > 0:
        raise InvalidValueError(f"rho must be positive; got {rho}")
    rect = (sigma, sigma_hi, rho)
    W, H = sigma_hi - sigma, 2.0 * rho
    corners = (sigma_hi + 0j, sigma_hi + 1j * rho, sigma + 1j * rho, sigma + 0j)
    lengths = (rho, W, rho)
    P = rho + W + rho
    tau = system.tau_max if system.delays else 1.0
    dense = 3.0 if system.n <= 2 else 2.0 if system.n <= 8 else 1.0  # cheap samples: fewer refinement rounds
    h = min(2.0 * P / 64.0, 0.5 / max(tau, 1e-12), 0.25 * (1.0 + min(W, H))) / dense
    counts = [max(4, math.ceil(ln / h)) if math.isfinite(ln / h) else math.inf for ln in lengths]
    needed = sum(counts) + 1
    if needed > max_points:  # decided before allocating: huge gains can ask for ~1e15 samples
        return ZeroCount(None, rect, 0, f"initial sampling needs {needed} points > max_points={max_points}")
    # samples in order along the upper half; every corner is a sample, so each segment lies on one edge
    z = np.concatenate([corners[k] + (corners[k + 1] - corners[k]) * (np.arange(int(counts[k])) / counts[k])
                        for k in range(3)] + [np.array([corners[3]])])
    ph, rate, ok = _phase(system, z)
    if not ok:
        return ZeroCount(None, rect, z.size, "det Delta vanished or overflowed on the contour")
    min_ds = 1e-13 * (P + abs(sigma) + abs(sigma_hi))
    while True:
        # bisect where the sampled phase jumps, or where |d arg f / ds| <= |f'/f| allows a jump
        dz = z[1:] - z[:-1]
        ds = np.abs(dz)
        need = np.maximum(np.abs(np.angle(ph[1:] * ph[:-1].conj())), ds * np.maximum(rate[1:], rate[:-1]))
        need *= 1.0 / max_phase_step
        big = np.flatnonzero(need > 1.0)
        if big.size == 0:
            break
        if z.size + big.size > max_points:
            return ZeroCount(None, rect, z.size, f"phase not resolved within max_points={max_points}")
        if np.any(ds[big] < min_ds):
            return ZeroCount(None, rect, z.size, "a root lies on (or extremely near) the contour")
        # split each flagged segment into as many parts as its phase budget asks (1..16 new points)
        parts = np.clip(np.ceil(need[big]), 2, 17).astype(int)
        if z.size + int(np.sum(parts - 1)) > max_points:
            return ZeroCount(None, rect, z.size, f"phase not resolved within max_points={max_points}")
        seg = np.repeat(big, parts - 1)
        first = np.repeat(np.cumsum(parts - 1) - (parts - 1), parts - 1)  # index of each run's first new point
        frac = (np.arange(seg.size) - first + 1) / np.repeat(parts, parts - 1)
        mid = z[seg] + frac * dz[seg]
        pm, rm, ok = _phase(system, mid)
        if not ok:
            return ZeroCount(None, rect, z.size, "det Delta vanished or overflowed on the contour")
        at = seg + 1
        z, ph, rate = np.insert(z, at, mid), np.insert(ph, at, pm), np.insert(rate, at, rm)
    half = float(np.sum(np.angle(ph[1:] * ph[:-1].conj()))) / math.pi
    count = int(round(half))
    if abs(half - count) > 0.25:  # f is real at both ends: the half-turn count must be an integer
        return ZeroCount(None, rect, z.size, f"phase over the upper half is {half:.3f} pi, not a multiple of pi")
    return ZeroCount(count, rect, 2 * z.size - 2,
                     f"argument principle: {count} roots, {2 * z.size - 2} boundary samples (upper half mirrored)")


def unstable_root_count(system: DelaySystem, *, sigma: float = 0.0, max_points: int = 20000) -> ZeroCount:
    """Number of characteristic roots with ``Re(lam) > sigma`` (argument principle).

    A stability certificate that needs no root to be located: every root with
    ``Re(lam) >= sigma`` satisfies ``|lam| <= rho = ||A0|| + sum_k ||A_k||
    exp(-sigma tau_k)`` (take norms in ``lam v = A0 v + sum A_k e^{-lam tau_k} v``),
    so the rectangle ``[sigma, max(sigma, rho) + 1] x [-(1.05 rho + 1), 1.05 rho + 1]``
    holds all of them and :func:`count_zeros` counts them.  ``count == 0``
    with ``sigma = 0`` certifies that the system is exponentially stable
    (``count is None``: a sample hit a root or the phase was not resolved).

    Examples
    --------
    ``x' = 2 x - 2.1 x(t - tau)`` is stable for ``tau < 0.4839`` (Example 3.1):

    >>> unstable_root_count(DelaySystem([[2.0]], [([[-2.1]], 0.45)])).count
    0
    >>> unstable_root_count(DelaySystem([[2.0]], [([[-2.1]], 0.55)])).count
    2
    """
    sigma = float(sigma)
    if not math.isfinite(sigma):
        raise InvalidValueError(f"sigma must be finite; got {sigma}")
    rho = float(np.linalg.norm(system.A0, 2)) + sum(
        float(np.linalg.norm(Ak, 2)) * math.exp(-sigma * tk) for Ak, tk in zip(system.matrices, system.delays))
    return count_zeros(system, sigma, max(sigma, rho) + 1.0, 1.05 * rho + 1.0, max_points=max_points)

