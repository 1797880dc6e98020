"""One lean certified pass for the abscissa of ``n <= 2`` systems (the default of :func:`.roots.spectral_abscissa`).

The steps of :func:`.search.attempt` with ``count = 1`` and the default options, with the
numpy calls of a small system cut down (each costs about a microsecond on short arrays,
as much as the arithmetic):

1. the lean degree and region of :func:`.search._eigen_stage`, one dense ``eig`` per degree;
2. the starts in the region, refined by :func:`.small.refine_scalar` (the certified Newton),
   folded as :func:`.search.distinct_roots` folds them (the starts left of the region are not
   refined: a root they would have found in the region makes the count disagree);
3. the argument-principle count of :func:`.certificate.count_zeros` in the same rectangle:
   ``det Delta`` in the closed form ``lam^2 - lam tr M(e) + det M(e)`` of a ``2 x 2``
   (``M(e) = A0 + sum_k e_k A_k``, ``e_k = exp(-lam tau_k)``; ``tr`` and ``det`` are
   polynomials in the ``e_k`` with precomputed coefficients), the refined roots divided out
   at once, and the first sampling of ``count_zeros`` checked against its resolution rule
   (the phase step and the rate bound ``|dz| |g'/g|`` at most ``max_phase_step``).  When that
   sampling does not resolve the phase, :func:`.certificate.count_zeros` itself counts.

The value is returned only if the pass is certified in the sense of :mod:`.search` (the
returned root converged with a small residual, lies right of the counted region, and the
count equals the distinct good roots found there); otherwise None, and the caller runs the
general path with its escalation.
"""

from __future__ import annotations

import math

import numpy as np

from ..systems import DelaySystem
from .certificate import DENSE_SMALL, _inner_poles, count_zeros
from .degree import DEGREE_SLOPE, RootBounds
from .eigs import _dense
from .search import _offset, target_degree
from .small import refine_scalar

__all__ = ["det_coefficients", "det_terms", "small_abscissa"]


def _bil(X: list, Y: list) -> float:
    """``B(X, Y) = X00 Y11 + X11 Y00 - X01 Y10 - X10 Y01`` of row-major ``2 x 2`` (``det X = B(X, X) / 2``)."""
    return X[0] * Y[3] + X[3] * Y[0] - X[1] * Y[2] - X[2] * Y[1]


def det_coefficients(system: DelaySystem) -> tuple:
    """Coefficients of ``det Delta`` and its derivative as polynomials in the ``e_k = exp(-lam tau_k)``.

    For ``n = 2``, ``det(lam I - M) = lam^2 - lam tr M + det M`` with ``tr M = t0 + sum t_k e_k``
    and ``det M = d0 + sum_k B(A0, A_k) e_k + sum_{k <= l} q_kl e_k e_l``; the columns of the
    returned matrix give ``tr M``, ``det M`` and their ``lam``-derivatives (``de_k/dlam =
    -tau_k e_k``) on the monomials ``e_k`` and ``e_k e_l``.  For ``n = 1``: ``M`` itself and its
    derivative.  Returns ``(n, -taus, I, J, C, c0)``.
    """
    taus = system.delays
    K = len(taus)
    if system.n == 1:
        m = [float(A[0, 0]) for A in system.matrices]
        C = np.array([[x, -t * x] for x, t in zip(m, taus)], dtype=complex)
        return 1, -np.array(taus), (), (), C, np.array([float(system.A0[0, 0]), 0.0], complex)
    a = system.A0.reshape(-1).tolist()
    mats = [A.reshape(-1).tolist() for A in system.matrices]
    rows = [[m[0] + m[3], _bil(a, m), -t * (m[0] + m[3]), -t * _bil(a, m)] for m, t in zip(mats, taus)]
    I, J = [], []
    for i in range(K):
        for j in range(i, K):
            q = _bil(mats[i], mats[j]) * (0.5 if i == j else 1.0)
            rows.append([0.0, q, 0.0, -(taus[i] + taus[j]) * q])
            I.append(i)
            J.append(j)
    c0 = np.array([a[0] + a[3], a[0] * a[3] - a[1] * a[2], 0.0, 0.0], complex)
    return 2, -np.array(taus), np.array(I), np.array(J), np.array(rows, dtype=complex), c0


