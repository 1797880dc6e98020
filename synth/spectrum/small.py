"""Newton refinement for ``n <= 2`` in Python complex arithmetic (a few starts at a time).

For the handful of starts of a small loop, one numpy call on a short array
costs about a microsecond, as much as a whole scalar evaluation of
``det Delta``; so :func:`.newton.refine_roots_small` hands up to
``SCALAR_MAX`` starts to :func:`refine_scalar`, which iterates each start in
plain Python with the same stopping rule and the same residual:

* Newton on ``f = det Delta`` (closed form, ``f' `` likewise): stop once the
  step is at most ``tol * max(1, |lam|)``;
* for ``n = 2``, a start that this leaves unconverged (near a double root
  roundoff in ``f / f'`` keeps the step above ``tol``; it stops as soon as
  the steps no longer halve, from the fourth) is continued from its last iterate by the bordered Newton of :func:`.newton.refine_roots` on
  ``[Delta(lam) v; c^H v - 1] = 0`` (a 3 x 3 solve with partial pivoting);
* the residual is :func:`.newton.relative_residuals` (``sigma_min`` of the
  2 x 2 in closed form); a start that did not converge reports the better of
  the start and the last iterate.

For ``n = 2`` with one delay ``det Delta = z^2 - t0 z + d0 + e (b - t1 z) + q e^2``
(:func:`_one_delay`), and the loop runs in one tight function (:func:`_refine_one_delay`,
the same steps and residual).
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from ..systems import DelaySystem

__all__ = ["SCALAR_MAX", "refine_lists", "refine_scalar"]

#: Most starts refined by the scalar loop of :func:`.newton.refine_roots_small`.
SCALAR_MAX = 24


def _data(system: DelaySystem, norms):
    a0, ak = norms
    return (system.A0.reshape(-1).tolist(), [M.reshape(-1).tolist() for M in system.matrices], list(system.delays),
            float(a0), np.asarray(ak, dtype=float).reshape(-1).tolist())


def _one_delay(a, m) -> tuple[float, float, float, float, float]:
    """``det Delta = z^2 - t0 z + d0 + e (b - t1 z) + q e^2`` (``n = 2``, one delay, ``e = exp(-tau z)``):
    ``(t0, t1, d0, b, q)``."""
    return (a[0] + a[3], m[0] + m[3], a[0] * a[3] - a[1] * a[2], a[0] * m[3] + a[3] * m[0] - a[1] * m[2] - a[2] * m[1],
            m[0] * m[3] - m[1] * m[2])


def _entries(lam: complex, a, mats, taus):
    """Entries of ``Delta(lam)`` and ``Delta'(lam)`` (row-major, ``n = 2``; may raise OverflowError)."""
    if len(taus) == 1:  # one delay: the loop below without the sums
        m, tk = mats[0], taus[0]
        e = cmath.exp(-lam * tk)
        et = tk * e
        return ((lam - a[0] - e * m[0], -a[1] - e * m[1], -a[2] - e * m[2], lam - a[3] - e * m[3]),
                (1.0 + et * m[0], et * m[1], et * m[2], 1.0 + et * m[3]))
    s0 = s1 = s2 = s3 = t0 = t1 = t2 = t3 = 0j
    for m, tk in zip(mats, taus):
        e = cmath.exp(-lam * tk)
        et = tk * e
        s0, s1, s2, s3 = s0 + e * m[0], s1 + e * m[1], s2 + e * m[2], s3 + e * m[3]
        t0, t1, t2, t3 = t0 + et * m[0], t1 + et * m[1], t2 + et * m[2], t3 + et * m[3]
    return (lam - a[0] - s0, -a[1] - s1, -a[2] - s2, lam - a[3] - s3), (1.0 + t0, t1, t2, 1.0 + t3)


