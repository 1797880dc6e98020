"""Objective ``max-robust-region``: controllers that tolerate uncertainty and delay at once.

For a fixed structure (the parameters of ``controller0``), find the largest
``R`` such that the loop is stable with decay ``decay`` for every ``r in [-R,
R]`` and every loop delay ``t in [0, tau_bar]`` (or the largest ``tau_bar`` at
a given ``R``).  The search minimizes, for a trial size, the *sampled* worst
abscissa ::

    f(p) = max over (r, t) in a grid of the box of alpha(loop(p; r, t))

(the collocation abscissa at a low fixed degree, uncertified: the optimizers'
fast path), a nonsmooth function, with SciPy's Nelder-Mead warm-started at
the current controller; the size is bisected, and every accepted size is
proven by :func:`synth.verify.certify_robust_region` with the same decay: the
returned ``R`` is the largest *certified* one, never a sampled one.
:func:`robust_tradeoff` traces ``R*(tau_bar)``, warm-started along the curve.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from scipy.optimize import minimize

from .._validate import as_scalar
from ..errors import InvalidValueError
from ..spectrum.collocation import generator_matrix
from ..spectrum.eigs import dense_eigvals
from ..verify.certificate import Certificate, Status
from ..verify.robust_family import family_from
from ..verify.robust_region import certify_family_box, sub_box_certificate
from ._robust_curve import _monotone, _same_controller

__all__ = ["RobustRegionDesign", "add_decoupled_states", "delay_free_start", "maximize_robust_region",
           "robust_tradeoff", "sampled_delay_free_design", "sampled_worst_abscissa"]

#: gain bound of :func:`delay_free_start` (the tolerable loop delay falls as the gains grow: the thesis's
#: order-1 controllers of Ex 2.1-2.3, gains ~100, tolerate loop delays of 0.014-0.07 only)
DELAY_FREE_START_PMAX = 5.0

#: options of :func:`synth.design.uncertain.fixed_order.design_fixed_order` for ``delay_free_start(quick=True)``
#: (one start, six restarts of 200 evaluations: ~1 s instead of 6-20 s at orders 1-3 on the report's plants)
QUICK_FIXED_ORDER = {"starts": 1, "maxfev": 200, "max_restarts": 6}

_PENALTY = 1e6


@dataclass(frozen=True)
class RobustRegionDesign:
    """Result of :func:`maximize_robust_region`.

    Attributes
    ----------
    controller : the best controller found (certified at ``R``, ``tau_bar`` when ``status`` is CERTIFIED)
    R, tau_bar : float
        The certified box ``[-R, R] x [0, tau_bar]`` (the searched one is the largest certified;
        ``R = 0`` / ``tau_bar = 0`` when nothing was certified).
    decay : float
    certificate : Certificate or None
        The ``robust-region`` certificate of the returned box.
    status : Status
        ``certificate.status`` (FAILED when no box was certified).
    sampled : float
        The sampled worst abscissa of ``controller`` on the returned box (uncertified).
    evaluations : int
        Objective evaluations.
    seconds : float
    message : str
    """

    controller: Any
    R: float
    tau_bar: float
    decay: float
    certificate: Certificate | None
    status: Status
    sampled: float
    evaluations: int
    seconds: float
    message: str

    @property
    def certified(self) -> bool:
        return self.status is Status.CERTIFIED

    def to_json(self) -> dict:
        return {"R": self.R, "tau_bar": self.tau_bar, "decay": self.decay, "status": self.status.value,
                "sampled": self.sampled, "evaluations": self.evaluations, "seconds": self.seconds,
                "parameters": [float(x) for x in self.controller.parameters], "message": self.message,
                "certificate": None if self.certificate is None else self.certificate.to_json()}


def _abscissa(system, degree: int) -> float:
    if not system.delays:
        return float(np.max(np.linalg.eigvals(system.A0).real))
    ev = dense_eigvals(generator_matrix(system, degree))
    return float(np.max(ev.real)) if ev.size and np.all(np.isfinite(ev)) else _PENALTY


def sampled_worst_abscissa(family, R: float, tau_bar: float, *, n_r: int = 3, n_t: int = 3, degree: int = 10) -> float:
    """``max`` of the (uncertified, collocation) abscissa over an ``n_r x n_t`` grid of ``[-R, R] x [0, tau_bar]``.

    Examples
    --------
    >>> from synth.verify.robust_family import AffineDelayFamily
    >>> fam = AffineDelayFamily([[1.0]], [[0.0]], [([[-3.0]], [[-3.0]], 1.0)])
    >>> round(sampled_worst_abscissa(fam, 0.2, 0.0), 6)  # t = 0: the ODE 1 - 3 (1 + r) at r = -0.2
    -1.4
    """
    rs = np.linspace(-R, R, n_r) if R > 0 else [0.0]
    ts = np.linspace(0.0, tau_bar, n_t) if tau_bar > 0 else [0.0]
    worst = -math.inf
    for r in rs:
        for t in ts:
            worst = max(worst, _abscissa(family.at(float(r), float(t)), degree))
    return worst


def _search(plant, controller, R, tau_bar, decay, maxiter, n_r, n_t, sampler=None, max_gain=None):
    """Nelder-Mead on the sampled worst abscissa at one box; returns (controller, value, evaluations).

    ``max_gain``: a parameter vector with an entry beyond it scores :data:`_PENALTY` (never accepted).

    ``sampler`` (an :class:`~synth.design._robust_sampler.AffineSampler` of the structure) is the fast
    path of the same objective; without it every evaluation builds the family through ``family_from``.
    """
    p0 = controller.parameters
    count = [0]

    def f(p):
        count[0] += 1
        if max_gain is not None and np.any(np.abs(p) > max_gain):
            return _PENALTY
        try:
            if sampler is not None:
                return sampler.worst(p, R, tau_bar, n_r=n_r, n_t=n_t)
            fam = family_from(plant, controller.with_parameters(p))
            return sampled_worst_abscissa(fam, R, tau_bar, n_r=n_r, n_t=n_t)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            return _PENALTY

    v0 = f(p0)
    if v0 < -decay - 0.05 * (1 + decay):  # already comfortably feasible: no search
        return controller, v0, count[0]
    step = 0.1 * np.maximum(np.abs(p0), 0.1)
    simplex = np.vstack([p0] + [p0 + step[i] * np.eye(p0.size)[i] for i in range(p0.size)])
    res = minimize(f, p0, method="Nelder-Mead",
                   options={"maxiter": maxiter, "initial_simplex": simplex, "xatol": 1e-8, "fatol": 1e-10})
    best = res.x if res.fun < v0 else p0
    return controller.with_parameters(best), float(min(res.fun, v0)), count[0]


def _sampler(plant, controller0, degree=10):
    from ._robust_sampler import AffineSampler

    try:
        return AffineSampler(plant, controller0, degree)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None


def maximize_robust_region(plant: Any, controller0: Any, *, tau_bar: float | None = None, R: float | None = None,
                           decay: float = 0.05, size_max: float = 2.0, tol: float = 0.01, maxiter: int = 150,
                           n_r: int = 3, n_t: int = 3, max_cells: int = 200000,
                           start_size: float = 0.0, degree: int = 10,
                           max_gain: float | None = None,
                           start_design: RobustRegionDesign | None = None) -> RobustRegionDesign:
    """Largest certified ``R`` at ``tau_bar`` (or ``tau_bar`` at ``R``) over the structure of ``controller0``.

    Bisection on the size ``x`` (``R`` when ``tau_bar`` is given, else
    ``tau_bar``) in ``[0, size_max]``: at each trial ``x`` the sampled worst
    abscissa is minimized from the best controller so far (module
    docstring); a trial is accepted only when the minimized value is below
    ``-decay`` *and* :func:`synth.verify.certify_robust_region` certifies the
    box with that decay.  Stops when the bracket is narrower than ``tol``
    (relative to ``size_max``).

    Parameters
    ----------
    plant : object with ``.at(r) -> DelayedFeedbackPlant`` (e.g. :func:`synth.delayed_plant` with ``dA``/``dB``)
    controller0 : StaticGain or DynamicController
        Structure and warm start.
    tau_bar, R : float
        Exactly one of them: the fixed side of the box.
    decay : float
        Required decay rate inside the box (default 0.05: marginal is not a result).
    start_size : float
        A size at which ``controller0`` is expected to be certified (e.g. the previous point of a
        trade-off curve): it is certified first and, if it is, the bisection starts from
        ``[start_size, size_max]`` (otherwise from ``[0, size_max]``).
    degree : int
        Collocation degree of the sampled objective (search only; the certificate does not use it).
    max_gain : float, optional
        The search keeps every controller parameter within ``|p| <= max_gain`` (None: unbounded);
        ``controller0`` should lie inside.
    start_design : RobustRegionDesign, optional
        A design of ``controller0`` itself (same type, order and parameters; e.g. the previous point of a
        trade-off curve).  Where its CERTIFIED box contains the start box ``start_size`` (with at least
        ``decay``), its certificate covers the start box (:func:`synth.verify.robust_region.sub_box_certificate`)
        instead of a new branch and bound.

    Returns
    -------
    RobustRegionDesign

    Raises
    ------
    InvalidValueError
        Neither or both of ``tau_bar`` / ``R``; bad numbers.

    Examples
    --------
    The plant ``1/(s - 1)`` with gain ``1 + r`` and loop delay up to 0.2:
    a static gain ``u = k x``.

    >>> import synth
    >>> p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    >>> d = maximize_robust_region(p, synth.StaticGain([[-2.0]]), tau_bar=0.2, decay=0.05, tol=0.25, size_max=1.0)
    >>> d.status.value, d.R >= 0.5
    ('certified', True)
    """
    if (tau_bar is None) == (R is None):
        raise InvalidValueError("give exactly one of tau_bar (maximize R) or R (maximize tau_bar)")
    fixed = as_scalar("tau_bar" if R is None else "R", tau_bar if R is None else R, nonnegative=True)
    decay = as_scalar("decay", decay, nonnegative=True)
    size_max = as_scalar("size_max", size_max, positive=True)
    tol = as_scalar("tol", tol, positive=True)
    grow_R = R is None
    t0 = time.perf_counter()

    def box(x):
        return (x, fixed) if grow_R else (fixed, x)

    def certify(ctrl, x, known=None, sampled=False):
        Rx, tx = box(x)
        c = sub_box_certificate(known, (-Rx, Rx), (0.0, tx), decay)
        if c is not None:
            return c
        # after a search (sampled): its grid held the corners, found below -decay; the proof does not use them
        return certify_family_box(family_from(plant, ctrl), (-Rx, Rx), (0.0, tx), decay=decay, max_cells=max_cells,
                                  corners=not sampled)

    known = None
    if start_design is not None:
        if not isinstance(start_design, RobustRegionDesign) or not _same_controller(start_design.controller,
                                                                                     controller0):
            raise InvalidValueError("start_design must be a RobustRegionDesign of controller0 itself (same type, "
                                    "order and parameters)")
        known = start_design.certificate

    evals = 0
    sampler = _sampler(plant, controller0, degree)
    best_ctrl, best_x, best_cert = controller0, 0.0, None
    start_size = as_scalar("start_size", start_size, nonnegative=True)
    lo, hi = 0.0, size_max
    cert0 = certify(controller0, min(start_size, size_max), known)
    if cert0.certified:
        best_cert, best_x, lo = cert0, min(start_size, size_max), min(start_size, size_max)
    elif start_size > 0:
        cert0 = certify(controller0, 0.0, known)
        best_cert = cert0 if cert0.certified else None
    ctrl = controller0
    while hi - lo > tol * size_max:
        x = 0.5 * (lo + hi)
        Rx, tx = box(x)
        ctrl_x, val, n = _search(plant, ctrl, Rx, tx, decay, maxiter, n_r, n_t, sampler, max_gain)
        evals += n
        ok = False
        if val < -decay:
            c = certify(ctrl_x, x, sampled=n_r >= 2 and n_t >= 2)
            ok = c.certified
            if ok:
                best_ctrl, best_x, best_cert, ctrl = ctrl_x, x, c, ctrl_x
        lo, hi = (x, hi) if ok else (lo, x)
    seconds = time.perf_counter() - t0
    Rb, tb = box(best_x)
    if best_cert is None:
        return RobustRegionDesign(controller0, 0.0 if grow_R else fixed, fixed if grow_R else 0.0, decay, cert0,
                                  Status.FAILED, math.nan, evals, seconds,
                                  f"no box certified, not even the nominal one ({cert0.message})")
    sampled = sampled_worst_abscissa(family_from(plant, best_ctrl), Rb, tb, n_r=n_r, n_t=n_t)
    what = f"R = {Rb:.4g} at tau_bar = {tb:.4g}" if grow_R else f"tau_bar = {tb:.4g} at R = {Rb:.4g}"
    return RobustRegionDesign(best_ctrl, Rb, tb, decay, best_cert, best_cert.status, sampled, evals, seconds,
                              f"certified {what} with decay {decay:g} (bracket [{lo:.4g}, {hi:.4g}])")


def robust_tradeoff(plant: Any, controller0: Any, tau_bars: Sequence[float], **options) -> tuple[RobustRegionDesign, ...]:
    """The trade-off curve ``R*(tau_bar)`` of a structure, certified point by point.

    Calls :func:`maximize_robust_region` at each ``tau_bar``, largest first,
    warm-started at the previous certified point's controller *and* size: a
    box ``[-R, R] x [0, tau_bar]`` certified at a larger ``tau_bar`` contains
    the one at a smaller ``tau_bar``, so the bisection starts from that ``R``
    (``start_size``; that point's certificate covers the new box, :func:`sub_box_certificate`).  A point whose own
    search ends below a point at a larger ``tau_bar`` takes that controller,
    re-certified on its box (:func:`_monotone`).  Returned in the given order.

    Examples
    --------
    >>> import synth
    >>> p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    >>> curve = robust_tradeoff(p, synth.StaticGain([[-2.0]]), [0.1, 0.3], tol=0.3, size_max=1.0)
    >>> [d.certified for d in curve], curve[0].R >= curve[1].R
    ([True, True], True)
    """
    order = sorted(range(len(tau_bars)), key=lambda i: -float(tau_bars[i]))
    out: list = [None] * len(tau_bars)
    ctrl, start, prev = controller0, 0.0, None
    for i in order:  # largest tau_bar first: its certified box contains the next point's [-R, R] x [0, tau_bar]
        d = maximize_robust_region(plant, ctrl, tau_bar=tau_bars[i], start_size=start, start_design=prev, **options)
        out[i] = d
        if d.certified:
            ctrl, start, prev = d.controller, d.R, d
    return tuple(_monotone(plant, out, options.get("decay", 0.05), options.get("max_cells", 200000)))


def delay_free_start(plant: Any, order: int = 1, *, p_max: float = DELAY_FREE_START_PMAX, quick: bool = False,
                     start: Any = None, decay: float = 0.05, size_max: float = 2.0):
    """A start for :func:`maximize_robust_region` of a dynamic structure: the best *delay-free* design of
    this order for the same uncertain plant at a moderate gain bound.

    :func:`synth.design.uncertain.fixed_order.design_fixed_order` (coefficient space, certified by
    Lemma 2.1 at zero delay). ``None`` where that method does not apply (output feedback, state delays,
    several inputs, rank of ``[dA dB]`` above one) or finds nothing. Measured on Ex 2.1's plant with
    an input delay up to 0.1 (decay 0.05): from the decoupled static start order 1 stays at the static
    R = 0.887; from this start it reaches 1.29.  ``quick`` runs the design with :data:`QUICK_FIXED_ORDER`
    (the report's orders 2 and 3; at order 1 it costs the report's Ex 2.1 curve its gain: 1.19 at every
    point instead of 1.33 / 1.29 / 1.19).

    Where the coefficient-space method does not apply (several inputs, rank of ``[dA dB]`` above one)
    and a ``start`` controller is given, the fallback :func:`sampled_delay_free_design`: ``start`` raised
    to ``order`` (:func:`add_decoupled_states`), then the largest delay-free ``R`` (bisection on
    ``[0, size_max]``) at which Nelder-Mead brings the sampled abscissa over ``r`` below ``-decay`` with
    every parameter within ``p_max`` (uncertified: a start only).  Measured on problems/robust/robust_mimo
    (tau_bar 0.2, decay 0.05) with the cap raised from 3 to 4.9: static R = 4.29, order 1 from the static
    design with a decoupled state 4.29, order 1 from this start 4.25 -- dynamic feedback gains nothing there.

    Examples
    --------
    >>> import synth
    >>> c = delay_free_start(synth.delayed_plant([[1.0]], [[1.0]], dB=[[1.0]], tau_a=0.2))
    >>> c.Ac.shape, bool(abs(c.Dc).max() <= DELAY_FREE_START_PMAX)
    ((1, 1), True)
    """
    from .uncertain.fixed_order import design_fixed_order
    from .uncertain.pq_space import pq_maps
    from ..systems import UncertainPlant

    if not getattr(plant, "state_feedback", True) or getattr(plant, "state_delays", ()):
        return None
    u = UncertainPlant(A=plant.A, B=plant.B, dA=plant.dA, dB=plant.dB)
    if pq_maps(u, order) is None:
        if start is None:
            return None
        return sampled_delay_free_design(plant, add_decoupled_states(start, order), p_max=p_max, decay=decay,
                                         size_max=size_max)
    res = design_fixed_order(u, order, p_max=p_max, **(QUICK_FIXED_ORDER if quick else {"starts": 2}))
    return res.controller if res.success and res.controller is not None else None


def add_decoupled_states(controller: Any, order: int, *, pole: float = -1.0):
    """``controller`` raised to ``order`` states by states that do not act on the plant (a start of that order).

    A static ``K`` becomes ``Ac = pole I, Bc = 1, Cc = 0, Dc = K``; a dynamic controller gets the same
    block appended (``Ac = diag(Ac, pole I)``, ``Bc`` stacked with ones, ``Cc`` padded with zeros).  The
    loop is block triangular: its roots are the old loop's plus ``pole`` (for every ``r`` and delay), so
    a box certified for ``controller`` with a decay below ``-pole`` is certified for the result too.
    ``Bc = 1`` rather than 0: with both ``Bc`` and ``Cc`` zero the coupling ``Bc Cc`` is flat to first
    order and Nelder-Mead does not leave the start.

    Examples
    --------
    >>> import synth
    >>> c = add_decoupled_states(synth.StaticGain([[-2.0, 1.0]]), 2)
    >>> c.Ac.tolist(), c.Bc.tolist(), c.Cc.tolist(), c.Dc.tolist()
    ([[-1.0, 0.0], [0.0, -1.0]], [[1.0, 1.0], [1.0, 1.0]], [[0.0, 0.0]], [[-2.0, 1.0]])
    >>> add_decoupled_states(c, 3).Ac.shape
    (3, 3)
    """
    from ..controllers import DynamicController

    q0 = int(controller.order)
    if order < q0:
        raise InvalidValueError(f"order must be >= the controller's order {q0}; got {order}")
    if hasattr(controller, "Ac"):
        Ac, Bc, Cc, Dc = (np.asarray(x, dtype=float) for x in (controller.Ac, controller.Bc, controller.Cc, controller.Dc))
    else:
        Dc = np.asarray(controller.K, dtype=float)
        Ac, Bc, Cc = np.zeros((0, 0)), np.zeros((0, Dc.shape[1])), np.zeros((Dc.shape[0], 0))
    k = order - Ac.shape[0]
    Ac2 = np.block([[Ac, np.zeros((Ac.shape[0], k))], [np.zeros((k, Ac.shape[0])), np.diag(np.full(k, float(pole)))]])
    Bc2 = np.vstack([Bc, np.ones((k, Dc.shape[1]))])
    Cc2 = np.hstack([Cc, np.zeros((Dc.shape[0], k))])
    return DynamicController(Ac=Ac2, Bc=Bc2, Cc=Cc2, Dc=Dc)


def sampled_delay_free_design(plant: Any, controller0: Any, *, p_max: float = DELAY_FREE_START_PMAX,
                              decay: float = 0.05, size_max: float = 2.0, tol: float = 0.02, n_r: int = 5,
                              maxiter: int = 200):
    """The delay-free design of :func:`delay_free_start`'s fallback (any number of inputs, any rank).

    Bisection on ``R`` in ``[0, size_max]`` (to ``tol * size_max``): at each trial Nelder-Mead, from the
    best controller so far, minimizes the worst abscissa of the *delay-free* loop over ``n_r`` points of
    ``[-R, R]`` plus a penalty on parameters beyond ``p_max``; a trial is accepted when that value is
    below ``-decay`` with every parameter within ``p_max``.  Uncertified (eigenvalues at sampled ``r``):
    a start for :func:`maximize_robust_region`, whose certificate decides.  Returns the controller of the
    largest accepted ``R`` (``controller0`` clipped to ``p_max`` when none was accepted).

    Examples
    --------
    >>> import synth
    >>> p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    >>> c = sampled_delay_free_design(p, synth.StaticGain([[-2.0]]), size_max=1.0, tol=0.1)
    >>> bool(abs(c.K).max() <= DELAY_FREE_START_PMAX), bool(c.K[0, 0] < -1.0)
    (True, True)
    """
    from ._robust_sampler import AffineSampler

    sampler = AffineSampler(plant, controller0)
    p = np.clip(np.asarray(controller0.parameters, dtype=float), -p_max, p_max)

    def f(x, R):
        over = np.maximum(np.abs(x) - p_max, 0.0).sum()
        return sampler.worst(x, R, 0.0, n_r=n_r, n_t=1) + 10.0 * over

    lo, hi, best = 0.0, float(size_max), p
    while hi - lo > tol * size_max:
        R = 0.5 * (lo + hi)
        step = 0.1 * np.maximum(np.abs(best), 0.1)
        simplex = np.vstack([best] + [best + step[i] * np.eye(best.size)[i] for i in range(best.size)])
        res = minimize(f, best, args=(R,), method="Nelder-Mead",
                       options={"maxiter": maxiter, "initial_simplex": simplex, "xatol": 1e-8, "fatol": 1e-10})
        ok = res.fun < -decay and np.abs(res.x).max() <= p_max
        if ok:
            best, lo = res.x, R
        else:
            hi = R
    return controller0.with_parameters(best)
