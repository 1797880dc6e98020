"""Stabilization of chapter-3 delay loops: one call, several back-ends.

``stabilize(plant, controller0, method=...)`` tunes the free parameters of
``controller0`` so that the closed loop ``delay_closed_loop(plant, controller)``
has a spectral abscissa below ``target`` (stabilize mode, like the thesis's
Algorithm 3.1) or as small as possible (``target="minimize"``).  Back-ends:

* ``"casadi"`` -- epigraph NLP over tracked roots, IPOPT, trust region (:mod:`.casadi_sa`);
* ``"cpp"``    -- continuous pole placement, thesis Algorithm 3.1 (:mod:`.cpp`);
* ``"bfgs"``   -- BFGS + weak Wolfe + gradient sampling (:mod:`.bfgs`).

Every returned abscissa is recomputed by a fresh :func:`synth.rightmost_roots`.
:func:`lmi_max_delay` (:mod:`.lmi_krasovskii`) is the delay-dependent LMI baseline.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ....errors import InvalidValueError
from .base import MINIMIZE as MINIMIZE
from .base import History as History
from .base import StabilizationResult as StabilizationResult
from .base import Status as Status
from .base import Parameterization, check_inputs, finish
from .bfgs import BFGSOptions as BFGSOptions

__all__ = [
    "MINIMIZE", "History", "StabilizationResult", "Status", "BFGSOptions", "CPPOptions",
    "CasadiOptions", "stabilize", "METHODS", "DEFAULT_METHOD", "lmi_max_delay", "LMIDelayResult",
]

#: Back-ends accepted by :func:`stabilize`.
METHODS = ("casadi", "cpp", "bfgs")
#: The default back-end, chosen from :mod:`synth.bench.ch3_methods` and a sweep
#: over ``a in {1, 2, 3}``, ``a tau in {0.3, 0.6, 0.7, 0.72}``: CasADi reached the
#: smallest verified abscissa in every case (BFGS stalled at kinks in 3 of 12,
#: CPP stops short of the minimum), in 0.3-0.9 s per call.
DEFAULT_METHOD = "casadi"


def __getattr__(name: str):
    if name == "CPPOptions":
        from .cpp import CPPOptions
        return CPPOptions
    if name == "CasadiOptions":
        from .casadi_sa import CasadiOptions
        return CasadiOptions
    if name in ("lmi_max_delay", "LMIDelayResult"):
        from . import lmi_krasovskii
        return getattr(lmi_krasovskii, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _backend(method: str):
    if method == "bfgs":
        from .bfgs import BFGSOptions, run_bfgs
        return BFGSOptions, run_bfgs
    if method == "cpp":
        from .cpp import CPPOptions, run_cpp
        return CPPOptions, run_cpp
    if method == "casadi":
        from .casadi_sa import CasadiOptions, run_casadi
        return CasadiOptions, run_casadi
    raise InvalidValueError(f"method must be one of {METHODS}, got {method!r}")


def stabilize(
    plant,
    controller0,
    *,
    method: str = DEFAULT_METHOD,
    target: Any = 0.0,
    mode: str | None = None,
    options: Any = None,
    free: Any = None,
    max_gain: float | None = None,
    seed: int = 0,
) -> StabilizationResult:
    """Tune a controller so that the delay closed loop is stable (or its abscissa minimal).

    Solves ``min_q alpha(q)``, ``alpha(q) = max{Re lam : det Delta(lam; q) = 0}``,
    ``Delta(lam; q) = lam I - A0(q) - sum_k A_k(q) exp(-lam tau_k)`` for the loop
    :func:`synth.delay_closed_loop` ``(plant, controller0.with_parameters(p(q)))``;
    in stabilize mode it stops as soon as ``alpha < target``.

    Parameters
    ----------
    plant : DelayedFeedbackPlant
    controller0 : StaticGain, DynamicController or ArtificialDelayController
        Start point and structure (delays such as ``tau_c`` stay fixed).
    method : {"casadi", "cpp", "bfgs"}
    target : float or "minimize"
        Float: stop once the verified abscissa is below it (``success`` then).
        ``"minimize"``: minimize the abscissa (``success`` = normal end).
    mode : {"stabilize", "minimize"}, optional
        Alternative spelling: ``mode="minimize"`` is ``target="minimize"``;
        ``mode="stabilize"`` uses the float ``target``.
    options : BFGSOptions, CPPOptions, CasadiOptions or dict, optional
        Must match ``method`` (a dict is passed as keywords to that class);
        default options when None.
    free : None, sequence of bool or of parameter names
        Free parameters (see :class:`~.base.Parameterization`).
    max_gain : float, optional
        Box ``|q_j| <= max_gain`` on the free parameters.
    seed : int
        Seeds every random choice (multi-start, gradient sampling).

    Returns
    -------
    StabilizationResult
        ``abscissa`` comes from a fresh :func:`synth.rightmost_roots`.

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
    >>> r.success, bool(r.abscissa < 0)
    (True, True)
    """
    if mode is not None:
        if mode == "minimize":
            target = MINIMIZE
        elif mode != "stabilize":
            raise InvalidValueError(f"mode must be 'stabilize' or 'minimize', got {mode!r}")
        elif isinstance(target, str):
            raise InvalidValueError("mode='stabilize' needs a float target")
    check_inputs(plant, controller0, target)
    if not isinstance(method, str):
        raise InvalidValueError(f"method must be one of {METHODS}, got {method!r}")
    opt_cls, run = _backend(method)
    if options is None:
        options = opt_cls()
    elif isinstance(options, dict):
        try:
            options = opt_cls(**options)
        except TypeError as exc:
            raise InvalidValueError(f"options for method {method!r}: {exc}") from None
    elif not isinstance(options, opt_cls):
        raise InvalidValueError(f"options for method {method!r} must be {opt_cls.__name__}, got {type(options).__name__}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InvalidValueError(f"seed must be an integer, got {seed!r}")
    par = Parameterization.build(controller0, free, max_gain)
    rng = np.random.default_rng(int(seed))
    t0 = time.perf_counter()
    out = run(plant, par, target=target, options=options, rng=rng)
    seconds = time.perf_counter() - t0
    return finish(
        method=method, plant=plant, controller0=controller0, controller=par.controller(out.q), target=target,
        status=out.status, iterations=out.iterations, history=out.history, seconds=seconds, detail=out.detail,
    )