def _det(lam: complex, a, mats, taus, n: int) -> tuple[complex, complex, float]:
    """``det Delta``, its derivative and ``||Delta||_F^2`` at one point (may raise OverflowError)."""
    if n == 1:
        s = t = 0j
        for m, tk in zip(mats, taus):
            e = cmath.exp(-lam * tk) * m[0]
            s += e
            t += tk * e
        d = lam - a[0] - s
        return d, 1.0 + t, abs(d) ** 2
    (d00, d01, d10, d11), (e00, e01, e10, e11) = _entries(lam, a, mats, taus)
    f = d00 * d11 - d01 * d10
    df = e00 * d11 + d00 * e11 - e01 * d10 - d01 * e10
    return f, df, abs(d00) ** 2 + abs(d01) ** 2 + abs(d10) ** 2 + abs(d11) ** 2


def _residual(lam: complex, data, n: int) -> float:
    """:func:`.newton.relative_residuals` at one point; ``inf`` on overflow."""
    a, mats, taus, a0, ak = data
    try:
        if n == 2 and len(taus) == 1:  # _det without the derivative
            m = mats[0]
            e = cmath.exp(-lam * taus[0])
            d00, d01, d10, d11 = lam - a[0] - e * m[0], -a[1] - e * m[1], -a[2] - e * m[2], lam - a[3] - e * m[3]
            f = d00 * d11 - d01 * d10
            fro = abs(d00) ** 2 + abs(d01) ** 2 + abs(d10) ** 2 + abs(d11) ** 2
        else:
            f, _, fro = _det(lam, a, mats, taus, n)
        if len(taus) == 1:
            scale = abs(lam) + a0 + ak[0] * math.exp(-lam.real * taus[0])
        else:
            scale = abs(lam) + a0 + sum(x * math.exp(-lam.real * t) for x, t in zip(ak, taus))
    except OverflowError:
        return math.inf
    af = abs(f)
    if n == 1:
        smin = af
    else:
        smax = math.sqrt(0.5 * (fro + math.sqrt(max(fro * fro - 4.0 * af * af, 0.0))))
        smin = af / smax if smax > 0 else 0.0
    res = smin / max(scale, 1e-300)
    return res if math.isfinite(res) else math.inf


