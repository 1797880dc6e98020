"""One pass of the rightmost-root search: degree, eigenvalues, Newton, count.

:func:`attempt` runs the method of :mod:`.roots` once at a given degree and
eigenvalue method and returns a :class:`Attempt`; :mod:`.roots` escalates
(dense instead of sparse, larger degree, shifted region) when an attempt
is not certified.

Definitions used for ``certified``:

* a returned root is *good* when Newton converged and its relative residual
  is at most ``residual_tol``;
* the counted region is ``Re(lam) > sig`` with ``sig`` strictly left of the
  last returned root (it is moved left until it is);
* certified means every returned root is good and the argument principle
  counts, in the rectangle that contains every root of the region
  (:class:`.degree.RootBounds`), exactly as many roots (with multiplicity)
  as distinct good roots were found there.  Then no root right of the last
  returned one was skipped and none is listed twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..systems import DelaySystem
from .certificate import count_zeros
from .degree import (
    DEGREE_OFFSET,
    DEGREE_SLOPE,
    MIN_DEGREE,
    RootBounds,
    degree_for_modulus,
)
from .eigs import SPARSE_MIN_SIZE, collocation_eigenvalues
from .newton import _scale, char_matrices, refine_roots, refine_roots_det, refine_roots_small
from .small import SCALAR_MAX

__all__ = ["Attempt", "attempt", "distinct_roots", "START_SIZE", "START_DEGREE"]

#: First pass: the degree is at most ``max(START_DEGREE, START_SIZE / n - 1)``; it is raised as
#: soon as the region found needs more (a smaller a-priori degree, the count as safety net).
START_SIZE = 400
START_DEGREE = 12
#: Certified first pass ("lean"): the degree resolves the disk ``|lam| <= LEAN_FRACTION * rho(sig)``
#: instead of the whole ``|lam| <= rho(sig)``; the argument-principle count is the safety net,
#: and an uncertified lean pass escalates to the full degree (:func:`.roots._ladder`).
LEAN_FRACTION = 0.5
#: For one root (the abscissa) the lean degree is ``max(LEAN_MIN, ceil(DEGREE_SLOPE * LEAN_FRACTION
#: * rho * tau_max + LEAN_OFFSET))``: Newton needs starts in its basin, not the ``1e-3`` of
#: :mod:`.degree`'s calibration (the count checks the outcome).  At ``N = 5`` the region roots of the
#: issue-12 loops were within ``1e-4`` relative; 1000 battery systems (seeds 0..999) all certified
#: in one pass.  ``count > 1`` keeps ``DEGREE_OFFSET``: at ``N = 6`` the 6th estimate is unresolved
#: and the region it defines holds fewer roots than asked.
LEAN_OFFSET = 3.0
#: Newton steps for the starts outside the region (:func:`distinct_roots`).
FAR_MAXITER = 8
LEAN_MIN = 5


def _offset(count: int, lean: bool) -> tuple[float, int]:
    return (LEAN_OFFSET, LEAN_MIN) if lean and count == 1 else (DEGREE_OFFSET, MIN_DEGREE)


def target_degree(rho: float, tau_max: float, lean: bool, count: int = 2) -> int:
    """Degree asked for the region of radius ``rho`` (``LEAN_FRACTION * rho`` when ``lean``)."""
    if not lean:
        return degree_for_modulus(rho, tau_max)
    off, low = _offset(count, lean)
    x = DEGREE_SLOPE * LEAN_FRACTION * float(rho) * float(tau_max) + off
    return 10**9 if not math.isfinite(x) or x > 1e9 else max(low, math.ceil(x))


@dataclass
class Attempt:
    """Internal result of one pass (see :class:`.roots.RootsResult` for the fields)."""

    roots: np.ndarray
    residuals: np.ndarray
    ok: np.ndarray
    degree: int
    sig: float
    rho: float
    found: int
    how: str
    notes: list[str] = field(default_factory=list)
    zero_count: int | None = None
    certified: bool = False
    count_failed: bool = False


def _sort(z: np.ndarray) -> np.ndarray:
    return np.lexsort((-z.imag, -z.real))


def _dedup(z: np.ndarray, tol: float) -> np.ndarray:
    """Indices of ``z`` keeping the first of each cluster closer than ``tol*max(1,|z|)``."""
    keep: list[int] = []
    for i in range(z.size):
        zi = z[i]
        if all(abs(zi - z[j]) > tol * max(1.0, abs(zi)) for j in keep):
            keep.append(i)
    return np.array(keep, dtype=int)


def _notes(notes: list[str], merged: int, dup: int) -> None:
    if merged:
        notes.append(f"{merged} refined pair(s) within 1e-8 of the real axis merged (a multiple root, or a missed one)")
    if dup:
        notes.append(f"{dup} collocation estimate(s) refined onto an already found root (a multiple root, or a missed one)")


def _fold_lists(lam: np.ndarray, res: np.ndarray, ok: np.ndarray, notes: list[str]):
    """The folding, merging, de-duplication and sorting of :func:`distinct_roots` on Python lists (few roots)."""
    items, merged = [], 0
    for z, r, g in zip(lam.tolist(), res.tolist(), ok.tolist()):
        if z.imag < 0:
            z = z.conjugate()
        scale = max(1.0, abs(z))
        if abs(z.imag) <= 1e-14 * scale:
            z = complex(z.real, 0.0)
        elif g and abs(z.imag) <= 0.5e-8 * scale:
            z, merged = complex(z.real, 0.0), merged + 1
        items.append((z, r, g))
    items.sort(key=lambda t: (not t[2], -t[0].real))  # good ones first (stable, as np.lexsort)
    kept, bad = [], []
    for it in items:
        z = it[0]
        if not it[2]:
            bad.append(it)
        elif all(abs(z - k[0]) > 1e-8 * max(1.0, abs(z)) for k in kept):
            kept.append(it)
    _notes(notes, merged, sum(1 for it in items if it[2]) - len(kept))
    out = kept + bad
    out += [(z.conjugate(), r, g) for z, r, g in out if z.imag > 0]
    out.sort(key=lambda t: (-t[0].real, -t[0].imag))
    return (np.array([t[0] for t in out], dtype=complex), np.array([t[1] for t in out], dtype=float),
            np.array([t[2] for t in out], dtype=bool))


def distinct_roots(system: DelaySystem, cand: np.ndarray, *, tol: float, residual_tol: float, norms,
                   notes: list[str], small: bool = False, far=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine upper-half estimates, fold them into ``Im >= 0``, de-duplicate, add conjugates.

    A real system has conjugate-symmetric roots, so an estimate that Newton
    carries onto a lower-half root is mapped to its upper-half conjugate
    *before* de-duplication; otherwise that root would be listed twice once
    the conjugates are appended.  Returns ``(roots, residuals, good)``, sorted.
    ``far``: starts left of the region (refined anyway, as the few rightmost estimates are), which
    get ``FAR_MAXITER`` Newton steps instead of 30 and, unconverged, stay at their start: from a
    poorly resolved estimate Newton can wander for 20 steps (n = 2, N = 5) onto a root left of the
    region.
    """
    cap = None if far is None or not np.any(far) else np.where(far, FAR_MAXITER, 30)
    real = cand.imag == 0
    if small and system.n <= 2:  # closed-form determinant Newton (same stopping rule and residual)
        lam, res, ok = refine_roots_small(system, cand, tol=tol, real_mask=real, norms=norms, cap=cap)
        if not ok.all() and (system.n == 1 or cand.size > SCALAR_MAX):  # the bordered Newton from the same starts
            bad = np.flatnonzero(~ok)  # (for n = 2 the scalar path already finished them bordered)
            lb, _, rb, okb = refine_roots(system, cand[bad], tol=tol, real_mask=real[bad], norms=norms,
                                          cap=None if cap is None else cap[bad])
            lam[bad], res[bad], ok[bad] = lb, rb, okb
    elif small and cand.size <= SCALAR_MAX:  # few starts: determinant Newton, one LU per step
        lam, res, ok = refine_roots_det(system, cand, tol=tol, real_mask=real, norms=norms, cap=cap)
    else:
        lam, _, res, ok = refine_roots(system, cand, tol=tol, real_mask=real, norms=norms, cap=cap)
    ok = ok & (res <= residual_tol)
    if lam.size <= SCALAR_MAX:
        return _fold_lists(lam, res, ok, notes)
    lam = np.where(lam.imag < 0, lam.conj(), lam)
    tiny = np.abs(lam.imag) <= 1e-14 * np.maximum(1.0, np.abs(lam))
    # a "pair" closer to its own conjugate than the de-duplication tolerance is one (multiple) real
    # root seen twice: keep it once, so that the count can disagree (a double root split by
    # collocation into +-3e-9j was otherwise certified as two roots)
    merged = ok & ~tiny & (np.abs(lam.imag) <= 0.5e-8 * np.maximum(1.0, np.abs(lam)))
    lam = np.where(tiny | merged, lam.real + 0j, lam)
    order = np.lexsort((-lam.real, ~ok))  # good ones first: de-duplication keeps refined values
    lam, res, ok = lam[order], res[order], ok[order]
    idx_ok = np.flatnonzero(ok)
    kept_ok = idx_ok[_dedup(lam[idx_ok], 1e-8)]
    _notes(notes, int(merged.sum()), idx_ok.size - kept_ok.size)
    keep = np.concatenate([kept_ok, np.flatnonzero(~ok)]).astype(int)
    lam, res, ok = lam[keep], res[keep], ok[keep]
    up = lam.imag > 0
    lam = np.concatenate([lam, lam[up].conj()])
    res = np.concatenate([res, res[up]])
    ok = np.concatenate([ok, ok[up]])
    order = _sort(lam)
    return lam[order], res[order], ok[order]


