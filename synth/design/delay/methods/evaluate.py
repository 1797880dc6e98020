"""The optimizers' inner evaluation: spectral abscissa and its gradient at a parameter point.

``alpha(q) = max Re{lam : det Delta(lam; q) = 0}`` of the closed loop
``delay_closed_loop(plant, par.controller(q))``, from
:func:`synth.rightmost_roots` at a fixed collocation degree *without* the
argument-principle certificate (fast; the final controller is certified by
:func:`.registry.finish`).  Where one root (or one conjugate pair) is active,
``d alpha / d q_j = Re d lam / d q_j`` from :func:`synth.spectrum.root_sensitivity`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ....controllers import delay_closed_loop, delay_closed_loop_jacobian
from ....errors import InvalidValueError
from ....spectrum import rightmost_roots, root_sensitivity
from ....spectrum.collocation import generator_matrix
from ....spectrum.newton import refine_roots, spectral_norm_bounds
from ....spectrum.roots import MAX_SCALE
from ....systems import DelayedFeedbackPlant, DelaySystem
from .base import Parameterization

__all__ = ["INNER_DEGREE", "AbscissaEval", "abscissa_and_gradient", "root_sensitivities", "distinct_upper",
           "trusted_roots", "failed_eval", "RESIDUAL_TOL", "free_derivatives", "beyond_scale",
           "lean_abscissa_and_gradient"]

#: Collocation degree of the optimizers' inner (uncertified) root computations.
INNER_DEGREE = 24
#: Relative residual below which a root that Newton did not flag as converged
#: (slow, linear convergence at a near-double root) still counts as a root.
RESIDUAL_TOL = 1e-10


@dataclass(frozen=True)
class AbscissaEval:
    """Spectral abscissa at one parameter point, with roots and a gradient.

    ``gradient`` is ``d alpha / d q`` of the rightmost root (imag >= 0 member of
    a pair), NaN where it is not defined (a multiple root); ``active`` counts
    the roots within ``active_tol`` of the abscissa (conjugates counted once);
    ``smooth`` is ``active == 1``; ``ok`` is False when the roots could not be
    computed or trusted (``abscissa`` is then ``inf``).
    """

    abscissa: float
    roots: np.ndarray
    gradient: np.ndarray
    active: int
    smooth: bool
    ok: bool


def failed_eval(size: int) -> AbscissaEval:
    """The evaluation of a point where nothing could be computed."""
    return AbscissaEval(np.inf, np.array([], dtype=complex), np.full(size, np.nan), 0, False, False)


def root_sensitivities(system: DelaySystem, lam: complex, derivs: Sequence[DelaySystem]) -> np.ndarray:
    """``d lam / d p_j`` of a simple root by :func:`synth.spectrum.root_sensitivity`.

    NaN entries where the root is not simple (the optimizers then treat the
    point as a kink: BFGS hands over to gradient sampling, CPP stops).  A
    ``lam`` that is not a root raises :class:`~synth.errors.InvalidValueError`.

    Examples
    --------
    Scalar ``x' = k x(t - 1)`` at ``k = -1``: ``d lam/dk = e^{-lam}/(1 + k e^{-lam})``.

    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> d = (DelaySystem([[0.0]], [([[1.0]], 1.0)]),)
    >>> lam = complex(rightmost_roots(s, count=1).roots[0])
    >>> g = root_sensitivities(s, lam, d)[0]
    >>> bool(abs(g - np.exp(-lam) / (1 - np.exp(-lam))) < 1e-10)
    True
    """
    return np.asarray(root_sensitivity(system, lam, derivs), dtype=complex)


def distinct_upper(roots: np.ndarray) -> np.ndarray:
    """Roots with ``imag >= 0`` (one representative of each conjugate pair)."""
    return roots[roots.imag >= -1e-12 * np.maximum(1.0, np.abs(roots))]


def trusted_roots(rr: Any, residual_tol: float = RESIDUAL_TOL) -> tuple[np.ndarray, bool]:
    """Roots that Newton converged (or whose residual is tiny), and whether they can be trusted.

    Unconverged collocation estimates (far-left, high-frequency spurious
    eigenvalues) are dropped; the set is untrustworthy when none is left,
    a root is not finite, or an unconverged estimate lies right of the
    rightmost good root.
    """
    roots = np.asarray(rr.roots)
    res = np.asarray(rr.residuals, dtype=float)
    conv = np.asarray(rr.root_converged, dtype=bool)
    if roots.size == 0 or not np.all(np.isfinite(roots)):
        return roots, False
    good = conv | (res <= residual_tol)
    if not good.any():
        return roots[:0], False
    top = roots[good].real.max()
    if np.any(roots[~good].real > top):
        return roots[good], False
    return roots[good], True


def beyond_scale(system: DelaySystem) -> bool:
    """``tau_max (||A0|| + sum ||A_k||) > MAX_SCALE``: a loop :func:`synth.rightmost_roots` rejects.

    An optimizer's iterate there (gains grown so large that no collocation
    degree in reach resolves the roots) is an infeasible point, not an error.

    Examples
    --------
    >>> beyond_scale(DelaySystem([[0.0]], [([[-1.0]], 1.0)])), beyond_scale(DelaySystem([[0.0]], [([[-3e5]], 0.5)]))
    (False, True)
    """
    a0, ak = spectral_norm_bounds(system)
    return not system.tau_max * (a0 + float(np.sum(ak))) <= MAX_SCALE


_JACOBIANS: list = []  # [(plant, par, derivs)]: the loop is affine in q, so d/dq_j does not depend on q


def free_derivatives(plant: DelayedFeedbackPlant, par: Parameterization) -> list:
    """``d(closed loop)/d q_j`` for the free parameters (constant: the loop is affine; cached per pair).

    Examples
    --------
    >>> from synth import DelayedFeedbackPlant, StaticGain
    >>> p = DelayedFeedbackPlant.scalar(1.0, 2.0, 0.5)
    >>> par = Parameterization.build(StaticGain([[-1.0]]), None)
    >>> free_derivatives(p, par)[0].matrices[0].tolist()
    [[2.0]]
    """
    for pl, pa, d in _JACOBIANS:
        if pl is plant and pa is par:
            return d
    derivs = [d for d, f in zip(delay_closed_loop_jacobian(plant, par.controller0), par.mask) if f]
    _JACOBIANS.insert(0, (plant, par, derivs))
    del _JACOBIANS[4:]
    return derivs


def abscissa_and_gradient(
    plant: DelayedFeedbackPlant,
    par: Parameterization,
    q: np.ndarray,
    *,
    count: int = 6,
    active_tol: float = 1e-6,
    gradient: bool = True,
    degree: int | None = INNER_DEGREE,
) -> AbscissaEval:
    """Spectral abscissa ``alpha(q)`` of the closed loop and ``d alpha / d q``.

    Examples
    --------
    >>> from synth import DelayedFeedbackPlant, StaticGain
    >>> p = DelayedFeedbackPlant.scalar(1.0, 1.0, 0.5, 0.0)
    >>> par = Parameterization.build(StaticGain([[-2.0]]), None)
    >>> e = abscissa_and_gradient(p, par, np.array([-2.0]))
    >>> bool(e.ok and e.abscissa < 0)
    True
    """
    ctrl = par.controller(q)
    system = delay_closed_loop(plant, ctrl)
    if beyond_scale(system):  # gains too large for any root computation: infeasible, like a failed one
        return failed_eval(q.size)
    try:
        rr = rightmost_roots(system, count=count, degree=degree, certify=False)
    except (np.linalg.LinAlgError, ArithmeticError, MemoryError):
        return failed_eval(q.size)
    roots, good = trusted_roots(rr)
    if not good:
        return AbscissaEval(np.inf, roots, np.full(q.size, np.nan), 0, False, False)
    alpha = float(roots[0].real)
    up = distinct_upper(roots)
    active = int(np.sum(up.real >= alpha - active_tol * max(1.0, abs(alpha))))
    g = np.full(q.size, np.nan)
    if gradient:
        lam = up[0] if up.size else roots[0]
        derivs = free_derivatives(plant, par)
        try:
            g = root_sensitivities(system, complex(lam), derivs).real
        except InvalidValueError:  # not a root to the sensitivity's residual tolerance: no gradient here
            g = np.full(q.size, np.nan)
    return AbscissaEval(alpha, roots, g, active, active <= 1, bool(np.all(np.isfinite(roots))))


def _derivative_stacks(derivs: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A0 (nq, n, n), delays (K,), A (nq, K, n, n))`` of the derivative systems on their union of delays."""
    taus = sorted({float(t) for d in derivs for t in d.delays})
    n = derivs[0].n
    A = np.zeros((len(derivs), len(taus), n, n))
    for j, d in enumerate(derivs):
        for M, t in zip(d.matrices, d.delays):
            A[j, taus.index(float(t))] += M
    return np.array([d.A0 for d in derivs]), np.array(taus), A


