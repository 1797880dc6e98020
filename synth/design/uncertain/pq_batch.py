"""Batched (vectorized) evaluation of the ``p + r q`` search objective: many coordinates at once.

The same arithmetic as :meth:`~.pq_space.PQMaps.theta`, :func:`~.pq_space.exact_bound`
and :func:`~.pq_space.max_entry`, on a stack of ``K`` points: one call does the
matrix products, the stacked companion eigenvalue problems (``numpy.linalg.eigvals``
on a ``(K, m, m)`` array) and the Horner evaluations of all ``K`` points, so a
population search (:mod:`.pq_hop`) pays numpy's per-call overhead once per
population instead of once per point.

* :func:`batch_theta` -- ``theta`` of each row of ``X``;
* :func:`batch_bound` -- the exact symmetric bound of ``p + r q`` per row (the
  smallest ``|r|`` of a root on the imaginary axis, at ``s = 0`` or at
  ``s = jw`` where ``Im p(jw) conj q(jw) = 0``; :func:`~.pq_space.crossings`);
* :func:`batch_entry` -- the largest entry of :func:`~.pq_space.realize`'s
  realization (observable canonical or balanced real modal form, the smaller),
  computed per mode from the eigen-decomposition of the controller's
  companion matrix: a real pole ``l`` with residue row ``rho`` contributes
  ``max(|l|, sqrt(max|w B| |C v|))``, a complex pair ``a +- j b`` contributes
  ``max(|a|, |b|, sqrt(max|2 Re wB, 2 Im wB| max|Re Cv, Im Cv|))`` (``v`` the
  right, ``w`` the left eigenvector), exactly the balanced modal form's entries.

Nothing here is reported: the search's winner is realized and certified by
Lemma 2.1 (:func:`synth.verify.tolerable_bound`).
"""

from __future__ import annotations

import numpy as np

from .pq_space import R_CAP, PQMaps, crossings, max_entry

__all__ = ["batch_theta", "batch_pq", "batch_bound", "batch_entry"]


