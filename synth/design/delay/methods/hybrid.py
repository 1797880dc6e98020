"""The default back-end: Nelder-Mead for few parameters, BFGS + gradient sampling for more.

Measured side by side (``python -m synth.bench.ch3_peers``): on the thesis's
two-parameter artificial-delay loops Nelder-Mead on the collocation abscissa
reaches the optimum (a kink with several active roots) 3-5x faster than
BFGS; from three or more free parameters Nelder-Mead stalls far from it
(abscissa +0.46 against -1.42 on a 4-state, 2-input plant with 8 gains)
while BFGS with gradient sampling keeps descending.  This back-end picks by
the number of free parameters, then polishes:

* ``nq <= nm_max_params``: Nelder-Mead (its own multistart/polish), then in
  minimize mode a short BFGS + gradient-sampling run from its best point;
* otherwise: BFGS + gradient sampling from the start, stopped on
  stagnation (stop reason ``stagnated``: no stationarity is claimed), then
  (minimize mode) ``restarts`` seeded BFGS runs from perturbations of the
  best point, kept only when they end lower.

The inner evaluations are the uncertified fast path (Nelder-Mead: collocation
eigenvalues; BFGS: :func:`~.evaluate.lean_abscissa_and_gradient`, Newton on the
rightmost collocation estimates and the gradient from the same root); the final
controller is certified by :func:`.registry.finish`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ....errors import InvalidValueError
from .base import History, MethodOutput, Parameterization, Status, is_minimize
from .bfgs import BFGSOptions, run_bfgs
from .evaluate import abscissa_and_gradient
from .nelder_mead import NelderMeadOptions, run_nelder_mead

__all__ = ["HybridOptions", "run_hybrid"]


@dataclass(frozen=True)
class HybridOptions:
    """Options of the default (hybrid) back-end.

    Parameters
    ----------
    nm_max_params : int
        Use Nelder-Mead first when at most this many parameters are free.
    polish : bool
        Minimize mode: refine Nelder-Mead's point with BFGS + gradient sampling.
    restarts : int
        Minimize mode, BFGS branch: extra BFGS runs from seeded perturbations
        (relative size ``spread``) of the best point.
    spread : float
    nelder_mead : NelderMeadOptions
    bfgs : BFGSOptions
        Options of the BFGS phase: degree-12 lean inner evaluations of 4 roots;
        it stops on stagnation -- less than ``1e-2 (1 + |alpha|)`` gained over
        the last 8 iterations -- (500 iterations at most), then gradient
        sampling runs only while each step (with its BFGS restart, which keeps
        the inverse Hessian) gains at least that much (20 steps at most).
    polish_bfgs : BFGSOptions
        Options of the short BFGS polish after Nelder-Mead.
    """

    nm_max_params: int = 2
    polish: bool = False
    restarts: int = 0
    spread: float = 0.3
    nelder_mead: NelderMeadOptions = dataclasses.field(default_factory=NelderMeadOptions)
    bfgs: BFGSOptions = dataclasses.field(default_factory=lambda: BFGSOptions(
        degree=12, count=4, maxiter=500, gs_iter=20, stall_window=8, stall_tol=1e-2, lean=True,
        keep_hessian=True))
    polish_bfgs: BFGSOptions = dataclasses.field(
        default_factory=lambda: BFGSOptions(degree=12, maxiter=20, gs_iter=5))

    def __post_init__(self) -> None:
        for name in ("nm_max_params", "restarts"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                raise InvalidValueError(f"HybridOptions.{name} must be an integer >= 0, got {v!r}")
        if not self.spread >= 0:
            raise InvalidValueError(f"HybridOptions.spread must be >= 0, got {self.spread!r}")
        for name, cls in (("nelder_mead", NelderMeadOptions), ("bfgs", BFGSOptions), ("polish_bfgs", BFGSOptions)):
            if not isinstance(getattr(self, name), cls):
                raise InvalidValueError(f"HybridOptions.{name} must be a {cls.__name__}")


def _join(a: History, b: History) -> History:
    return History(np.concatenate([a.abscissa, b.abscissa]), np.vstack([a.rightmost, b.rightmost]),
                   np.vstack([a.parameters, b.parameters]))


def _value(plant, par: Parameterization, q: np.ndarray, degree: int) -> float:
    """The inner abscissa of ``q`` at one common degree (to compare the phases' ends)."""
    ev = abscissa_and_gradient(plant, par, q, degree=degree, gradient=False)
    return ev.abscissa if ev.ok else np.inf


def _from(par: Parameterization, q: np.ndarray) -> Parameterization:
    return dataclasses.replace(par, controller0=par.controller(q))


def run_hybrid(plant, par: Parameterization, *, target, options: HybridOptions,
               rng: np.random.Generator) -> MethodOutput:
    """Nelder-Mead (few parameters) or BFGS + gradient sampling, then a polish; see the module text."""
    minimize = is_minimize(target)
    nq = int(par.mask.sum())
    deg = int(options.bfgs.degree or 12)
    if nq <= options.nm_max_params:
        out = run_nelder_mead(plant, par, target=target, options=options.nelder_mead, rng=rng)
        label = "nelder-mead"
        polish = [options.polish_bfgs] if (minimize and options.polish) else []
    else:
        out = run_bfgs(plant, par, target=target, options=options.bfgs, rng=rng)
        label = "bfgs"
        polish = [options.bfgs] * (int(options.restarts) if minimize else 0)
    if out.status is Status.target_reached or not polish:
        return dataclasses.replace(out, detail=f"{label}: {out.detail}")
    best_q, best_f = out.q, _value(plant, par, out.q, deg)
    hist, its, kept = out.history, out.iterations, 0
    for k, opts in enumerate(polish):
        q0 = best_q if label == "nelder-mead" else best_q + options.spread * (1 + np.abs(best_q)) * rng.normal(size=nq)
        q0 = np.clip(q0, -par.max_gain, par.max_gain)
        o = run_bfgs(plant, _from(par, q0), target=target, options=opts, rng=rng)
        f = _value(plant, par, o.q, deg)
        hist, its = _join(hist, o.history), its + o.iterations
        if f < best_f:
            best_q, best_f, kept = o.q, f, kept + 1
    return MethodOutput(best_q, out.status, its, hist, f"{label} then {len(polish)} BFGS polish run(s), {kept} kept")
