"""BFGS with a weak Wolfe line search, then gradient sampling, for any ``f(x) -> (value, gradient)``.

The HANSO recipe (Lewis & Overton, Math. Program. 2013: BFGS on nonsmooth
functions; Burke, Lewis & Overton, SIAM J. Optim. 2005: gradient sampling),
the one HIFOO runs on the H-infinity norm.  ``value = inf`` marks an
infeasible point (here: a closed loop without the required decay); the line
search then shortens the step, which keeps every iterate feasible.  The
min-norm element of the convex hull of sampled gradients comes from the
abscissa back-end's :func:`~synth.design.delay.methods.bfgs._min_norm_hull`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import InvalidValueError
from ..delay.methods.bfgs import _min_norm_hull

__all__ = ["NonsmoothOptions", "NonsmoothRun", "bfgs_gradient_sampling"]


@dataclass(frozen=True)
class NonsmoothOptions:
    """Options of :func:`bfgs_gradient_sampling`.

    Parameters
    ----------
    maxiter : int
        BFGS iterations in total (default 60).
    gs_iter : int
        Gradient-sampling steps after BFGS stalls (default 10; 0: none).
    radius : float
        Sampling radius, relative to ``1 + ||x||`` (default 1e-2; shrinks tenfold when a step fails).
    min_radius : float
        Stop sampling below this relative radius (default 1e-6).
    gtol : float
        Stop when a (min-norm) gradient is below this (default 1e-8).
    ftol : float
        Stop when an iteration lowers ``f`` by less than ``ftol (1 + |f|)`` three times in a row (default 1e-5).
    c1, c2 : float
        Weak Wolfe constants (default 1e-4, 0.5).
    max_ls : int
        Line-search steps (default 30).
    """

    maxiter: int = 60
    gs_iter: int = 10
    radius: float = 1e-2
    min_radius: float = 1e-6
    gtol: float = 1e-8
    ftol: float = 1e-5
    c1: float = 1e-4
    c2: float = 0.5
    max_ls: int = 30

    def __post_init__(self) -> None:
        if not (0 < self.c1 < self.c2 < 1):
            raise InvalidValueError(f"NonsmoothOptions needs 0 < c1 < c2 < 1; got c1={self.c1}, c2={self.c2}")
        for name in ("maxiter", "max_ls"):
            if int(getattr(self, name)) < 1:
                raise InvalidValueError(f"NonsmoothOptions.{name} must be a positive integer; got {getattr(self, name)}")
        if int(self.gs_iter) < 0 or not (0 < self.min_radius <= self.radius):
            raise InvalidValueError("NonsmoothOptions needs gs_iter >= 0 and 0 < min_radius <= radius")


@dataclass(frozen=True)
class NonsmoothRun:
    """Outcome: the last point, its value, iterations, the accepted values, and why it stopped."""

    x: np.ndarray
    value: float
    iterations: int
    history: tuple[float, ...]
    reason: str
    evaluations: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)


def _wolfe(f, x, fx, gx, d, opts, stop):
    lo, hi, t = 0.0, math.inf, 1.0
    gd = float(gx @ d)
    best = None
    for _ in range(opts.max_ls):
        fv, gv = f(x + t * d)
        if math.isfinite(fv) and (best is None or fv < best[1]):
            best = (t, fv, gv)
        if math.isfinite(fv) and stop(fv):
            return t, fv, gv
        if not math.isfinite(fv) or fv > fx + opts.c1 * t * gd:
            hi = t
        elif not np.all(np.isfinite(gv)) or float(gv @ d) < opts.c2 * gd:
            lo = t
        else:
            return t, fv, gv
        t = 2.0 * lo if hi == math.inf else 0.5 * (lo + hi)
    if best is not None and best[1] < fx:
        return best
    return None


def _sampling(F, x, fx, gx, eps, gs_left, options, rng):
    """Gradient-sampling steps until one descends: ``(moved, x, fx, gx, eps, steps left)``.

    The min-norm element of the hull of gradients sampled in the ``eps``-ball
    (Burke, Lewis & Overton 2005) with an Armijo backtracking; the radius
    shrinks tenfold when a step finds no descent.
    """
    while gs_left > 0:
        gs_left -= 1
        grads = [gx] if np.all(np.isfinite(gx)) else []
        for _ in range(x.size + 2):
            u = rng.normal(size=x.size)
            u *= eps * rng.uniform() ** (1.0 / x.size) / np.linalg.norm(u)
            fv, gv = F(x + u)
            if math.isfinite(fv) and np.all(np.isfinite(gv)):
                grads.append(gv)
        if len(grads) < 2:
            eps *= 0.1
            continue
        gmin = _min_norm_hull(np.array(grads))
        nrm = float(np.linalg.norm(gmin))
        if nrm <= options.gtol:
            break
        t = 1.0
        for _ in range(30):
            fv, gv = F(x - t * gmin)
            if math.isfinite(fv) and fv < fx - 1e-6 * t * nrm * nrm:
                return True, x - t * gmin, fv, gv, eps, gs_left
            t *= 0.5
        eps *= 0.1
        if eps < options.min_radius * (1.0 + np.linalg.norm(x)):
            break
    return False, x, fx, gx, eps, gs_left


def bfgs_gradient_sampling(f, x0, *, options: NonsmoothOptions = NonsmoothOptions(), target: float = -math.inf,
                           rng: np.random.Generator | None = None) -> NonsmoothRun:
    """Minimize ``f`` from ``x0`` (or stop once ``f < target``): BFGS, then gradient sampling.

    ``f(x)`` returns ``(value, gradient)``; ``value = inf`` is infeasible.

    Examples
    --------
    A nonsmooth convex function, ``|x1| + 2 |x2|``:

    >>> def f(x):
    ...     return abs(x[0]) + 2 * abs(x[1]), np.array([np.sign(x[0]), 2 * np.sign(x[1])])
    >>> run = bfgs_gradient_sampling(f, np.array([1.3, -0.7]), rng=np.random.default_rng(0))
    >>> run.value < 1e-4
    True
    """
    rng = np.random.default_rng(0) if rng is None else rng
    count = [0]

    def F(x):
        count[0] += 1
        return f(x)

    def stop(v):
        return v < target

    x = np.asarray(x0, dtype=float).copy()
    fx, gx = F(x)
    hist = [fx]
    if not math.isfinite(fx):
        return NonsmoothRun(x, fx, 0, tuple(hist), "infeasible start", count[0])
    it = 0
    reason = "max_iterations"
    H = np.eye(x.size)
    fresh = True
    small = 0
    eps = options.radius * (1.0 + np.linalg.norm(x))
    gs_left = int(options.gs_iter)
    while it < options.maxiter:
        if stop(fx):
            reason = "target_reached"
            break
        step = None
        if np.all(np.isfinite(gx)) and np.linalg.norm(gx) > options.gtol:
            d = -H @ gx
            if gx @ d >= 0:
                H, fresh, d = np.eye(x.size), True, -gx
            step = _wolfe(F, x, fx, gx, d, options, stop)
        if step is None:  # BFGS stalled: gradient sampling
            if gs_left <= 0:
                reason = "stalled"
                break
            moved, x, fx, gx, eps, gs_left = _sampling(F, x, fx, gx, eps, gs_left, options, rng)
            if not moved:
                reason = "converged"
                break
            it += 1
            hist.append(fx)
            H, fresh = np.eye(x.size), True
            continue
        t, fv, gv = step
        s = t * d
        if np.all(np.isfinite(gv)):
            y = gv - gx
            sy = float(s @ y)
            if sy > 1e-14 * np.linalg.norm(s) * np.linalg.norm(y):
                if fresh:
                    H = np.eye(x.size) * sy / float(y @ y)
                    fresh = False
                rho = 1.0 / sy
                V = np.eye(x.size) - rho * np.outer(s, y)
                H = V @ H @ V.T + rho * np.outer(s, s)
        small = small + 1 if fx - fv < options.ftol * (1.0 + abs(fx)) else 0
        x, fx, gx = x + s, fv, gv
        it += 1
        hist.append(fx)
        if small >= 3:
            reason = "stagnated"
            break
    return NonsmoothRun(x, float(fx), it, tuple(hist), reason, count[0])