def _solve3(M: list[list[complex]], r: list[complex]) -> list[complex] | None:
    """``M x = r`` for a 3 x 3 complex system (Gaussian elimination, partial pivoting); None if singular."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = M
    r0, r1, r2 = r
    # pivot on column 0
    m0, m1, m2 = abs(a0), abs(b0), abs(c0)
    if m1 > m0 and m1 >= m2:
        a0, a1, a2, r0, b0, b1, b2, r1 = b0, b1, b2, r1, a0, a1, a2, r0
    elif m2 > m0 and m2 > m1:
        a0, a1, a2, r0, c0, c1, c2, r2 = c0, c1, c2, r2, a0, a1, a2, r0
    if a0 == 0:
        return None
    q, w = b0 / a0, c0 / a0
    b1, b2, r1 = b1 - q * a1, b2 - q * a2, r1 - q * r0
    c1, c2, r2 = c1 - w * a1, c2 - w * a2, r2 - w * r0
    if abs(c1) > abs(b1):  # pivot on column 1
        b1, b2, r1, c1, c2, r2 = c1, c2, r2, b1, b2, r1
    if b1 == 0:
        return None
    q = c1 / b1
    c2, r2 = c2 - q * b2, r2 - q * r1
    if c2 == 0:
        return None
    x2 = r2 / c2
    x1 = (r1 - b2 * x2) / b1
    return [(r0 - a1 * x1 - a2 * x2) / a0, x1, x2]


def _null_vector(d) -> tuple[complex, complex]:
    """Unit right singular vector of the smallest singular value of the 2 x 2 ``d`` (row-major)."""
    d00, d01, d10, d11 = d
    p = abs(d00) ** 2 + abs(d10) ** 2
    r = abs(d01) ** 2 + abs(d11) ** 2
    q = d00.conjugate() * d01 + d10.conjugate() * d11  # (Delta^H Delta)_{01}
    mu = 0.5 * (p + r) - math.sqrt(0.25 * (p - r) ** 2 + abs(q) ** 2)
    u, w = (q, mu - p), (mu - r, q.conjugate())
    v = u if abs(u[0]) ** 2 + abs(u[1]) ** 2 >= abs(w[0]) ** 2 + abs(w[1]) ** 2 else w
    nv = math.hypot(abs(v[0]), abs(v[1]))
    return (v[0] / nv, v[1] / nv) if nv > 0 else (1.0 + 0j, 0j)


def _bordered(lam: complex, on_axis: bool, a, mats, taus, tol: float, maxiter: int) -> tuple[complex, bool]:
    """Bordered Newton of :func:`.newton.refine_roots` (``n = 2``) from ``lam``: ``(lam, converged)``."""
    try:
        v0, v1 = _null_vector(_entries(lam, a, mats, taus)[0])
    except OverflowError:
        return lam, False
    c0, c1 = v0.conjugate(), v1.conjugate()  # the row c^H
    for _ in range(maxiter):
        try:
            (d00, d01, d10, d11), (e00, e01, e10, e11) = _entries(lam, a, mats, taus)
        except OverflowError:
            return lam, False
        x = _solve3([[d00, d01, e00 * v0 + e01 * v1], [d10, d11, e10 * v0 + e11 * v1], [c0, c1, 0j]],
                    [-(d00 * v0 + d01 * v1), -(d10 * v0 + d11 * v1), 1.0 - (c0 * v0 + c1 * v1)])
        if x is None or not (cmath.isfinite(x[0]) and cmath.isfinite(x[1]) and cmath.isfinite(x[2])):
            return lam, False
        new = lam + x[2]
        if on_axis:
            new = complex(new.real, 0.0)
        if not cmath.isfinite(new):
            return lam, False
        lam, v0, v1 = new, v0 + x[0], v1 + x[1]
        if abs(x[2]) <= tol * max(1.0, abs(new)):
            return lam, True
    return lam, False


def refine_scalar(system: DelaySystem, lam0: np.ndarray, real: np.ndarray, tol: float, maxiter: int, norms,
                  cap: np.ndarray | None = None):
    """:func:`.newton.refine_roots_small` one start at a time: ``(lam, residual, converged)``.

    ``norms``: the bounds of :func:`.newton.spectral_norm_bounds` (they scale the residual);
    ``cap``: per start, fewer steps than ``maxiter`` (no bordered phase; reported at the start
    unless converged).

    Examples
    --------
    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> lam, res, ok = refine_scalar(s, np.array([-0.3 + 1.3j]), np.array([False]), 1e-13, 30, (0.0, [1.0]))
    >>> np.round(lam, 6), bool(ok[0]), bool(res[0] < 1e-14)
    (array([-0.318132+1.337236j]), True, True)
    """
    out, res, conv = refine_lists(system, lam0.tolist(), real.tolist(), tol, maxiter, norms, cap)
    return np.array(out, dtype=complex), np.array(res, dtype=float), np.array(conv, dtype=bool)


def refine_lists(system: DelaySystem, lam0: list, real: list, tol: float, maxiter: int, norms, cap=None):
    """:func:`refine_scalar` on Python lists (starts, on-axis flags): three lists ``(lam, residual, converged)``."""
    n = system.n
    caps = [maxiter] * len(lam0) if cap is None else [min(maxiter, int(c)) for c in cap]
    if n == 2 and len(system.delays) == 1:
        return _refine_one_delay(system, lam0, real, tol, maxiter, norms, caps)
    data = _data(system, norms)
    a, mats, taus = data[:3]
    out, res, conv = [], [], []
    for z0, on_axis, steps in zip(lam0, real, caps):
        lam, ok, prev = z0, False, math.inf
        for it in range(steps):
            try:
                if n == 2:  # (the f and f' of _det, without ||Delta||_F)
                    (d00, d01, d10, d11), (e00, e01, e10, e11) = _entries(lam, a, mats, taus)
                    step = -(d00 * d11 - d01 * d10) / (e00 * d11 + d00 * e11 - e01 * d10 - d01 * e10)
                else:
                    f, df, _ = _det(lam, a, mats, taus, n)
                    step = -f / df
            except (OverflowError, ZeroDivisionError):
                break
            new = lam + step
            if on_axis:
                new = complex(new.real, 0.0)
            if not (cmath.isfinite(new) and cmath.isfinite(step)):
                break
            lam = new
            ok = abs(step) <= tol * max(1.0, abs(new))
            if ok:
                break
            if n == 2 and it >= 3 and abs(step) > 0.5 * prev:  # not quadratic: roundoff near a double root
                break
            prev = abs(step)
        if not ok and n == 2 and 0 < steps == maxiter:  # (a capped start is not worth it)
            lam, ok = _bordered(lam, on_axis, a, mats, taus, tol, steps)
        r = _residual(lam, data, n)
        if not ok:  # report the better of the start and the last iterate (a capped start: the start)
            r0 = _residual(z0, data, n)
            if not r < r0 or steps < maxiter:
                lam, r = z0, r0
        out.append(lam)
        res.append(r)
        conv.append(ok)
    return out, res, conv


def _refine_one_delay(system: DelaySystem, lam0: list, real: list, tol: float, maxiter: int, norms, caps: list):
    """:func:`refine_lists` for ``n = 2`` and one delay (``caps``: steps per start, at most ``maxiter``):
    the same steps, stops and residual (Newton on the closed form of :func:`_one_delay`,
    :func:`_bordered` where an uncapped start stalls) in one tight loop."""
    a, m = system.A0.ravel().tolist(), system.matrices[0].ravel().tolist()
    mats, taus = [m], list(system.delays)
    t0, t1, d0, b, q = _one_delay(a, m)
    tau, a0, ak0 = taus[0], float(norms[0]), float(np.asarray(norms[1], dtype=float).reshape(-1)[0])
    data = a, mats, taus, a0, [ak0]
    m0, m1, m2, m3 = m
    out, res, conv = [], [], []
    for z0, on_axis, steps in zip(lam0, real, caps):
        lam, ok, prev = z0, False, math.inf
        for it in range(steps):
            try:
                e = cmath.exp(-lam * tau)
                qe = q * e
                w = b - t1 * lam + qe
                step = -(lam * (lam - t0) + d0 + e * w) / (2.0 * lam - t0 - e * (t1 + tau * (w + qe)))
            except (OverflowError, ZeroDivisionError):
                break
            new = lam + step
            if on_axis:
                new = complex(new.real, 0.0)
            if not (cmath.isfinite(new) and cmath.isfinite(step)):
                break
            lam = new
            size = abs(step)
            ok = size <= tol * max(1.0, abs(new))
            if ok:
                break
            if it >= 3 and size > 0.5 * prev:  # not quadratic: roundoff near a double root
                break
            prev = size
        if not ok and 0 < steps == maxiter:  # (a capped start is not worth it)
            lam, ok = _bordered(lam, on_axis, a, mats, taus, tol, steps)
        try:  # _residual
            e = cmath.exp(-lam * tau)
            d00, d01, d10, d11 = lam - a[0] - e * m0, -a[1] - e * m1, -a[2] - e * m2, lam - a[3] - e * m3
            af = abs(d00 * d11 - d01 * d10)
            fro = abs(d00) ** 2 + abs(d01) ** 2 + abs(d10) ** 2 + abs(d11) ** 2
            smax = math.sqrt(0.5 * (fro + math.sqrt(max(fro * fro - 4.0 * af * af, 0.0))))
            r = (af / smax if smax > 0 else 0.0) / max(abs(lam) + a0 + ak0 * math.exp(-lam.real * tau), 1e-300)
            r = r if math.isfinite(r) else math.inf
        except OverflowError:
            r = math.inf
        if not ok:  # report the better of the start and the last iterate (a capped start: the start)
            r0 = _residual(z0, data, 2)
            if not r < r0 or steps < maxiter:
                lam, r = z0, r0
        out.append(lam)
        res.append(r)
        conv.append(ok)
    return out, res, conv
