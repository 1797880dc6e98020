"""Rightmost characteristic roots and the spectral abscissa of delay systems.

Roots of ``det Delta(lam) = 0``, ``Delta(lam) = lam I - A0 - sum_k A_k
exp(-lam tau_k)``, of ``x' = A0 x(t) + sum_k A_k x(t - tau_k)``:

1. eigenvalues of the Chebyshev collocation of the infinitesimal generator
   (:mod:`.collocation`; dense ``eig``, or shift-invert Arnoldi for large
   matrices, :mod:`.eigs`);
2. a region of interest ``Re(lam) >= sigma`` (``sigma`` = real part of the
   ``count``-th rightmost estimate minus a margin, or given), which lies in the
   disk ``|lam| <= rho(sigma)`` (:mod:`.degree`); the degree is raised until it
   resolves that disk;
3. Newton refinement of every estimate in the region (:mod:`.newton`), exact
   conjugate symmetry, de-duplication;
4. optionally (``certify=True``) an argument-principle count of the roots in
   ``[sigma, rho] x [-rho, rho]`` (:mod:`.certificate`) compared with the number
   of refined roots found there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidValueError
from ..systems import DelaySystem
from .certificate import count_zeros
from .degree import DEGREE_OFFSET, DEGREE_SLOPE, degree_for_modulus
from .eigs import SPARSE_MIN_SIZE, collocation_eigenvalues
from .newton import refine_roots, relative_residuals, spectral_norm_bounds

__all__ = ["RootsResult", "rightmost_roots", "spectral_abscissa"]

#: Default maximal collocation degree.
MAX_DEGREE = 160


@dataclass(frozen=True)
class RootsResult:
    """Rightmost characteristic roots of a delay system.

    Attributes
    ----------
    system : DelaySystem
    roots : ndarray of complex
        Sorted by decreasing real part (then decreasing imaginary part);
        conjugate pairs both listed, exactly conjugate.  Roots whose Newton
        refinement failed are listed too, at their collocation estimate.
    residuals : ndarray of float
        ``sigma_min(Delta(root)) / (|root| + ||A0|| + sum ||A_k|| |e^{-root tau_k}|)``.
    degree : int
        Collocation degree ``N`` used (0 for an ODE).
    converged : bool
        Every returned root Newton-converged with a small residual.
    certified : bool
        The argument principle counted exactly as many roots in the region of
        interest as were found there (always False with ``certify=False``).
    message : str
        What was checked, and what was not.
    root_converged : ndarray of bool
        Per root: Newton converged and residual below ``residual_tol``.
    sigma : float
        Region of interest ``Re(lam) >= sigma`` (``-inf`` for an ODE).
    radius : float
        ``rho(sigma)``: every root of the region has ``|lam| <= radius``.
    zero_count : int or None
        Argument-principle count in ``[sigma, sigma_hi] x [-rho, rho]``
        (None if not computed or not resolved).
    found_in_region : int
        Distinct converged roots found with ``Re(lam) > sigma``.
    method : str
        ``"dense"``, ``"sparse"`` or ``"ode"``.
    """

    system: DelaySystem
    roots: np.ndarray
    residuals: np.ndarray
    degree: int
    converged: bool
    certified: bool
    message: str
    root_converged: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    sigma: float = math.nan
    radius: float = math.nan
    zero_count: int | None = None
    found_in_region: int = 0
    method: str = "dense"

    @property
    def abscissa(self) -> float:
        """Largest real part among :attr:`roots` (``-inf`` if none)."""
        return float(self.roots[0].real) if self.roots.size else -np.inf


def _check_int(name: str, value, lo: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidValueError(f"{name} must be an integer >= {lo}; got {value!r}")
    if value < lo:
        raise InvalidValueError(f"{name} must be an integer >= {lo}; got {value}")
    return int(value)


def _check_pos(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidValueError(f"{name} must be a positive finite number; got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InvalidValueError(f"{name} must be a positive finite number; got {value!r}")
    return v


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


def _ode_result(system: DelaySystem, count: int) -> RootsResult:
    ev = np.linalg.eigvals(system.A0)
    ev = np.where(np.abs(ev.imag) == 0, ev.real + 0j, ev)
    ev = ev[_sort(ev)][:count]
    res = relative_residuals(system, ev)
    return RootsResult(
        system, ev, res, 0, True, True, "no delays: eigenvalues of A0 (exact, all roots)",
        np.ones(ev.size, bool), -math.inf, math.inf, int(system.n), int(ev.size), "ode",
    )


def rightmost_roots(
    system: DelaySystem,
    count: int = 6,
    *,
    degree: int | None = None,
    sigma: float | None = None,
    margin: float | None = None,
    certify: bool = True,
    max_degree: int = MAX_DEGREE,
    method: str = "auto",
    tol: float = 1e-13,
    residual_tol: float = 1e-9,
    max_points: int = 20000,
) -> RootsResult:
    """The ``count`` rightmost characteristic roots of ``system``.

    Solves ``det(lam I - A0 - sum_k A_k exp(-lam tau_k)) = 0`` for the roots of
    largest real part (module docstring for the method).

    Parameters
    ----------
    system : DelaySystem
    count : int
        Number of roots returned (conjugates count separately), ``>= 1``.
    degree : int, optional
        Fixed collocation degree ``N >= 2``; default: chosen from the bound
        ``rho(sigma)`` (:func:`synth.spectrum.degree.degree_for_modulus`).
    sigma : float, optional
        Region of interest ``Re(lam) >= sigma``.  Default: real part of the
        ``count``-th rightmost estimate minus ``margin``.
    margin : float, optional
        Default ``0.1 (1 + |Re lam_count|)``.
    certify : bool
        Count the roots in the region by the argument principle (default True).
    max_degree : int
        Cap on the automatically chosen degree; hitting it clears ``certified``.
    method : {"auto", "dense", "sparse"}
        Dense ``eig`` of the collocation matrix, or shift-invert Arnoldi
        (``scipy.sparse.linalg.eigs``); "auto" switches to sparse for matrices
        of size ``>= SPARSE_MIN_SIZE``.
    tol : float
        Newton step tolerance (relative).
    residual_tol : float
        A refined root counts as converged only if its relative residual is
        below this.
    max_points : int
        Sample budget of the argument-principle count.

    Returns
    -------
    RootsResult

    Raises
    ------
    InvalidValueError
        ``system`` not a DelaySystem, ``count < 1``, a bad ``degree``,
        ``max_degree``, ``sigma``, ``margin`` or ``method``.

    Examples
    --------
    Scalar ``x' = -x(t - 1)``: rightmost pair from Lambert W,
    ``lam = W0(-1)`` = -0.3181 +- 1.3372j.

    >>> r = rightmost_roots(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), count=2)
    >>> np.round(r.roots, 4)
    array([-0.3181+1.3372j, -0.3181-1.3372j])
    >>> r.certified, r.converged
    (True, True)
    """
    if not isinstance(system, DelaySystem):
        raise InvalidValueError(f"system must be a DelaySystem; got {type(system).__name__}")
    count = _check_int("count", count, 1)
    if degree is not None:
        degree = _check_int("degree", degree, 2)
    max_degree = _check_int("max_degree", max_degree, 2)
    if sigma is not None:
        try:
            sigma = float(sigma)
        except (TypeError, ValueError):
            raise InvalidValueError(f"sigma must be a finite real number; got {sigma!r}") from None
        if not math.isfinite(sigma):
            raise InvalidValueError(f"sigma must be a finite real number; got {sigma!r}")
    if margin is not None:
        margin = _check_pos("margin", margin)
    if method not in ("auto", "dense", "sparse"):
        raise InvalidValueError(f"method must be 'auto', 'dense' or 'sparse'; got {method!r}")
    tol = _check_pos("tol", tol)
    residual_tol = _check_pos("residual_tol", residual_tol)
    if not system.delays:
        return _ode_result(system, count)

    n, T = system.n, system.tau_max
    a0, ak = spectral_norm_bounds(system)
    taus = np.array(system.delays)

    def rho_of(s: float) -> float:
        with np.errstate(over="ignore"):
            v = a0 + float(np.sum(ak * np.exp(-s * taus)))
        return v if math.isfinite(v) else math.inf

    fixed = degree is not None
    if fixed:
        N = degree
    else:
        N = min(max_degree, degree_for_modulus(rho_of(-0.1 if sigma is None else sigma), T))
    need = rho_of(-0.1 if sigma is None else sigma)
    capped = False
    notes: list[str] = []
    for _ in range(12):
        use_sparse = method == "sparse" or (method == "auto" and n * (N + 1) >= SPARSE_MIN_SIZE)
        ev, covered, how = collocation_eigenvalues(system, N, sparse=use_sparse, radius=need)
        ev = ev[_sort(ev)]
        if sigma is not None:
            sig = sigma
        else:
            r_res = max((N - DEGREE_OFFSET) / (DEGREE_SLOPE * T), 0.0)
            pool = ev[np.abs(ev) <= max(r_res, 1e-300)]
            if pool.size < count:
                pool = ev
            ref = pool[min(count, pool.size) - 1].real if pool.size else 0.0
            sig = ref - (margin if margin is not None else 0.1 * (1.0 + abs(ref)))
        rho = rho_of(sig)
        if not fixed:
            n_req = degree_for_modulus(rho, T)
            if n_req > N and N < max_degree:
                N = min(n_req, max_degree)
                need = rho
                continue
            capped = n_req > max_degree
        if how == "sparse" and covered < rho and need < rho:
            need = rho
            continue
        break
    # --- refine every estimate in the region plus the `count` rightmost -----------
    in_reg = (ev.real >= sig - 0.05 * (1.0 + abs(sig))) & (np.abs(ev) <= 1.1 * rho + 1.0)
    if sigma is None:
        in_reg[: count + 1] = True
    cand = ev[in_reg & (ev.imag >= 0)]
    lam, _, res, ok = refine_roots(system, cand, tol=tol, real_mask=cand.imag == 0, norms=(a0, ak))
    ok = ok & (res <= residual_tol)
    tiny = np.abs(lam.imag) <= 1e-14 * np.maximum(1.0, np.abs(lam))
    lam = np.where(tiny, lam.real + 0j, lam)
    # converged first, so that de-duplication keeps refined values
    order = np.lexsort((-lam.real, ~ok))
    lam, res, ok = lam[order], res[order], ok[order]
    idx_ok = np.flatnonzero(ok)
    kept_ok = idx_ok[_dedup(lam[idx_ok], 1e-8)]
    if kept_ok.size < idx_ok.size:
        notes.append(
            f"{idx_ok.size - kept_ok.size} collocation estimate(s) refined onto an already found root "
            "(a multiple root, or a missed one)"
        )
    keep = np.concatenate([kept_ok, np.flatnonzero(~ok)]).astype(int)
    lam, res, ok = lam[keep], res[keep], ok[keep]
    up = lam.imag > 0
    lam = np.concatenate([lam, lam[up].conj()])
    res = np.concatenate([res, res[up]])
    ok = np.concatenate([ok, ok[up]])
    order = _sort(lam)
    lam, res, ok = lam[order], res[order], ok[order]
    found = int(np.sum(ok & (lam.real > sig)))
    if capped:
        notes.append(f"degree capped at max_degree={max_degree} (region needs N={degree_for_modulus(rho, T)})")
    if how == "sparse" and covered < rho:
        notes.append(f"Arnoldi covered |lam| < {covered:.3g} of the disk |lam| <= {rho:.3g}")
    zc = None
    certified = False
    if certify:
        sig_hi = max(1.05 * rho + 1.0, sig + 1.0)
        zr = count_zeros(system, sig, sig_hi, 1.05 * rho + 1.0, max_points=max_points)
        zc = zr.count
        if zc is None:
            notes.append(f"argument principle unresolved: {zr.message}")
        elif zc != found:
            notes.append(f"argument principle counts {zc} roots in Re > {sig:.6g}, found {found}")
        else:
            # the count is the proof of completeness: notes above are then informational
            certified = bool(np.all(ok[lam.real > sig]))
    else:
        notes.append("not certified (certify=False)")
    out = lam[:count]
    conv = ok[:count]
    if out.size < count:
        notes.append(f"only {out.size} roots returned (count={count}): no more near the region")
    all_ok = bool(conv.all()) and out.size > 0
    if not all_ok:
        notes.append(f"{int(np.sum(~conv))} of {out.size} roots did not converge")
    head = f"{how} collocation N={N}, region Re >= {sig:.6g} (|lam| <= {rho:.4g}); {found} roots found there"
    if certified:
        head += f"; argument principle agrees ({zc})"
    msg = "; ".join([head] + notes)
    return RootsResult(
        system, out, res[:count], int(N), all_ok, certified, msg,
        conv, float(sig), float(rho), zc, found, how,
    )


def spectral_abscissa(system: DelaySystem, *, certify: bool = False, **options) -> float:
    """Largest real part of the characteristic roots of ``system``.

    The fast path of :func:`rightmost_roots` (``count=1``, no argument-principle
    certificate unless ``certify=True``); options are passed on.  The degree
    is still chosen from the bound ``rho(sigma)`` and the root Newton-refined;
    if Newton failed, the value is the collocation estimate.  Use
    :func:`rightmost_roots` to see what was checked (``converged``,
    ``certified``, ``message``).

    Examples
    --------
    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> round(spectral_abscissa(s), 6)
    -0.318132
    """
    return rightmost_roots(system, count=1, certify=certify, **options).abscissa
