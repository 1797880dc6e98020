"""BFGS with a weak Wolfe line search, then gradient sampling (HANSO-style).

Minimizes the spectral abscissa ``alpha(q) = max Re{lam : det Delta(lam; q) = 0}``
of the closed loop over the free controller parameters ``q``.  ``alpha`` is
differentiable wherever one root (or one conjugate pair) is active, with
``d alpha / d q_j = Re(-w^H dDelta/dq_j v / (w^H Delta'(lam) v))``; at the optimum
several roots are usually active and ``alpha`` has a kink.  Lewis & Overton
(Math. Program. 2013) show BFGS with an inexact weak-Wolfe line search still
makes progress there; it ends when the line search fails, after which gradient
sampling (Burke, Lewis & Overton, SIAM J. Optim. 2005) -- the min-norm element
of the convex hull of gradients sampled in a ball of radius ``eps`` -- gives a
descent direction or certifies approximate Clarke stationarity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from ....errors import InvalidValueError
from .base import MethodOutput, Parameterization, Recorder, Status, is_minimize
from .evaluate import (
    INNER_DEGREE,
    abscissa_and_gradient,
    failed_eval,
    lean_abscissa_and_gradient,
)

__all__ = ["BFGSOptions", "run_bfgs"]


@dataclass(frozen=True)
class BFGSOptions:
    """Options of the BFGS / gradient-sampling back-end.

    Parameters
    ----------
    maxiter : int
        BFGS iterations (each one line search).
    gtol : float
        Stop when ``||grad alpha|| <= gtol``.
    c1, c2 : float
        Weak Wolfe constants ``0 < c1 < c2 < 1``.
    max_ls : int
        Bisections/expansions per line search.
    sampling : bool
        Run the gradient-sampling phase after BFGS stalls (minimize mode).
    radius : float
        Initial sampling radius (relative to ``1 + ||q||``).
    min_radius : float
        Stop sampling when the radius falls below this (relative).
    gs_iter : int
        Gradient-sampling iterations.
    count : int
        Roots computed per evaluation.
    stall_window, stall_tol : int, float
        Stagnation rule: a BFGS phase ends (``stagnated``) when the abscissa
        fell by less than ``stall_tol (1 + |alpha|)`` over the last
        ``stall_window`` iterations (the slow tail of BFGS on a kink), and
        the sampling polish ends when one step gains less than that
        (``stall_window = 0``: never).
    degree : int or None
        Collocation degree of the inner (uncertified) root computations;
        None lets :func:`synth.rightmost_roots` choose (slower).
    lean : bool
        With a fixed ``degree``: the inner evaluation refines only the
        ``count`` rightmost collocation estimates
        (:func:`~.evaluate.lean_abscissa_and_gradient`, the same values).
    keep_hessian : bool
        Restart BFGS after a sampling step with the last inverse Hessian
        (False: a fresh one, HANSO's choice).
    """

    maxiter: int = 100
    gtol: float = 1e-8
    c1: float = 1e-4
    c2: float = 0.5
    max_ls: int = 30
    sampling: bool = True
    radius: float = 1e-3
    min_radius: float = 1e-7
    gs_iter: int = 40
    count: int = 6
    stall_window: int = 0
    stall_tol: float = 1e-3
    degree: int | None = INNER_DEGREE
    lean: bool = False
    keep_hessian: bool = False

    def __post_init__(self) -> None:
        if not (0 < self.c1 < self.c2 < 1):
            raise InvalidValueError(f"BFGSOptions needs 0 < c1 < c2 < 1, got c1={self.c1}, c2={self.c2}")
        for name in ("maxiter", "max_ls", "gs_iter", "count"):
            if int(getattr(self, name)) < 1:
                raise InvalidValueError(f"BFGSOptions.{name} must be a positive integer, got {getattr(self, name)}")
        if int(self.stall_window) < 0 or not self.stall_tol >= 0:
            raise InvalidValueError("BFGSOptions needs stall_window >= 0 and stall_tol >= 0")
        if not (0 < self.min_radius <= self.radius):
            raise InvalidValueError("BFGSOptions needs 0 < min_radius <= radius")


def _min_norm_hull(G: np.ndarray) -> np.ndarray:
    """Min-norm point of the convex hull of the rows of ``G`` (NNLS with a heavy sum row)."""
    m = G.shape[0]
    M = 1e3 * (1.0 + np.abs(G).max())
    A = np.vstack([G.T, M * np.ones((1, m))])
    b = np.concatenate([np.zeros(G.shape[1]), [M]])
    w, _ = nnls(A, b)
    w = w / max(w.sum(), 1e-300)
    return w @ G


def _free(x: np.ndarray, v: np.ndarray, box: float) -> np.ndarray:
    """``v`` (a gradient) with the components of the active box bounds zeroed: the projected gradient.

    A bound ``|x_j| <= box`` is active when ``x_j`` is on it (to a relative ``1e-10``) and ``-v_j``
    points out of the box; the KKT point of the box-constrained problem is where the rest vanishes.
    """
    if not np.isfinite(box):
        return v
    out = (np.abs(x) >= box * (1.0 - 1e-10)) & (np.sign(x) * v < 0)
    return np.where(out, 0.0, v)


def _max_step(x: np.ndarray, d: np.ndarray, box: float) -> float:
    """Largest ``t >= 0`` with ``x + t d`` in the box ``|x_j| <= box`` (inf: unbounded)."""
    t = np.inf
    for xj, dj in zip(x, d):
        if dj > 0:
            t = min(t, (box - xj) / dj)
        elif dj < 0:
            t = min(t, (-box - xj) / dj)
    return max(t, 0.0) * (1.0 - 1e-12)  # just inside: the rounded x + t d must pass the box test


def _wolfe(f, x, fx, gx, d, opts, stop, tmax=np.inf):
    """Weak Wolfe bracketing line search (Lewis & Overton).  Returns (t, ev) or (None, best_ev).

    ``tmax``: the step to the box boundary; a trial beyond it is cut to it, and a sufficient decrease
    there whose slope still asks for a longer step is accepted (the bound stops the search).
    """
    lo, hi, t = 0.0, np.inf, min(1.0, tmax)
    gd = float(gx @ d)
    best = None
    for _ in range(opts.max_ls):
        ev = f(x + t * d)
        if ev.ok and (best is None or ev.abscissa < best[1].abscissa):
            best = (t, ev)
        if ev.ok and stop(ev.abscissa):
            return t, ev
        if not ev.ok or ev.abscissa > fx + opts.c1 * t * gd:
            hi = t
        elif not np.all(np.isfinite(ev.gradient)) or float(ev.gradient @ d) < opts.c2 * gd:
            if t >= tmax:
                return t, ev  # sufficient decrease on the box boundary: the bound ends the step
            lo = t
        else:
            return t, ev
        t = min(2.0 * lo, tmax) if hi == np.inf else 0.5 * (lo + hi)
    if best is not None and best[1].abscissa < fx:
        return best  # accept the best decrease seen (nonsmooth kink)
    return None, None


def _bfgs_phase(f, x, ev, options, stop, rec, budget, seen):
    """BFGS iterations from ``x``; returns ``(x, ev, iterations, status)``.

    ``seen`` is the run's record: ``seen["f"]``, the accepted abscissae (the
    stagnation window spans the phases: a restart after a sampling step is
    not a fresh start), ``seen["H"]``, the last inverse Hessian (reused by
    the next phase when ``options.keep_hessian``), and ``seen["box"]``, the gain bound.
    """
    nq = x.size
    fresh = not (options.keep_hessian and seen.get("H") is not None)
    H = np.eye(nq) if fresh else seen["H"]
    out = _bfgs_iterations(f, x, ev, H, fresh, options, stop, rec, budget, seen["f"], seen.get("box", np.inf))
    seen["H"] = out[-1]
    return out[:-1]


def _bfgs_iterations(f, x, ev, H, fresh, options, stop, rec, budget, seen, box=np.inf):
    """The loop of :func:`_bfgs_phase`; returns ``(x, ev, iterations, status, H)``.

    ``box``: the bound ``|x_j| <= box``; the active bounds are held (projected gradient and direction)
    and the line search stops at the boundary.
    """
    nq = x.size
    status = Status.max_iterations
    it = 0
    w = int(options.stall_window)
    while it < budget:
        if stop(ev.abscissa):
            return x, ev, it, Status.target_reached, H
        if w and len(seen) > w and seen[-w - 1] - seen[-1] < options.stall_tol * (1.0 + abs(seen[-1])):
            return x, ev, it, Status.stagnated, H  # slow tail on a kink: hand over (or stop)
        g = ev.gradient
        if not np.all(np.isfinite(g)):
            return x, ev, it, Status.stalled, H  # multiple root: nonsmooth, hand over to sampling
        gf = _free(x, g, box)  # the projected gradient: KKT at the box when it vanishes
        if np.linalg.norm(gf) <= options.gtol:
            return x, ev, it, Status.converged, H
        it += 1
        d = -_free(x, H @ gf, box)  # no step out through an active bound
        if gf @ d >= 0:  # lost positive definiteness: restart
            H = np.eye(nq)
            d = -gf
        t, ev_new = _wolfe(f, x, ev.abscissa, g, d, options, stop, _max_step(x, d, box))
        if t is None:
            return x, ev, it, Status.stalled, H
        s = t * d
        if np.all(np.isfinite(ev_new.gradient)):
            y = ev_new.gradient - g
            sy = float(s @ y)
            if sy > 1e-14 * np.linalg.norm(s) * np.linalg.norm(y):
                if it == 1 and fresh:
                    H = np.eye(nq) * sy / float(y @ y)
                rho = 1.0 / sy
                V = np.eye(nq) - rho * np.outer(s, y)
                H = V @ H @ V.T + rho * np.outer(s, s)
        x, ev = x + s, ev_new
        rec.add(x, ev)
        seen.append(ev.abscissa)
    return x, ev, it, status, H


def _sampling_step(f, x, ev, eps, options, rng):
    """One gradient-sampling step: ``(x, ev, accepted, norm of the min-norm gradient)``."""
    nq = x.size
    grads = [ev.gradient] if np.all(np.isfinite(ev.gradient)) else []
    for _k in range(2 * nq + 2):
        u = rng.normal(size=nq)
        u *= eps * rng.uniform() ** (1.0 / nq) / np.linalg.norm(u)
        e = f(x + u)
        if e.ok and np.all(np.isfinite(e.gradient)):
            grads.append(e.gradient)
    if len(grads) < 2:
        return x, ev, False, np.nan
    gmin = _min_norm_hull(np.array(grads))
    nrm = float(np.linalg.norm(gmin))
    if nrm <= options.gtol:
        return x, ev, False, nrm
    d = -gmin
    t = 1.0
    for _ in range(40):  # Armijo backtracking from the unit step (Burke, Lewis & Overton 2005)
        e = f(x + t * d)
        if e.ok and e.abscissa < ev.abscissa - 1e-6 * t * nrm * nrm:
            return x + t * d, e, True, nrm
        t *= 0.5
        if t * nrm < 1e-3 * eps:
            break
    return x, ev, False, nrm


def _sampling_phase(f, x, ev, options, stop, rec, rng, used, seen):
    """Gradient sampling from the end of BFGS, each accepted step followed by a BFGS restart.

    Returns ``(x, ev, iterations, status)``.  The radius shrinks tenfold when a
    step finds no descent; below ``min_radius`` (or a sampled min-norm
    gradient below ``gtol``) the run is ``converged``.  With the stagnation
    rule on (``stall_window > 0``) a step -- with its BFGS restart -- that
    lowers the abscissa by less than ``stall_tol (1 + |alpha|)`` ends the run
    as ``stagnated``: the polish continues only while it pays.
    """
    eps = options.radius * (1.0 + np.linalg.norm(x))
    it = 0
    for _ in range(options.gs_iter):
        if stop(ev.abscissa):
            return x, ev, it, Status.target_reached
        it += 1
        f_before = ev.abscissa
        x_new, ev_new, accepted, nrm = _sampling_step(f, x, ev, eps, options, rng)
        if accepted:
            x, ev = x_new, ev_new
            rec.add(x, ev)
            seen["f"].append(ev.abscissa)
            if used < options.maxiter:
                x, ev, k, st = _bfgs_phase(f, x, ev, options, stop, rec, options.maxiter - used, seen)
                it, used = it + k, used + k
                if st is Status.target_reached:
                    return x, ev, it, st
        elif nrm <= options.gtol:
            return x, ev, it, Status.converged  # the sampled gradients' hull holds ~0: stationary
        else:
            eps *= 0.1
            if eps < options.min_radius * (1.0 + np.linalg.norm(x)):
                return x, ev, it, Status.converged
        if options.stall_window and f_before - ev.abscissa < options.stall_tol * (1.0 + abs(ev.abscissa)):
            return x, ev, it, Status.stagnated
    return x, ev, it, Status.max_iterations


def run_bfgs(plant, par: Parameterization, *, target, options: BFGSOptions, rng: np.random.Generator) -> MethodOutput:
    """Minimize the abscissa (or stop once it is below ``target``): BFGS, then gradient sampling.

    After every successful sampling step BFGS is restarted from the new point
    (with a fresh inverse Hessian); see :func:`_sampling_phase` for how the
    sampling ends.  The stop reason is honest: ``converged`` only for a
    stationarity test (gradient norm, sampled min-norm gradient, radius
    collapse), ``stagnated`` for the stagnation rule, ``max_iterations`` for
    a spent budget.
    """
    minimize = is_minimize(target)

    def stop(a: float) -> bool:
        return (not minimize) and a < float(target)

    def f(q):
        if not par.inside(q):  # outside the gain box: treated as a failed evaluation
            return failed_eval(q.size)
        if options.lean and options.degree is not None:
            return lean_abscissa_and_gradient(plant, par, q, count=options.count, degree=options.degree)
        return abscissa_and_gradient(plant, par, q, count=options.count, degree=options.degree)

    rec = Recorder(par)
    x = par.q0.astype(float)
    ev = f(x)
    rec.add(x, ev)
    if not ev.ok:
        return MethodOutput(x, Status.numerical_failure, 0, rec.history(), "roots failed at the start")
    seen = {"f": [ev.abscissa], "H": None, "box": par.max_gain}
    x, ev, it, status = _bfgs_phase(f, x, ev, options, stop, rec, options.maxiter, seen)
    if status is Status.target_reached or not options.sampling:
        return MethodOutput(x, status, it, rec.history(), f"BFGS: {status.name} after {it} iterations")
    x, ev, k, status = _sampling_phase(f, x, ev, options, stop, rec, rng, it, seen)
    return MethodOutput(x, status, it + k, rec.history(),
                        f"BFGS ({it} iterations) then gradient sampling ({k}): {status.name}")
