"""The one registry of chapter-3 stabilization back-ends, and ``stabilize``.

Every back-end is a module with a frozen options dataclass and one function
``run(plant, par, *, target, options, rng) -> MethodOutput`` (SciPy's
``MINIMIZE_METHODS`` / CVXPY's ``SOLVER_MAP`` style):

=============== ============================ ==========================================
name            options                      what it does
=============== ============================ ==========================================
``nelder-mead`` :class:`NelderMeadOptions`   SciPy multistart on the collocation abscissa
``casadi``      :class:`CasadiOptions`       epigraph NLP over tracked roots, IPOPT, trust region
``bfgs``        :class:`BFGSOptions`         BFGS + weak Wolfe, then gradient sampling
``cpp``         :class:`CPPOptions`          continuous pole placement (thesis Algorithm 3.1)
``hybrid``      :class:`HybridOptions`       Nelder-Mead (<= 2 free parameters) or BFGS + sampling
=============== ============================ ==========================================

:func:`optimize` runs a back-end (no certificate: for inner loops such as the
maximal-delay search); :func:`stabilize` runs it and certifies the final
closed loop with :func:`synth.verify.certify.certify_delay_loop`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ....controllers import delay_closed_loop
from ....errors import InvalidValueError
from ....spectrum import rightmost_roots
from ....verify.certify import certify_delay_loop
from .base import MINIMIZE, MethodOutput, Parameterization, StabilizationResult, Status, check_inputs, is_minimize
from .bfgs import BFGSOptions, run_bfgs
from .casadi_sa import CasadiOptions, run_casadi
from .cpp import CPPOptions, run_cpp
from .hybrid import HybridOptions, run_hybrid
from .nelder_mead import NelderMeadOptions, run_nelder_mead

__all__ = ["Backend", "METHODS", "PENDING", "DEFAULT_METHOD", "optimize", "finish", "stabilize", "resolve_options"]


@dataclass(frozen=True)
class Backend:
    """One registered back-end: its options class and its run function."""

    name: str
    options: type
    run: Callable[..., MethodOutput]
    summary: str


#: Back-ends accepted by :func:`stabilize`, the maximal-delay search and the runner.
METHODS: dict[str, Backend] = {
    "nelder-mead": Backend("nelder-mead", NelderMeadOptions, run_nelder_mead,
                           "SciPy Nelder-Mead multistart on the collocation abscissa, surface seeds"),
    "casadi": Backend("casadi", CasadiOptions, run_casadi, "epigraph NLP over tracked roots (CasADi/IPOPT), trust region"),
    "bfgs": Backend("bfgs", BFGSOptions, run_bfgs, "BFGS with weak Wolfe line search, then gradient sampling"),
    "cpp": Backend("cpp", CPPOptions, run_cpp, "continuous pole placement (thesis Algorithm 3.1)"),
    "hybrid": Backend("hybrid", HybridOptions, run_hybrid,
                      "Nelder-Mead for <= 2 free parameters, else BFGS + gradient sampling (degree-12 lean inner "
                      "roots, stop on stagnation)"),
}

#: Back-ends :func:`stabilize` / :func:`optimize` accept that the problem-file options
#: (``synth.problems.options.DELAY_METHODS``) do not declare yet; each moves into
#: :data:`METHODS` once declared there.
PENDING: dict[str, Backend] = {}

#: The default back-end, by measurement (``python -m synth.bench.ch3_methods --repeats 1`` and
#: ``python -m synth.bench.ch3 --quick``, side by side in one run on a shared 2-core machine, so
#: times are noisy): in minimize mode Nelder-Mead reached the same certified abscissa as CasADi
#: (within 1e-6) on all four cases (Ex. 3.4; Ex. 3.6 at tau_s = 0.25 and 0.2565; the static
#: Lambert-W loop) in 0.39 / 0.51 / 0.43 / 0.05 s against CasADi's 0.69 / 1.33 / 0.82 / 0.62 s
#: (BFGS 2.2 / 1.2 / 1.5 / 0.7 s; CPP stops short: -1.636 vs -1.836 at Ex. 3.6); every
#: stabilize-mode run of every back-end certified.  In the Ex. 3.4 maximal-delay search
#: (tol 1e-4) both found tau_max = 0.35653, Nelder-Mead in 3.1 s, CasADi in 3.4 s.
#: Then ``python -m synth.bench.ch3_peers`` (12 problems: the thesis loops, MIMO plants with input
#: delay n = 4..10, static and order-1/2 controllers, twins of tdcpy's docstring examples; every final
#: controller certified by ``certify_delay_loop``; one run beside tdcpy 0.0.1 on a loaded machine):
#: ``hybrid`` reached an equal or lower certified abscissa than tdcpy in at most half its time on 9 of
#: 12 problems against 5 of 12 for Nelder-Mead, and is identical to Nelder-Mead on <= 2-parameter loops
#: (the thesis's), so it is the default.
#: Re-measured after the hybrid's BFGS branch got the lean inner evaluation and the stagnation stop
#: (``python -m synth.bench.ch3_peers``, all back-ends, one run on the shared 2-core machine): the goal
#: holds on 12 of 12 (before: 11; "tdcpy docstring (design_bfgs)" failed at 0.748 s vs tdcpy's 0.297 s).
#: Hybrid / tdcpy certified abscissa and seconds, BFGS-branch problems: 4-state -1.355 in 0.19 s /
#: -0.309 in 6.7 s; MIMO n=6 -1.010 in 0.88 s / +0.259 in 5.1 s; n=8 -0.632 in 1.42 s / +0.123 in 15.0 s;
#: n=10 -0.260 in 1.57 s / +0.069 in 7.2 s; n=5 order 1 -2.208 in 0.78 s / -0.489 in 2.4 s; order 2
#: -2.622 in 1.08 s / -0.534 in 24.2 s; docstring (design_bfgs) -3.046 in 0.110 s / -3.003 in 0.321 s
#: (ratio 0.34; the closest are Ex. 3.4 on the Nelder-Mead branch, 0.40, and n=5 order 1, 0.32).
#: The stagnation stop costs depth: the full ``bfgs`` back-end reaches -1.419 / -1.052 / -0.758 / -0.270 /
#: -2.330 / -2.701 / -3.458 on those rows in 14.9 / 11.5 / 41.4 / 65.8 / 19.1 / 43.7 / 1.0 s.
DEFAULT_METHOD = "hybrid"


def resolve_options(method: Any, options: Any) -> tuple[Backend, Any]:
    """The registry entry of ``method`` and its options object (from None, a dict or an instance)."""
    table = METHODS | PENDING
    if not isinstance(method, str) or method not in table:
        raise InvalidValueError(f"method must be one of {tuple(table)}, got {method!r}")
    be = table[method]
    if options is None:
        return be, be.options()
    if isinstance(options, dict):
        try:
            return be, be.options(**options)
        except TypeError as exc:
            raise InvalidValueError(f"options for method {method!r}: {exc}") from None
    if not isinstance(options, be.options):
        raise InvalidValueError(f"options for method {method!r} must be {be.options.__name__}, "
                                f"got {type(options).__name__}")
    return be, options


def _target(target: Any, mode: str | None) -> Any:
    if mode is None:
        return target
    if mode == "minimize":
        return MINIMIZE
    if mode != "stabilize":
        raise InvalidValueError(f"mode must be 'stabilize' or 'minimize', got {mode!r}")
    if isinstance(target, str):
        raise InvalidValueError("mode='stabilize' needs a float target")
    return target


def optimize(plant, controller0, *, method: str = DEFAULT_METHOD, target: Any = 0.0, options: Any = None,
             free: Any = None, max_gain: float | None = None, seed: int = 0) -> MethodOutput:
    """Run one back-end from ``controller0``; no certificate (an inner-loop step).

    Returns the back-end's :class:`~.base.MethodOutput` with ``controller`` set.
    Same arguments as :func:`stabilize`.
    """
    check_inputs(plant, controller0, target)
    be, options = resolve_options(method, options)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InvalidValueError(f"seed must be an integer, got {seed!r}")
    par = Parameterization.build(controller0, free, max_gain)
    out = be.run(plant, par, target=target, options=options, rng=np.random.default_rng(int(seed)))
    return dataclasses.replace(out, controller=par.controller(out.q))


def _final_status(stop: Status, cert, target: Any) -> Status:
    """Final status from the back-end's stop reason and the certificate."""
    if cert.status.value == "failed":
        return Status.verification_failed
    if stop is Status.numerical_failure:
        return stop
    if cert.status.value == "inaccurate":
        return Status.not_certified
    if is_minimize(target):
        return Status.converged if stop in (Status.converged, Status.target_reached) else stop
    if cert.value + cert.figures["eps"] < float(target):
        return Status.target_reached
    return Status.target_not_reached


