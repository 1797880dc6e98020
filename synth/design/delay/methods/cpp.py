"""Continuous pole placement (Michiels, Engelborghs, Vansevenant & Roose 2002; thesis Algorithm 3.1).

Each iteration computes the rightmost roots ``lam_i`` of the closed loop, their
sensitivities ``S_ij = d lam_i / d q_j`` from the general formula (thesis eqs.
3.20, 3.29, 3.35 are its special cases)::

    [Delta(lam_i)   Delta'(lam_i) v_i] [dv_i/dq_j ]   [-(dDelta/dq_j)(lam_i) v_i]
    [n'(v_i)^T      0               ] [dlam_i/dq_j] = [0                        ]

i.e. ``S_ij = -w_i^H (dDelta/dq_j) v_i / (w_i^H Delta'(lam_i) v_i)``, and moves the
controlled roots by ``Delta lam^d`` with ``Delta q = S^+ Delta lam^d`` (eq. 3.22).
The step follows Remark 3.2 / Appendix C: ``Delta lam^d_i = -0.1 alpha`` while
``alpha > 1e-3``, else ``-1e-3``.  The controlled set is the ``how_many``
rightmost roots (one per conjugate pair) plus every other root right of
``target``; it is rebuilt each iteration, so roots that cross join it.

Deviation from the MATLAB listing, on purpose: the listing's right-hand side
uses ``B v^H e_j`` (a conjugate, wrong for complex roots) and a normalisation
built from successive eigenvectors; here the exact sensitivity is used, and the
step uses the abscissa at the current gains (the listing lags one iteration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ....controllers import delay_closed_loop, delay_closed_loop_jacobian
from ....errors import InvalidValueError
from .base import MethodOutput, Parameterization, Recorder, Status, is_minimize
from .evaluate import INNER_DEGREE, distinct_upper, abscissa_and_gradient, root_sensitivities

__all__ = ["CPPOptions", "run_cpp", "sensitivity_matrix"]


@dataclass(frozen=True)
class CPPOptions:
    """Options of continuous pole placement.

    Parameters
    ----------
    how_many : int
        Controlled roots (conjugate pairs count once); thesis ``how_many_eig=2``.
    factor : float
        ``Delta lam^d = -factor * alpha`` (Remark 3.2; thesis 0.1).
    min_step : float
        ``|Delta lam^d|`` when ``alpha <= min_step`` (thesis ``1e-2 * 0.1``).
    variant : {"real", "thesis"}
        ``"thesis"``: ``Delta q = Re(S^+ Delta lam^d)`` with complex ``S``
        (Appendix C); ``"real"``: least squares on ``Re S Delta q = Delta lam^d``.
    maxiter : int
    count : int
        Roots computed per iteration.
    degree : int or None
        Collocation degree of the inner (uncertified) root computations;
        None lets :func:`synth.rightmost_roots` choose (slower).
    min_factor : float
        Stop when the step factor, halved after every rejected step, falls
        below this.
    safeguard : bool
        Reject a step that does not decrease the abscissa and halve the step
        factor (always on in minimize mode).  ``False`` is the bare Algorithm
        3.1, which can cycle when a conjugate pair becomes rightmost.
    max_step : float
        Cap on ``|Delta q|_inf / (1 + |q|_inf)``; a longer step is scaled
        down (near a multiple root ``S`` is ill-conditioned and ``S^+`` huge).
    """

    how_many: int = 2
    factor: float = 0.1
    min_step: float = 1e-3
    variant: str = "real"
    maxiter: int = 500
    count: int = 6
    degree: int | None = INNER_DEGREE
    min_factor: float = 1e-4
    safeguard: bool = True
    max_step: float = 0.5

    def __post_init__(self) -> None:
        if self.variant not in ("thesis", "real"):
            raise InvalidValueError(f"CPPOptions.variant must be 'thesis' or 'real', got {self.variant!r}")
        for name in ("how_many", "maxiter", "count"):
            if int(getattr(self, name)) < 1:
                raise InvalidValueError(f"CPPOptions.{name} must be a positive integer, got {getattr(self, name)}")
        if not (0 < self.factor <= 1):
            raise InvalidValueError(f"CPPOptions.factor must lie in (0, 1], got {self.factor}")
        if not (self.min_step > 0 and self.min_factor > 0 and self.max_step > 0):
            raise InvalidValueError("CPPOptions.min_step, min_factor and max_step must be positive")


def sensitivity_matrix(plant, par: Parameterization, q: np.ndarray, lams) -> np.ndarray:
    """Complex ``S_ij = d lam_i / d q_j`` for the roots ``lams`` of the loop at ``q``.

    Examples
    --------
    Static ``x' = a x + b k x(t - tau)``: ``d lam/dk = b e^{-lam tau} / (1 + b k tau e^{-lam tau})``.

    >>> from synth import DelayedFeedbackPlant, StaticGain, rightmost_roots
    >>> p = DelayedFeedbackPlant.scalar(1.0, 2.0, 0.3, 0.2)
    >>> par = Parameterization.build(StaticGain([[-1.0]]), None)
    >>> lam = rightmost_roots(delay_closed_loop(p, StaticGain([[-1.0]])), count=1).roots[0]
    >>> S = sensitivity_matrix(p, par, np.array([-1.0]), [lam])
    >>> e = np.exp(-lam * 0.5)
    >>> bool(abs(S[0, 0] - 2 * e / (1 - 2 * 0.5 * e)) < 1e-9)
    True
    """
    ctrl = par.controller(q)
    system = delay_closed_loop(plant, ctrl)
    derivs = [d for d, f in zip(delay_closed_loop_jacobian(plant, ctrl), par.mask) if f]
    return np.array([root_sensitivities(system, complex(lam), derivs) for lam in lams])


def _controlled(roots: np.ndarray, how_many: int, threshold: float) -> np.ndarray:
    up = distinct_upper(roots)
    extra = up[how_many:]
    return np.concatenate([up[:how_many], extra[extra.real >= threshold]])


def run_cpp(plant, par: Parameterization, *, target, options: CPPOptions, rng: np.random.Generator) -> MethodOutput:
    """Algorithm 3.1 (stabilize mode) or its step-controlled variant (minimize mode)."""
    del rng  # deterministic
    minimize = is_minimize(target)
    thr = 0.0 if minimize else float(target)
    rec = Recorder(par)
    q = par.q0.astype(float)
    ev = abscissa_and_gradient(plant, par, q, count=options.count, degree=options.degree, gradient=False)
    rec.add(q, ev)
    if not ev.ok:
        return MethodOutput(q, Status.numerical_failure, 0, rec.history(), "roots failed at the start")
    factor = options.factor
    status = Status.max_iterations
    it = 0
    for it in range(1, options.maxiter + 1):
        alpha = ev.abscissa
        if not minimize and alpha < thr:
            status = Status.target_reached
            it -= 1
            break
        lams = _controlled(ev.roots, min(options.how_many, q.size), thr)
        S = sensitivity_matrix(plant, par, q, lams)
        if not np.all(np.isfinite(S)):
            status = Status.numerical_failure
            break
        scale = factor / options.factor  # 1 unless steps were rejected
        mag = factor * (alpha - thr) if alpha - thr > options.min_step else scale * options.min_step
        if minimize:
            mag = factor * max(abs(alpha), options.min_step / options.factor)
        dlam = -mag * np.ones(len(lams))
        if options.variant == "thesis":
            dq = np.real(np.linalg.pinv(S) @ dlam)
        else:
            dq = np.linalg.lstsq(S.real, dlam, rcond=None)[0]
        cap = options.max_step * (1.0 + np.abs(q).max())
        if not np.all(np.isfinite(dq)):
            status = Status.numerical_failure
            break
        if np.abs(dq).max() > cap:
            dq = dq * (cap / np.abs(dq).max())
        dq = par.clip_step(q, dq)
        ev_new = abscissa_and_gradient(plant, par, q + dq, count=options.count, degree=options.degree, gradient=False)
        if not ev_new.ok:
            status = Status.numerical_failure
            break
        if minimize or options.safeguard:
            if ev_new.abscissa >= alpha:
                factor *= 0.5
                if factor < options.min_factor:
                    status = Status.converged
                    break
                continue
            factor = min(options.factor, 1.5 * factor)
        q, ev = q + dq, ev_new
        rec.add(q, ev)
    return MethodOutput(q, status, it, rec.history(), f"{options.variant} variant, {it} iterations")