def _error_radius(system: DelaySystem, z: complex, res: float, norms) -> float:
    """First-order forward-error radius of a root ``z`` taken as simple.

    ``sigma_min(Delta)`` moves at the rate ``|w^H Delta'(z) v|`` (``v, w`` the smallest singular
    pair), so a backward error ``max(res, 4 eps)`` (relative to the scale of :func:`.newton._scale`)
    leaves ``z`` uncertain by ``max(res, 4 eps) * scale / |w^H Delta' v|``.  Infinite when that rate
    vanishes (a multiple root: no simple-root accuracy).
    """
    D, dD = char_matrices(system, np.array([z]))
    U, _, Vh = np.linalg.svd(D[0])
    rate = abs(U[:, -1].conj() @ dD[0] @ Vh[-1].conj())
    scale = float(_scale(system, np.array([z]), norms)[0])
    return math.inf if rate == 0.0 else max(res, 4 * np.finfo(float).eps) * scale / rate


def clusters(system: DelaySystem, lam: np.ndarray, res: np.ndarray, ok: np.ndarray, sig: float, norms) -> int:
    """Pairs of good roots in ``Re > sig`` closer than the sum of their error radii (:func:`_error_radius`).

    Such a pair is not two certified simple roots: it is one cluster (a multiple root split by
    rounding: at a double root Newton stalls ``~ sqrt(eps)`` away), whose members have no
    per-root accuracy even though their residuals are small.
    """
    idx = np.flatnonzero(ok & (lam.real > sig))
    radius: dict[int, float] = {}
    pairs = 0
    for a in range(idx.size):
        for b in range(a + 1, idx.size):
            i, j = int(idx[a]), int(idx[b])
            d = abs(lam[i] - lam[j])
            if d > 1e-4 * (1.0 + abs(lam[i])):  # far apart for any residual a good root can have
                continue
            for k in (i, j):
                if k not in radius:
                    radius[k] = _error_radius(system, complex(lam[k]), float(res[k]), norms)
            pairs += d <= radius[i] + radius[j]
    return pairs