def finish(plant, controller0, out: MethodOutput, *, method: str, target: Any, seconds: float) -> StabilizationResult:
    """Certify the final controller of ``out`` and assemble the result (status from both)."""
    system = delay_closed_loop(plant, out.controller)
    decay = 0.0 if is_minimize(target) else max(0.0, -float(target))
    cert = certify_delay_loop(system, decay=decay)
    try:
        roots = rightmost_roots(system, count=6, certify=False).roots
    except (np.linalg.LinAlgError, ArithmeticError):
        roots = np.array([], dtype=complex)
    return StabilizationResult(
        status=_final_status(out.status, cert, target), stop=out.status, method=method, controller=out.controller,
        abscissa=float("nan") if cert.value is None else float(cert.value), roots=roots,
        iterations=int(out.iterations), history=out.history, seconds=float(seconds), target=target, plant=plant,
        controller0=controller0, certificate=cert, detail=out.detail)


def stabilize(plant, controller0, *, method: str = DEFAULT_METHOD, target: Any = 0.0, mode: str | None = None,
              options: Any = None, free: Any = None, max_gain: float | None = None,
              seed: int = 0) -> StabilizationResult:
    """Tune a controller so that the delay closed loop is stable (or its abscissa minimal).

    Solves ``min_q alpha(q)``, ``alpha(q) = max{Re lam : det Delta(lam; q) = 0}``,
    ``Delta(lam; q) = lam I - A0(q) - sum_k A_k(q) exp(-lam tau_k)`` for the loop
    :func:`synth.delay_closed_loop` ``(plant, controller0.with_parameters(p(q)))``;
    in stabilize mode it stops as soon as ``alpha < target``.  The final loop is
    certified by :func:`synth.verify.certify.certify_delay_loop`.

    Parameters
    ----------
    plant : DelayedFeedbackPlant
    controller0 : StaticGain, DynamicController or ArtificialDelayController
        Start point and structure (delays such as ``tau_c`` stay fixed).
    method : str
        A key of :data:`METHODS` (default :data:`DEFAULT_METHOD`).
    target : float or "minimize"
        Float: stop once the abscissa is below it; ``success`` when the
        certificate proves ``alpha < target``.  ``"minimize"``: minimize;
        ``success`` when the back-end converged and the result is certified.
    mode : {"stabilize", "minimize"}, optional
        ``mode="minimize"`` is ``target="minimize"``.
    options : options dataclass of ``method``, or dict of its fields, optional
    free : None, sequence of bool, of parameter names or of indices
        Free parameters (see :class:`~.base.Parameterization`).
    max_gain : float, optional
        Box ``|q_j| <= max_gain`` on the free parameters.
    seed : int
        Seeds every random choice (multi-start, gradient sampling).

    Returns
    -------
    StabilizationResult
        ``status`` and ``success`` derive from the back-end's stop reason and
        the certificate.

    Raises
    ------
    InvalidValueError
        Wrong plant/controller type, unknown method, options of another method,
        bad ``target`` or ``free``.
    DimensionError
        Controller does not fit the plant; ``free`` of the wrong length.

    Examples
    --------
    ``x' = x + u(t - 0.5)``, static ``u = k x``: stabilizable since ``a tau < 1``.

    >>> from synth import DelayedFeedbackPlant, StaticGain
    >>> r = stabilize(DelayedFeedbackPlant.scalar(1.0, 1.0, 0.5), StaticGain([[-0.1]]), method="bfgs")
    >>> r.success, r.status.name, r.certificate.status.value, bool(r.abscissa < 0)
    (True, 'target_reached', 'certified', True)
    """
    target = _target(target, mode)
    t0 = time.perf_counter()
    out = optimize(plant, controller0, method=method, target=target, options=options, free=free,
                   max_gain=max_gain, seed=seed)
    return finish(plant, controller0, out, method=method, target=target, seconds=time.perf_counter() - t0)