def det_terms(coef: tuple, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``det Delta(z)`` and its derivative from :func:`det_coefficients` (vectorized; may overflow to inf/nan).

    Examples
    --------
    >>> s = DelaySystem([[0.0, 1.0], [-2.0, -1.0]], [([[0.0, 0.0], [0.5, 0.3]], 1.0)])
    >>> z = np.array([0.3 + 2.0j])
    >>> f, df = det_terms(det_coefficients(s), z)
    >>> bool(np.isclose(f[0], np.linalg.det(s.char_matrix(z[0]))))
    True
    """
    n, nt, I, J, C, c0 = coef
    E = np.exp(np.multiply.outer(z, nt))
    if n == 1:
        R = E @ C
        return z - c0[0] - R[:, 0], 1.0 + R[:, 1]
    W = np.concatenate((E, E[:, I] * E[:, J]), axis=1) if len(I) > 1 else np.concatenate((E, E * E), axis=1)
    R = W @ C + c0
    t = R[:, 0]
    return z * (z - t) + R[:, 1], 2.0 * z - t - z * R[:, 2] + R[:, 3]


def _count(system: DelaySystem, coef, sigma: float, sigma_hi: float, rho: float, poles: np.ndarray):
    """Zeros of ``det Delta`` in the rectangle: the first sampling of :func:`.certificate.count_zeros`
    with ``poles`` divided out, or (unresolved there) ``count_zeros`` itself."""
    W = sigma_hi - sigma
    per = 2.0 * rho + W
    h = min(2.0 * per / 64.0, 0.5 / max(system.tau_max, 1e-12), 0.25 * (1.0 + min(W, 2.0 * rho))) / DENSE_SMALL
    c1, c2 = max(4, math.ceil(rho / h)), max(4, math.ceil(W / h))
    if 2 * c1 + c2 + 1 <= 4000:
        knots = [0, c1, c1 + c2, 2 * c1 + c2]
        z = np.interp(np.arange(knots[-1] + 1.0), knots,
                      [sigma_hi, complex(sigma_hi, rho), complex(sigma, rho), sigma])
        with np.errstate(all="ignore"):
            f, df = det_terms(coef, z)
            if poles.size:
                d = np.subtract.outer(z, poles)
                g, ld = f / d.prod(axis=1), df / f - (1.0 / d).sum(axis=1)
            else:
                g, ld = f, df / f
            ag = np.abs(g)
            u = g / ag
            rate = np.abs(ld)
            dphi = np.angle(u[1:] * u[:-1].conj())
            need = np.maximum(np.abs(dphi), np.abs(z[1:] - z[:-1]) * np.maximum(rate[1:], rate[:-1]))
            # resolved: every sample finite and nonzero, every segment within the rule (NaN fails)
            if ag.min() > 1e-300 and ag.max() < math.inf and need.max() <= math.pi / 4:
                half = float(dphi.sum()) / math.pi
                wind = round(half)
                if abs(half - wind) <= 0.25:
                    return int(wind) + int(poles.size)
    return count_zeros(system, sigma, sigma_hi, rho, poles=poles).count


def _eigen(system: DelaySystem, bounds: RootBounds, max_degree: int):
    """:func:`.search._eigen_stage` for ``count = 1``, lean, default region: ``(ev, N, sig, rho)`` or None."""
    T = system.tau_max
    off = _offset(1, True)[0]
    N = min(max_degree, target_degree(bounds.modulus(-0.1), T, True, 1))
    for _ in range(12):
        ev = _dense(system, N)
        r_res = max((N - off) / (DEGREE_SLOPE * T), 0.0)
        pool = ev[np.abs(ev) <= max(r_res, 1e-300)]
        ref = float((pool if pool.size else ev).real.max())
        sig = ref - 0.1 * (1.0 + abs(ref))
        rho = bounds.modulus(sig)
        n_req = target_degree(rho, T, True, 1)
        if n_req > N:
            if N >= max_degree:
                return None  # capped: the general path says so
            N = min(n_req, max_degree)
            continue
        return ev, N, sig, rho
    return None


def small_abscissa(system: DelaySystem, bounds: RootBounds, norms, max_degree: int) -> float | None:
    """Certified spectral abscissa of an ``n <= 2`` system with delays in one lean pass, or None.

    ``bounds``, ``norms``: :func:`.degree.root_bounds` and :func:`.newton.spectral_norm_bounds`.
    None when the pass is not certified (the caller then runs :func:`.roots.rightmost_roots`).

    Examples
    --------
    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> from synth.spectrum.degree import root_bounds
    >>> from synth.spectrum.newton import spectral_norm_bounds
    >>> nb = spectral_norm_bounds(s)
    >>> round(small_abscissa(s, root_bounds(s, nb), nb, 160), 6)
    -0.318132
    """
    stage = _eigen(system, bounds, max_degree)
    if stage is None:
        return None
    ev, _, sig, rho = stage
    left = ev.real >= sig - 0.05 * (1.0 + abs(sig))
    # the starts of search.attempt in the region; its starts left of the region (the three rightmost
    # estimates are always refined there) are left out: a root they would add to the region is then
    # missing from `found`, the count disagrees, and the general path refines them
    cand = ev[left & (np.abs(ev) <= 1.1 * rho + 1.0) & (ev.imag >= 0)]
    lam, res, ok = refine_scalar(system, cand, cand.imag == 0, 1e-13, 30, norms)
    good = []  # folded onto Im >= 0 as distinct_roots folds them; de-duplicated at 1e-8
    best = None
    for z, r, g in zip(lam.tolist(), res.tolist(), ok.tolist()):
        if z.imag < 0:
            z = z.conjugate()
        scale = max(1.0, abs(z))
        g = g and r <= 1e-9
        if abs(z.imag) <= 1e-14 * scale:
            z = complex(z.real, 0.0)
        elif g and abs(z.imag) <= 0.5e-8 * scale:
            return None  # a pair the general path merges into one real root (and reports)
        if best is None or z.real > best[0].real or (z.real == best[0].real and z.imag > best[0].imag):
            best = (z, g)
        if g and all(abs(z - k) > 1e-8 * scale for k in good):
            good.append(z)
    if best is None or not best[1] or not best[0].real > sig + 1e-3 * (1.0 + abs(sig)):
        return None
    found = sum(2 if z.imag > 0 else 1 for z in good if z.real > sig)
    pad = lambda x: x + 0.02 * abs(x) + 0.1  # as search._count
    hi = max(pad(bounds.real_max(sig)), sig + 0.1 * (1.0 + abs(sig)))
    height = pad(min(bounds.imag_max(sig), bounds.modulus(sig)))
    if not (math.isfinite(hi) and math.isfinite(height)):
        return None
    poles = _inner_poles(good, sig, hi, height)
    count = _count(system, det_coefficients(system), sig, hi, height, poles)
    return float(best[0].real) if count is not None and count == found else None
