"""Branch and bound: no root of ``det Delta(-sigma + j w; r, t)`` in a box of ``(w, r, t)``.

``Delta(s; r, t) = s I - (P0 + r Q0) - sum_k (P_k + r Q_k) e^{-s t tau_k}``
on the line ``s = -sigma + j w``.  ``sigma_min`` is 1-Lipschitz in the matrix
(Weyl's inequality for singular values), so on a cell with centre ``c`` and
half-widths ``h``

    sigma_min(Delta(p)) >= sigma_min(Delta(c)) - (L_w h_w + L_r h_r + L_t h_t)

for every ``p`` of the cell (mean-value theorem along one coordinate at a
time), with bounds of the partial derivatives over the cell (``|e^{-s t
tau}| = e^{sigma t tau}``, ``n_k >= ||P_k + r Q_k||`` on the cell)::

    ||dDelta/dw|| <= 1 + sum_k t tau_k n_k e^{sigma t tau_k}
    ||dDelta/dr|| <= ||Q0|| + sum_k ||Q_k|| e^{sigma t tau_k}
    ||dDelta/dt|| <= |s| sum_k tau_k n_k e^{sigma t tau_k}

(``t``, ``|s|`` at their largest on the cell).  A cell whose centre value
beats the bound (plus a rounding allowance) holds no root; the others are
halved along the coordinate with the largest term.  The ``w`` range is
``[0, W]``, ``W = max_r ||P0 + r Q0|| + sum_k max_r ||P_k + r Q_k|| e^{sigma
t_max tau_k}``: a root with ``Re s >= -sigma`` has ``|s| <= W``; real matrices
make ``w >= 0`` enough.  This is the D-subdivision argument (Neimark; Sipahi
& Olgac's cluster treatment) with an exclusion test in place of a crossing
formula, in the spirit of interval branch-and-bound root exclusion (Moore;
Kearfott, *Rigorous Global Search*, 1996).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BoxResult", "exclude_roots"]

#: rounding allowance: a cell counts as root-free only when its margin exceeds
#: ``ROUND * (1 + |s| + W)`` (``sigma_min`` and the norms are computed in floating point)
ROUND = 1e-11
#: a centre with ``sigma_min <= NEAR * (1 + |s| + W)`` is reported as (numerically) a root
NEAR = 1e-9
#: cells evaluated per numpy batch
BATCH = 50000


@dataclass(frozen=True)
class BoxResult:
    """Outcome of :func:`exclude_roots`.

    Attributes
    ----------
    excluded : bool
        Every cell was cleared: no root on the line in the box.
    cells : int
        Cells evaluated.
    W : float
        Frequency bound.
    near_root : tuple or None
        ``(w, r, t, sigma_min)`` of a centre that is numerically a root.
    worst : tuple of (r, t)
        Parameters of the uncleared cells with the smallest ``sigma_min`` (when not excluded).
    min_margin : float
        Smallest ``sigma_min(centre) - bound`` over the cleared cells.
    depth : int
        Rounds of subdivision.
    eta : float
        Residual bound of the similarity (0 without preconditioning).
    cond : float
        Largest condition number of a similarity (1 without).
    slabs : int
        ``r``-slabs searched (each with its own similarity).
    """

    excluded: bool
    cells: int
    W: float
    near_root: tuple | None
    worst: tuple
    min_margin: float
    depth: int
    eta: float = 0.0
    cond: float = 1.0
    slabs: int = 1


def _delta(fam, s, r, t) -> tuple[np.ndarray, np.ndarray]:
    """``Delta(s; r, t)`` and ``dDelta/dr`` for arrays ``s, r, t`` of one length."""
    n = fam.n
    D = s[:, None, None] * np.eye(n) - (fam.P0[None] + r[:, None, None] * fam.Q0[None])
    D1 = np.broadcast_to(-fam.Q0.astype(complex), D.shape).copy()
    for Pk, Qk, tk in zip(fam.P, fam.Q, fam.taus):
        e = np.exp(-s * t * tk)[:, None, None]
        D = D - (Pk[None] + r[:, None, None] * Qk[None]) * e
        D1 = D1 - Qk[None] * e
    return D, D1


def _jacobians(fam, s, r, t):
    """``Delta`` and its partial derivatives in ``w``, ``r``, ``t`` at arrays ``s = -sigma + j w, r, t``."""
    n = fam.n
    eye = np.eye(n)
    D = s[:, None, None] * eye - (fam.P0[None] + r[:, None, None] * fam.Q0[None])
    Jw = np.broadcast_to(1j * eye, D.shape).copy()
    Jr = np.broadcast_to(-fam.Q0.astype(complex), D.shape).copy()
    Jt = np.zeros(D.shape, complex)
    for Pk, Qk, tk in zip(fam.P, fam.Q, fam.taus):
        e = np.exp(-s * t * tk)[:, None, None]
        Ak = Pk[None] + r[:, None, None] * Qk[None]
        D = D - Ak * e
        Jw = Jw + (1j * t * tk)[:, None, None] * Ak * e
        Jr = Jr - Qk[None] * e
        Jt = Jt + (s * tk)[:, None, None] * Ak * e
    return D, Jw, Jr, Jt


def spectral_norms(A: np.ndarray) -> np.ndarray:
    """``||A||_2`` of each matrix of a stack ``(..., n, n)``: ``sqrt(lambda_max(A^H A))``.

    ``n = 1``: ``|a|``; ``n = 2``: the closed form ``(a + c)/2 + sqrt(((a - c)/2)^2 + |b|^2)`` of the
    Hermitian ``A^H A = [[a, b], [b*, c]]`` (a sum of non-negative terms: a few ulps relative); larger ``n``:
    LAPACK's Hermitian eigenvalues (backward stable, so ``lambda_max`` to a few ulps of ``||A||^2``).
    Agrees with the largest singular value to ~1e-15 relative (tested); faster than a batched SVD.

    Examples
    --------
    >>> float(spectral_norms(np.array([[[3.0, 0.0], [4.0, 0.0]]]))[0])
    5.0
    """
    n = A.shape[-1]
    if n == 1:
        return np.abs(A[..., 0, 0])
    H = np.matmul(np.swapaxes(A.conj(), -1, -2), A)
    if n == 2:
        a, c, b = H[..., 0, 0].real, H[..., 1, 1].real, H[..., 0, 1]
        lam = 0.5 * (a + c) + np.sqrt((0.5 * (a - c)) ** 2 + (b.real ** 2 + b.imag ** 2))
    else:
        lam = np.linalg.eigvalsh(H)[..., -1]
    return np.sqrt(np.maximum(lam, 0.0))


def _second_order(fam, s, r, t, h, X, Jw, Jr, Jt, sm, rest, nk, ek, taus, qk, tmax, smax):
    """``||X^{-1}||``-free first-order terms ``||X^{-1} J_i|| h_i`` plus the second-order remainder.

    ``Delta(c + d) = X + sum_i J_i d_i + Rem``, ``||Rem|| <= 1/2 sum_ij M_ij h_i h_j`` with ``M_ij``
    bounds of the second derivatives over the cell (``d2/dr2 = 0``)::

        M_ww = sum t^2 tau^2 n e,  M_wt = sum tau n e (1 + t |s| tau),  M_tt = |s|^2 sum tau^2 n e,
        M_wr = t sum tau q e,      M_rt = |s| sum tau q e

    ``X + E`` is nonsingular when ``||X^{-1} E|| < 1``; returns that bound (per cell) and the
    per-coordinate first-order parts (for the choice of the split).
    """
    M, n = X.shape[0], X.shape[1]
    G = np.linalg.solve(X, np.concatenate([Jw, Jr, Jt], axis=2))
    nrm = spectral_norms(G.reshape(M, n, 3, n).transpose(0, 2, 1, 3)) * (1.0 + 1e-9)
    first = nrm * h
    tt = taus[None, :]
    a = nk * ek
    Mww = np.sum(tmax[:, None] ** 2 * tt ** 2 * a, axis=1)
    Mwt = np.sum(tt * a * (1.0 + tmax[:, None] * smax[:, None] * tt), axis=1)
    Mtt = smax ** 2 * np.sum(tt ** 2 * a, axis=1)
    Mwr = tmax * np.sum(tt * qk[None, :] * ek, axis=1)
    Mrt = smax * np.sum(tt * qk[None, :] * ek, axis=1)
    hw, hr, ht = h[:, 0], h[:, 1], h[:, 2]
    rem = 0.5 * (Mww * hw ** 2 + Mtt * ht ** 2) + Mwt * hw * ht + Mwr * hw * hr + Mrt * hr * ht
    rel = first.sum(axis=1) + (rem + rest) / sm
    return rel, first


def _smin(fam, s, r, t) -> np.ndarray:
    """``sigma_min(Delta(s; r, t))`` for arrays ``s, r, t`` of one length."""
    D, _ = _delta(fam, s, r, t)
    if fam.n == 1:
        return np.abs(D[:, 0, 0])
    return np.linalg.svd(D, compute_uv=False)[:, -1]


def _modal(fam, r: float):
    """A real similarity ``V`` that block-diagonalizes the delay-free loop matrix at ``r`` (or ``None``).

    ``V^{-1} Delta V`` has the same determinant as ``Delta``; a nearly normal
    form makes ``sigma_min`` close to the distance to the roots, so far fewer
    cells are needed.  Returns ``(family', eta_0, eta_r, eta_k, eta_rk)``: the
    transformed family as computed in floating point and bounds of the
    residuals ``||V^{-1}(M V - V M')||`` of each matrix ``M``.
    """
    from scipy.linalg import cdf2rdf

    from .robust_family import AffineDelayFamily

    M = fam.P0 + r * fam.Q0 + sum((P + r * Q for P, Q in zip(fam.P, fam.Q)), np.zeros_like(fam.P0))
    try:
        ev, vec = np.linalg.eig(M)
        _, V = cdf2rdf(ev, vec)
        V = np.real(V)
        cond = np.linalg.cond(V)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.isfinite(cond) or cond > 1e6:
        return None
    Vi = np.linalg.inv(V)
    vi = float(np.linalg.norm(Vi, 2))

    def tr(X):
        Y = Vi @ X @ V
        res = vi * float(np.linalg.norm(X @ V - V @ Y, 2)) + 1e-14 * vi * float(np.linalg.norm(V, 2)) * float(np.linalg.norm(X, 2))
        return Y, res

    P0, e0 = tr(fam.P0)
    Q0, f0 = tr(fam.Q0)
    terms, ek, fk = [], [], []
    for P, Q, tk in zip(fam.P, fam.Q, fam.taus):
        Pt, a = tr(P)
        Qt, b = tr(Q)
        terms.append((Pt, Qt, tk))
        ek.append(a)
        fk.append(b)
    return AffineDelayFamily(P0, Q0, terms), e0, f0, np.array(ek), np.array(fk), float(cond)


def _precondition(fam, r_lo, r_hi, t_hi, sigma):
    """``(family, eta, cond)``: the modal form of :func:`_modal` and its residual bound on the box."""
    mod = _modal(fam, 0.5 * (r_lo + r_hi))
    if mod is None:
        return fam, 0.0, 1.0
    fam2, e0, f0, ek, fk, cond = mod
    rmax = max(abs(r_lo), abs(r_hi))
    eta = e0 + rmax * f0 + float(np.sum((ek + rmax * fk) * np.exp(sigma * t_hi * np.array(fam2.taus))))
    return fam2, eta, cond


def _split(c, h, tb):
    """Halve each cell along the coordinate with the largest bound term."""
    d = np.argmax(tb, axis=1)
    idx = np.arange(h.shape[0])
    half = h.copy()
    half[idx, d] *= 0.5
    shift = np.zeros_like(h)
    shift[idx, d] = half[idx, d]
    return [c - shift, c + shift], [half, half]


def _slabs(fam, r_lo: float, r_hi: float) -> int:
    """How many ``r``-slabs (each with its own similarity): more when ``r`` moves the matrices a lot."""
    if fam.n == 1:  # a 1 x 1 similarity changes nothing
        return 1
    nb = fam.norms(r_lo, r_hi)
    size = nb["N0"] + float(np.sum(nb["Nk"])) + 1e-300
    move = (r_hi - r_lo) * (nb["q0"] + float(np.sum(nb["qk"])))
    return int(min(16, max(1, math.ceil(move / (0.04 * size)))))


def exclude_roots(fam, r_lo: float, r_hi: float, t_lo: float, t_hi: float, sigma: float,
                  max_cells: int, precondition: bool = True) -> BoxResult:
    """Prove ``det Delta(-sigma + j w; r, t) != 0`` on ``[0, W] x [r_lo, r_hi] x [t_lo, t_hi]`` (module docstring).

    The ``r`` interval is cut into slabs (:func:`_slabs`), each searched with
    its own similarity (:func:`exclude_slab`); a slab that exhausts its share
    of ``max_cells`` is halved once more (up to three times).  The slabs cover
    the interval, so root-free slabs make a root-free box.
    """
    k = _slabs(fam, r_lo, r_hi) if precondition and r_hi > r_lo else 1
    edges = np.linspace(r_lo, r_hi, k + 1)
    todo = [(float(a), float(b), 0) for a, b in zip(edges[:-1], edges[1:])]
    cells, depth, margin, eta, cond, W = 0, 0, math.inf, 0.0, 1.0, 0.0
    done = 0
    while todo:
        a, b, level = todo.pop(0)
        share = max(1000, (max_cells - cells) // (len(todo) + 1))
        res = exclude_slab(fam, a, b, t_lo, t_hi, sigma, share, precondition=precondition)
        cells += res.cells
        depth, margin = max(depth, res.depth), min(margin, res.min_margin)
        eta, cond, W = max(eta, res.eta), max(cond, res.cond), max(W, res.W)
        if res.excluded:
            done += 1
            continue
        if res.near_root is not None or level >= 3 or cells >= max_cells or not precondition:
            return BoxResult(False, cells, W, res.near_root, res.worst, margin, depth, eta, cond, done + 1)
        m = 0.5 * (a + b)
        todo[:0] = [(a, m, level + 1), (m, b, level + 1)]
    return BoxResult(True, cells, W, None, (), margin, depth, eta, cond, done)


def cell_bounds(fam, nb: dict, c: np.ndarray, h: np.ndarray, sigma: float, eta: float = 0.0, cond: float = 1.0,
                W: float = 0.0, every: bool = False) -> dict:
    """Both exclusion bounds on cells with centres ``c = (w, r, t)`` and half-widths ``h`` (module docstring).

    Returns ``sm`` (``sigma_min`` at the centres), ``terms`` (``L_i h_i``), ``margin`` (``sm - sum
    terms - eta - rounding``: positive clears the cell), ``rel`` (the bound of ``||X^{-1}(Delta(p) -
    X)||`` plus the rounding/similarity share: below 1 clears the cell; ``inf`` where not computed),
    ``inv_terms`` (its first-order parts) and ``scale``.  ``every`` computes ``rel`` on every cell
    (by default only where the first test failed).  ``nb`` is ``fam.norms(...)`` of the box.
    """
    taus = np.array(fam.taus, dtype=float)
    Nk, pk, qk, q0 = nb["Nk"], nb["pk"], nb["qk"], nb["q0"]
    w, r, t = c[:, 0], c[:, 1], c[:, 2]
    s = -sigma + 1j * w
    X, Jw, Jr, Jt = _jacobians(fam, s, r, t)
    sv = np.abs(X[:, :, 0]) if fam.n == 1 else np.linalg.svd(X, compute_uv=False)
    sm, smax_X = sv[:, -1], sv[:, 0]
    tmax = t + h[:, 2]
    wmax = w + h[:, 0]
    rabs = np.maximum(np.abs(r - h[:, 1]), np.abs(r + h[:, 1]))
    nk = np.minimum(Nk[None, :], pk[None, :] + rabs[:, None] * qk[None, :]) if taus.size else np.zeros((c.shape[0], 0))
    ek = np.exp(sigma * tmax[:, None] * taus[None, :])
    Lw = 1.0 + np.sum(tmax[:, None] * taus[None, :] * nk * ek, axis=1)
    Lr = q0 + np.sum(qk[None, :] * ek, axis=1)
    Lt = np.hypot(sigma, wmax) * np.sum(taus[None, :] * nk * ek, axis=1)
    terms = np.stack([Lw * h[:, 0], Lr * h[:, 1], Lt * h[:, 2]], axis=1)
    scale = 1.0 + np.abs(s) + W
    margin = sm - terms.sum(axis=1) - eta - ROUND * scale * cond
    # second test: Delta(c + d) = X (I + X^{-1}(sum_i J_i d_i + Rem + E)), needs ||X^{-1}(...)|| < 1
    inv_terms = np.full((c.shape[0], 3), np.inf)
    rel = np.full(c.shape[0], np.inf)
    good = (sm > 1e-8 * smax_X) & (every | ~(margin > 0))
    if np.any(good):
        g = good
        rel[g], inv_terms[g] = _second_order(
            fam, s[g], r[g], t[g], h[g], X[g], Jw[g], Jr[g], Jt[g], sm[g],
            eta + ROUND * scale[g] * cond, nk[g], ek[g], taus, qk, tmax[g], np.hypot(sigma, wmax[g]))
    return {"sm": sm, "margin": margin, "rel": rel, "terms": terms, "inv_terms": inv_terms, "scale": scale}


def exclude_slab(fam, r_lo: float, r_hi: float, t_lo: float, t_hi: float, sigma: float,
                 max_cells: int, init: tuple[int, int, int] = (32, 4, 4), precondition: bool = True) -> BoxResult:
    """One slab of :func:`exclude_roots`: a single similarity, a single branch and bound.

    With ``precondition`` the search runs on ``V^{-1} Delta V`` (:func:`_modal`,
    same roots), and every cell must also beat the residual ``eta`` of the
    computed similarity: ``Delta = V (Delta' + E) V^{-1}`` with ``||E|| <= eta``,
    so ``sigma_min(Delta') > eta`` rules out a root of ``Delta``.
    """
    W = fam.norms(r_lo, r_hi, sigma, t_hi)["W"] * (1.0 + 1e-12) + 1e-300
    fam, eta, cond = _precondition(fam, r_lo, r_hi, t_hi, sigma) if precondition else (fam, 0.0, 1.0)
    nb = fam.norms(r_lo, r_hi, sigma, t_hi)
    taus = np.array(fam.taus, dtype=float)
    Nk, pk, qk, q0 = nb["Nk"], nb["pk"], nb["qk"], nb["q0"]
    # initial grid (a degenerate side gets one cell of half-width 0)
    nw, nr, nt = init
    nr = nr if r_hi > r_lo else 1
    nt = nt if t_hi > t_lo else 1

    def grid(lo, hi, k):
        h = (hi - lo) / (2 * k)
        return lo + h * (2 * np.arange(k) + 1), h

    wc, hw = grid(0.0, W, nw)
    rc, hr = grid(r_lo, r_hi, nr)
    tc, ht = grid(t_lo, t_hi, nt)
    Wc, Rc, Tc = (a.ravel() for a in np.meshgrid(wc, rc, tc, indexing="ij"))
    H = np.empty((Wc.size, 3))
    H[:] = (hw, hr, ht)
    C = np.stack([Wc, Rc, Tc], axis=1)
    cells, depth, min_margin = 0, 0, math.inf
    worst: list = []
    while C.shape[0]:
        if cells + C.shape[0] > max_cells:
            order = np.argsort(_smin(fam, -sigma + 1j * C[:BATCH, 0], C[:BATCH, 1], C[:BATCH, 2]))[:5]
            worst = [(float(C[i, 1]), float(C[i, 2])) for i in order]
            return BoxResult(False, cells, W, None, tuple(worst), min_margin, depth, eta, cond)
        keep_c, keep_h = [], []
        for b in range(0, C.shape[0], BATCH):
            c, h = C[b:b + BATCH], H[b:b + BATCH]
            w, r, t = c[:, 0], c[:, 1], c[:, 2]
            s = -sigma + 1j * w
            cb_ = cell_bounds(fam, nb, c, h, sigma, eta, cond, W)
            sm, margin, rel, terms, inv_terms, scale = (cb_[k] for k in ("sm", "margin", "rel", "terms",
                                                                          "inv_terms", "scale"))
            cells += c.shape[0]
            near = sm <= NEAR * scale
            if np.any(near):
                i = int(np.argmin(sm / scale))
                return BoxResult(False, cells, W, (float(w[i]), float(r[i]), float(t[i]), float(sm[i])),
                                 ((float(r[i]), float(t[i])),), min_margin, depth, eta, cond)
            ok = (margin > 0) | (rel < 1.0 - 1e-6)  # either test clears the cell
            if np.any(ok):
                min_margin = min(min_margin, float(margin[ok].min()))
            bad = ~ok
            if np.any(bad):
                cb, hb = c[bad], h[bad]
                tb = np.where(np.isfinite(inv_terms[bad]).all(axis=1)[:, None], inv_terms[bad], terms[bad])
                kc, kh = _split(cb, hb, tb)
                keep_c += kc
                keep_h += kh
        depth += 1
        if keep_c:
            C, H = np.concatenate(keep_c), np.concatenate(keep_h)
        else:
            C = np.empty((0, 3))
    return BoxResult(True, cells, W, None, (), min_margin, depth, eta, cond)
