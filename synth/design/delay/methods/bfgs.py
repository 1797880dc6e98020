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
from .evaluate import INNER_DEGREE, abscissa_and_gradient, failed_eval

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
        Stop a BFGS phase (``converged``) when the abscissa fell by less than
        ``stall_tol (1 + |alpha|)`` over the last ``stall_window`` iterations
        (``stall_window = 0``: never; the slow tail of BFGS on a kink).
    degree : int or None
        Collocation degree of the inner (uncertified) root computations;
        None lets :func:`synth.rightmost_roots` choose (slower).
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


def _wolfe(f, x, fx, gx, d, opts, stop):
    """Weak Wolfe bracketing line search (Lewis & Overton).  Returns (t, ev) or (None, best_ev)."""
    lo, hi, t = 0.0, np.inf, 1.0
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
            lo = t
        else:
            return t, ev
        t = 2.0 * lo if hi == np.inf else 0.5 * (lo + hi)
    if best is not None and best[1].abscissa < fx:
        return best  # accept the best decrease seen (nonsmooth kink)
    return None, None


def _bfgs_phase(f, x, ev, options, stop, rec, budget):
    """BFGS iterations from ``x``; returns ``(x, ev, iterations, status)``."""
    nq = x.size
    H = np.eye(nq)
    status = Status.max_iterations
    it = 0
    seen = [ev.abscissa]
    w = int(options.stall_window)
    while it < budget:
        if stop(ev.abscissa):
            return x, ev, it, Status.target_reached
        if w and len(seen) > w and seen[-w - 1] - seen[-1] < options.stall_tol * (1.0 + abs(seen[-1])):
            return x, ev, it, Status.converged  # slow tail on a kink: hand over (or stop)
        g = ev.gradient
        if not np.all(np.isfinite(g)):
            return x, ev, it, Status.stalled  # multiple root: nonsmooth, hand over to sampling
        if np.linalg.norm(g) <= options.gtol:
            return x, ev, it, Status.converged
        it += 1
        d = -H @ g
        if g @ d >= 0:  # lost positive definiteness: restart
            H = np.eye(nq)
            d = -g
        t, ev_new = _wolfe(f, x, ev.abscissa, g, d, options, stop)
        if t is None:
            return x, ev, it, Status.stalled
        s = t * d
        if np.all(np.isfinite(ev_new.gradient)):
            y = ev_new.gradient - g
            sy = float(s @ y)
            if sy > 1e-14 * np.linalg.norm(s) * np.linalg.norm(y):
                if it == 1:
                    H = np.eye(nq) * sy / float(y @ y)
                rho = 1.0 / sy
                V = np.eye(nq) - rho * np.outer(s, y)
                H = V @ H @ V.T + rho * np.outer(s, s)
        x, ev = x + s, ev_new
        rec.add(x, ev)
        seen.append(ev.abscissa)
    return x, ev, it, status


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


def run_bfgs(plant, par: Parameterization, *, target, options: BFGSOptions, rng: np.random.Generator) -> MethodOutput:
    """Minimize the abscissa (or stop once it is below ``target``): BFGS, then gradient sampling.

    After every successful sampling step BFGS is restarted from the new point
    (with a fresh inverse Hessian); sampling shrinks its radius tenfold when
    it finds no descent, and the run ends below ``min_radius``.
    """
    minimize = is_minimize(target)

    def stop(a: float) -> bool:
        return (not minimize) and a < float(target)

    def f(q):
        if not par.inside(q):  # outside the gain box: treated as a failed evaluation
            return failed_eval(q.size)
        return abscissa_and_gradient(plant, par, q, count=options.count, degree=options.degree)

    rec = Recorder(par)
    x = par.q0.astype(float)
    ev = f(x)
    rec.add(x, ev)
    if not ev.ok:
        return MethodOutput(x, Status.numerical_failure, 0, rec.history(), "roots failed at the start")
    x, ev, it, status = _bfgs_phase(f, x, ev, options, stop, rec, options.maxiter)
    used = it  # BFGS iterations so far (budget maxiter); sampling has its own budget gs_iter
    if status is Status.target_reached or not options.sampling:
        return MethodOutput(x, status, it, rec.history())
    eps = options.radius * (1.0 + np.linalg.norm(x))
    gs = 0
    status = Status.max_iterations
    while gs < options.gs_iter:
        if stop(ev.abscissa):
            status = Status.target_reached
            break
        gs += 1
        it += 1
        x_new, ev_new, accepted, _ = _sampling_step(f, x, ev, eps, options, rng)
        if not accepted:
            eps *= 0.1
            if eps < options.min_radius * (1.0 + np.linalg.norm(x)):
                status = Status.converged
                break
            continue
        x, ev = x_new, ev_new
        rec.add(x, ev)
        if used < options.maxiter:
            x, ev, k, st = _bfgs_phase(f, x, ev, options, stop, rec, options.maxiter - used)
            it += k
            used += k
        else:
            st = Status.max_iterations
        if st is Status.target_reached:
            status = st
            break
    return MethodOutput(x, status, it, rec.history(), f"gradient sampling ended at radius {eps:.2e}")