def _lean_gradient(system: DelaySystem, lam: complex, stacks, simple_tol: float = 1e-10) -> np.ndarray:
    """``Re d lam / d q_j = Re(w^H (A0_j + sum_k A_jk e^{-lam tau_k}) v / (w^H Delta'(lam) v))``; NaN if not simple.

    The formula of :func:`synth.spectrum.root_sensitivity` from one SVD of
    ``Delta(lam)`` (the same simplicity test), without its re-validation.
    """
    U, s, Vh = np.linalg.svd(system.char_matrix(lam))
    v, w = Vh[-1].conj(), U[:, -1]
    dD = system.char_matrix_derivative(lam)
    den = complex(w.conj() @ dD @ v)
    A0, taus, A = stacks
    if abs(den) <= simple_tol * np.linalg.norm(dD, 2) or (s.size > 1 and s[-2] <= simple_tol * s[0]):
        return np.full(A0.shape[0], np.nan)
    M = A0 + np.einsum("k,jkab->jab", np.exp(-lam * taus), A) if taus.size else A0
    return (np.einsum("a,jab,b->j", w.conj(), M, v) / den).real


def lean_abscissa_and_gradient(plant: DelayedFeedbackPlant, par: Parameterization, q: np.ndarray, *,
                               count: int = 4, degree: int = 12, active_tol: float = 1e-6,
                               gradient: bool = True) -> AbscissaEval:
    """:func:`abscissa_and_gradient` refining only the ``count`` rightmost collocation estimates.

    One dense eigen-solve of the degree-``degree`` collocation matrix, Newton
    on the ``count`` rightmost estimates with ``Im >= 0`` (not on every
    estimate of the region as :func:`synth.rightmost_roots` does), and the
    gradient from one SVD at the rightmost root: the optimizers' cheap inner
    evaluation.  Trust rules as :func:`trusted_roots`; uncertified.

    Examples
    --------
    >>> from synth import DelayedFeedbackPlant, StaticGain
    >>> p = DelayedFeedbackPlant.scalar(1.0, 1.0, 0.5, 0.0)
    >>> par = Parameterization.build(StaticGain([[-2.0]]), None)
    >>> a, b = lean_abscissa_and_gradient(p, par, np.array([-2.0])), abscissa_and_gradient(p, par, np.array([-2.0]))
    >>> bool(abs(a.abscissa - b.abscissa) < 1e-12 and abs(a.gradient[0] - b.gradient[0]) < 1e-9)
    True
    """
    system = delay_closed_loop(plant, par.controller(q))
    if beyond_scale(system):
        return failed_eval(q.size)
    if not system.delays:
        return abscissa_and_gradient(plant, par, q, count=count, active_tol=active_tol, gradient=gradient,
                                     degree=degree)
    try:
        with np.errstate(all="ignore"):
            ev = np.linalg.eigvals(generator_matrix(system, int(degree)))
    except (np.linalg.LinAlgError, ValueError):
        return failed_eval(q.size)
    if not np.all(np.isfinite(ev)):
        return failed_eval(q.size)
    up = ev[ev.imag >= 0]
    up = up[np.argsort(-up.real)][:count]
    with np.errstate(all="ignore"):
        lam, _, res, conv = refine_roots(system, up, tol=1e-10, maxiter=20, real_mask=up.imag == 0)
    good = (conv | (res <= RESIDUAL_TOL)) & np.isfinite(lam)
    if not good.any():
        return failed_eval(q.size)
    lam = np.where(lam.imag < 0, lam.conj(), lam)
    lam = np.where(np.abs(lam.imag) <= 1e-14 * np.maximum(1.0, np.abs(lam)), lam.real + 0j, lam)
    top = lam[good].real.max()
    if np.any(up[~good].real > top):  # an estimate Newton could not refine lies right of every root found
        return AbscissaEval(np.inf, lam[good], np.full(q.size, np.nan), 0, False, False)
    roots = lam[good][np.lexsort((-lam[good].imag, -lam[good].real))]
    keep = [i for i in range(roots.size)
            if all(abs(roots[i] - roots[j]) > 1e-8 * max(1.0, abs(roots[i])) for j in range(i))]
    roots = roots[keep]
    alpha = float(roots[0].real)
    active = int(np.sum(roots.real >= alpha - active_tol * max(1.0, abs(alpha))))
    g = np.full(q.size, np.nan)
    if gradient:
        g = _lean_gradient(system, complex(roots[0]), _stacks_of(plant, par))
    full = np.concatenate([roots, roots[roots.imag > 0].conj()])
    full = full[np.lexsort((-full.imag, -full.real))]
    return AbscissaEval(alpha, full, g, active, active <= 1, True)


_STACKS: list = []  # [(plant, par, stacks)]


def _stacks_of(plant, par) -> list:
    for pl, pa, st in _STACKS:
        if pl is plant and pa is par:
            return st
    st = _derivative_stacks(free_derivatives(plant, par))
    _STACKS.insert(0, (plant, par, st))
    del _STACKS[4:]
    return st