def _hurwitz_polys(U: np.ndarray) -> np.ndarray:
    """Rows of :func:`~.pq_space.hurwitz_poly` of each row of ``U`` (highest power first)."""
    K, deg = U.shape
    P = np.ones((K, 1))
    E = np.exp(U)
    for i in range(deg // 2):
        P = _conv_rows(P, np.column_stack([np.ones(K), E[:, 2 * i], E[:, 2 * i + 1]]))
    if deg % 2:
        P = _conv_rows(P, np.column_stack([np.ones(K), E[:, -1]]))
    return P


def _conv_rows(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    K, na = A.shape
    nb = B.shape[1]
    out = np.zeros((K, na + nb - 1))
    for j in range(nb):
        out[:, j:j + na] += A * B[:, j:j + 1]
    return out


def batch_theta(maps: PQMaps, X) -> np.ndarray:
    """``theta`` of every row of ``X`` (as :meth:`~.pq_space.PQMaps.theta`).

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> from synth.design.uncertain.pq_space import pq_maps
    >>> m = pq_maps(UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]]), 1)
    >>> X = np.random.default_rng(0).standard_normal((3, m.size))
    >>> bool(np.allclose(batch_theta(m, X), [m.theta(x) for x in X]))
    True
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    P = _hurwitz_polys(X[:, :maps.degree])
    return (P[:, 1:] - maps.c0) @ maps.theta_p.T + X[:, maps.degree:] @ maps.Z.T


def batch_pq(maps: PQMaps, Theta) -> tuple[np.ndarray, np.ndarray]:
    """``(P, Q)`` rows (highest power first) of every row of ``Theta`` (as :meth:`~.pq_space.PQMaps.pq`).

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> from synth.design.uncertain.pq_space import pq_maps
    >>> m = pq_maps(UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]]), 1)
    >>> th = np.arange(5.0)
    >>> P, Q = batch_pq(m, th[None])
    >>> bool(np.allclose(P[0], m.pq(th)[0]) and np.allclose(Q[0], m.pq(th)[1]))
    True
    """
    Theta = np.atleast_2d(Theta)
    K = Theta.shape[0]
    P = np.column_stack([np.ones(K), maps.c0 + Theta @ maps.G0.T])
    Q = np.column_stack([np.zeros(K), maps.dc + Theta @ maps.dG.T])
    return P, Q


def _signs(k: int) -> np.ndarray:
    return np.resize(np.array([1.0, -1.0]), k)


def _horner_rows(C: np.ndarray, V: np.ndarray) -> np.ndarray:
    """``sum_i C[k, i] V[k, :]^i`` (lowest power first) for every row ``k``."""
    Y = np.zeros_like(V)
    for i in range(C.shape[1] - 1, -1, -1):
        Y = Y * V + C[:, i:i + 1]
    return Y


def batch_bound(P, Q) -> np.ndarray:
    """Symmetric bound of ``p + r q`` per row (``p`` Hurwitz; at most ``R_CAP``), as :func:`~.pq_space.exact_bound`.

    Examples
    --------
    ``(s + 1)^3 + r`` is Hurwitz iff ``-1 < r < 8``; ``(s + 1)^3 + r s`` iff ``3 (3 + r) > 1``, ``r > -8/3``
    (rows of equal length, highest power first):

    >>> P, Q = [[1.0, 3.0, 3.0, 1.0], [1.0, 3.0, 3.0, 1.0]], [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]]
    >>> batch_bound(P, Q).round(12).tolist()
    [1.0, 2.666666666667]
    """
    P = np.atleast_2d(np.asarray(P, dtype=float))[:, ::-1]     # lowest power first
    Q = np.atleast_2d(np.asarray(Q, dtype=float))[:, ::-1]
    K, L = P.shape
    n_e, n_o = (L + 1) // 2, L // 2
    sign = _signs(max(n_e, 1))
    pe, po = P[:, 0::2] * sign[:n_e], P[:, 1::2] * sign[:n_o]
    qe, qo = Q[:, 0::2] * sign[:n_e], Q[:, 1::2] * sign[:n_o]
    out = np.full(K, R_CAP)
    with np.errstate(divide="ignore", invalid="ignore"):
        r0 = np.abs(P[:, 0] / Q[:, 0])
    out = np.where((Q[:, 0] != 0) & np.isfinite(r0), np.minimum(out, r0), out)
    if n_o == 0:
        return out
    F = _conv_rows(po, qe)
    G = _conv_rows(pe, qo)
    width = max(F.shape[1], G.shape[1])
    f = np.zeros((K, width))
    f[:, :F.shape[1]] += F
    f[:, :G.shape[1]] -= G
    big = np.max(np.abs(f), axis=1)
    # trim the trailing coefficients that vanish in every row (structural zeros)
    live = np.abs(f) > 1e-14 * big[:, None]
    cols = np.nonzero(np.any(live, axis=0))[0]
    if cols.size == 0 or cols[-1] < 1:
        return out
    f = f[:, :cols[-1] + 1]
    lead_ok = np.abs(f[:, -1]) > 1e-14 * big
    rows = np.nonzero(lead_ok)[0]
    for k in np.nonzero(~lead_ok)[0]:          # a row whose leading coefficient vanishes: the scalar path
        c = crossings(P[k, ::-1], Q[k, ::-1])
        if c.size:
            out[k] = min(out[k], c[0])
    if rows.size == 0:
        return out
    fr = f[rows]
    m = fr.shape[1] - 1
    if m == 1:
        vs = (-fr[:, 0] / fr[:, 1])[:, None].astype(complex)
    else:
        comp = np.zeros((rows.size, m, m))
        comp[:, 0, :] = -fr[:, -2::-1] / fr[:, -1:]
        comp[:, np.arange(1, m), np.arange(m - 1)] = 1.0
        with np.errstate(all="ignore"):
            vs = np.linalg.eigvals(comp)
    keep = (np.abs(vs.imag) <= 1e-7 * (1 + np.abs(vs))) & (vs.real > 0)
    v = np.where(keep, vs.real, 1.0)
    Pe, Po = _horner_rows(pe[rows], v), _horner_rows(po[rows], v)
    Qe, Qo = _horner_rows(qe[rows], v), _horner_rows(qo[rows], v)
    den = Qe * Qe + v * Qo * Qo
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.abs((Pe * Qe + v * Po * Qo) / den)
    r = np.where(keep & (den > 0) & np.isfinite(r), r, np.inf)
    out[rows] = np.minimum(out[rows], np.min(r, axis=1))
    return out


def batch_entry(order: int, n: int, Theta) -> np.ndarray:
    """Largest entry of :func:`~.pq_space.realize`'s realization per row (as :func:`~.pq_space.max_entry`).

    Examples
    --------
    >>> th = np.array([[300.0, 20000.0, 0, 0, 1, 1, 2, 2], [3.0, 2.0, 1, 0, 0, 1, 2, 0]])
    >>> bool(np.allclose(batch_entry(2, 2, th), [max_entry(2, 2, t) for t in th]))
    True
    """
    Theta = np.atleast_2d(np.asarray(Theta, dtype=float))
    K = Theta.shape[0]
    a_low = Theta[:, :order]
    nu = Theta[:, order:].reshape(K, order + 1, n)
    Dc = nu[:, 0]
    Np = (nu[:, 1:] - a_low[:, :, None] * Dc[:, None, :])[:, ::-1]     # (K, nc, n) canonical Bc rows
    top = np.max(np.abs(Dc), axis=1) if n else np.zeros(K)
    if order == 1:
        return np.maximum(np.maximum(top, np.abs(a_low[:, 0])), np.sqrt(np.max(np.abs(Np[:, 0]), axis=1)))
    canon = np.maximum.reduce([top, np.max(np.abs(a_low), axis=1), np.ones(K),
                               np.max(np.abs(Np), axis=(1, 2))])
    comp = np.zeros((K, order, order))
    comp[:, :, -1] = -a_low[:, ::-1]
    comp[:, np.arange(1, order), np.arange(order - 1)] = 1.0
    out = canon.copy()
    with np.errstate(all="ignore"):
        try:
            lam, V = np.linalg.eig(comp)
        except np.linalg.LinAlgError:
            return np.array([max_entry(order, n, t) for t in Theta])
        # the real basis T of the modal form: Re v for real eigenvalues and the first of a pair, Im v for the second
        cplx = np.abs(lam.imag) > 1e-12 * (1 + np.abs(lam))
        second = cplx & (lam.imag < 0)
        T = np.where(second[:, None, :], V.imag, V.real)
        ok = np.all(np.isfinite(T), axis=(1, 2))
        cond = np.full(K, np.inf)
        if np.any(ok):
            cond[ok] = np.linalg.cond(T[ok])
        ok &= cond <= 1e8
        # every conjugate pair must be complete (as the scalar pairing requires)
        ok &= np.sum(cplx & (lam.imag > 0), axis=1) == np.sum(second, axis=1)
        if not np.any(ok):
            return out
        idx = np.nonzero(ok)[0]
        W = np.linalg.inv(V[idx])                                     # left eigenvectors (rows)
        WB = W @ Np[idx].astype(complex)                              # (k, nc, n)
        Cv = V[idx, -1, :]                                            # Cc = e_last: (k, nc)
        lam_i, cplx_i = lam[idx], cplx[idx]
        first = cplx_i & (lam_i.imag > 0)
        # a real mode: T^-1 row = w (real), T col = v (real)
        bmax_real = np.max(np.abs(WB.real), axis=2)
        cmax_real = np.abs(Cv.real)
        # a pair: T^-1 rows = 2 Re w, -2 Im w; T cols = Re v, Im v
        bmax_pair = np.maximum(np.max(np.abs(2 * WB.real), axis=2), np.max(np.abs(2 * WB.imag), axis=2))
        cmax_pair = np.maximum(np.abs(Cv.real), np.abs(Cv.imag))
        blk_real = np.maximum(np.abs(lam_i.real), np.sqrt(bmax_real * cmax_real))
        blk_pair = np.maximum.reduce([np.abs(lam_i.real), np.abs(lam_i.imag), np.sqrt(bmax_pair * cmax_pair)])
        blk = np.where(~cplx_i, blk_real, np.where(first, blk_pair, 0.0))
        modal = np.max(blk, axis=1)
        good = np.isfinite(modal)
        out[idx[good]] = np.minimum(canon[idx[good]], np.maximum(top[idx[good]], modal[good]))
    return out