def _eigen_stage(system, count, bounds: RootBounds, N, fixed, max_degree, sparse_mode, sigma, margin, sparse_opts,
                 lean=False):
    """Degree loop: eigenvalues, region ``sig`` and radius ``rho`` (module :mod:`.roots`, steps 1-2)."""
    n, T = system.n, system.tau_max
    guess = -0.1 if sigma is None else sigma
    if not fixed:  # start small (a dense eig of size <= START_SIZE); the region's rho raises N below
        N = min(max_degree, target_degree(bounds.modulus(guess), T, lean, count), N or 10**9)
        if n * (START_DEGREE + 1) < START_SIZE:  # large n: one eig at the a-priori degree is cheaper than two
            N = min(N, max(START_DEGREE, START_SIZE // n - 1))
    capped = False
    for _ in range(12):
        use_sparse = sparse_mode == "sparse" or (sparse_mode == "auto" and n * (N + 1) >= SPARSE_MIN_SIZE)
        need = bounds.modulus(guess)
        ev, covered, how = collocation_eigenvalues(system, N, sparse=use_sparse, radius=need, sigma=guess,
                                                   **sparse_opts)
        ev = ev[_sort(ev)]
        if sigma is not None:
            sig = sigma
        else:
            r_res = max((N - _offset(count, lean)[0]) / (DEGREE_SLOPE * T), 0.0)
            pool = ev[np.abs(ev) <= max(r_res, 1e-300)]
            if pool.size < count:
                pool = ev
            ref = pool[min(count, pool.size) - 1].real if pool.size else 0.0
            sig = ref - (margin if margin is not None else 0.1 * (1.0 + abs(ref)))
        rho = bounds.modulus(sig)
        if not fixed:
            n_req = target_degree(rho, T, lean, count)
            if n_req > N and N < max_degree:
                N, guess = min(n_req, max_degree), sig
                continue
            capped = n_req > max_degree
        if how == "sparse" and sig < guess - 1e-12 * (1.0 + abs(guess)):
            guess = sig  # the tiled region did not reach sig: tile again
            continue
        break
    return ev, N, sig, rho, how, covered, capped


def _count(system: DelaySystem, att: Attempt, bounds: RootBounds, max_points: int) -> None:
    """Argument-principle count in the rectangle holding every root with ``Re > sig``."""
    sig = att.sig
    def pad(x: float) -> float:  # strictly outside the bound
        return x + 0.02 * abs(x) + 0.1

    hi = max(pad(bounds.real_max(sig)), sig + 0.1 * (1.0 + abs(sig)))
    height = pad(min(bounds.imag_max(sig), bounds.modulus(sig)))
    if not (math.isfinite(hi) and math.isfinite(height)):
        att.notes.append("argument principle not run: the root bounds overflow")
        att.count_failed = True
        return
    # the good roots found are divided out of det Delta: the count is the same theorem, and their fast
    # phase near the contour no longer asks for refinement (count_zeros)
    zr = count_zeros(system, sig, hi, height, max_points=max_points, poles=att.roots[att.ok])
    att.zero_count = zr.count
    if zr.count is None:
        att.notes.append(f"argument principle unresolved: {zr.message}")
        att.count_failed = True
    elif zr.count != att.found:
        att.notes.append(f"argument principle counts {zr.count} roots in Re > {sig:.6g}, found {att.found}")


def attempt(system: DelaySystem, count: int, bounds: RootBounds, norms, *, N, fixed, max_degree, method, sigma,
            margin, tol, residual_tol, certify, max_points, sparse_opts=None, lean=False) -> Attempt:
    """One pass at (initial) degree ``N`` with eigenvalue ``method``; counts when ``certify``.

    ``lean`` (only with ``certify``): the degree resolves ``LEAN_FRACTION`` of the region's radius.
    """
    lean = bool(lean and certify and not fixed)
    sparse_opts = sparse_opts or {}
    T = system.tau_max
    ev, N, sig, rho, how, covered, capped = _eigen_stage(
        system, count, bounds, N, fixed, max_degree, method, sigma, margin, sparse_opts, lean)
    notes: list[str] = []
    for _ in range(3):
        left = ev.real >= sig - 0.05 * (1.0 + abs(sig))
        in_reg = left & (np.abs(ev) <= 1.1 * rho + 1.0)
        in_reg[: 2 * count + 1] = True
        sel = in_reg & (ev.imag >= 0)
        cand = ev[sel]
        lam, res, ok = distinct_roots(system, cand, tol=tol, residual_tol=residual_tol, norms=norms, notes=notes,
                                      small=certify, far=~left[sel])  # the fast path keeps the bordered Newton
        out = lam[:count]
        # the counted region must reach strictly left of the last returned (good) root
        if out.size and ok[out.size - 1] and out[-1].real <= sig + 1e-3 * (1.0 + abs(sig)):
            low = float(out[-1].real)
            sig = low - (margin if margin is not None else 0.1 * (1.0 + abs(low)))
            rho = bounds.modulus(sig)
            if (not fixed and target_degree(rho, T, lean, count) > N) or how == "sparse":
                ev, N, sig, rho, how, covered, capped = _eigen_stage(
                    system, count, bounds, N, fixed, max_degree, method, sig, margin, sparse_opts, lean)
            continue
        break
    found = int(np.sum(ok & (lam.real > sig)))
    if lean and degree_for_modulus(rho, T) > N:
        notes.append(f"lean degree N={N} (the disk |lam| <= {rho:.4g} asks N={min(degree_for_modulus(rho, T), max_degree)})")
    if capped:
        notes.append(f"degree capped at max_degree={max_degree} (region needs N={degree_for_modulus(rho, T)})")
    if how == "sparse" and covered < rho:
        notes.append(f"shift-invert runs did not tile all of Re >= {sig:.3g}, |lam| <= {rho:.3g}")
    att = Attempt(lam, res, ok, int(N), float(sig), float(rho), found, how, notes)
    if certify:
        _count(system, att, bounds, max_points)
        out_ok = ok[:count]
        inside = bool(lam[:count].size == 0 or lam[:count][-1].real > sig)
        split = clusters(system, lam, res, ok, sig, norms)
        if split:
            att.notes.append(f"{split} pair(s) of roots closer than their error radii: a multiple root (cluster), "
                             "not certified as simple roots")
        att.certified = (att.zero_count is not None and att.zero_count == found and bool(out_ok.all())
                         and inside and lam.size > 0 and not split)
        if not inside:
            att.notes.append("the last returned root lies outside the counted region")
    return att
