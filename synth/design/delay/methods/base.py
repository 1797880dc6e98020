"""Shared pieces of the chapter-3 stabilization back-ends.

* :class:`Status` -- how a run ended (enum members carry a message and a fix);
* :class:`History` / :class:`StabilizationResult` -- the one frozen result type;
* :class:`Parameterization` -- which controller parameters are free;
* :func:`abscissa_and_gradient` -- the spectral abscissa
  ``alpha(p) = max Re{lam : det Delta(lam; p) = 0}`` and, where one root (or one
  conjugate pair) is active, its gradient from the root sensitivity
  ``d lam / d p_j = -w^H (dDelta/dp_j) v / (w^H Delta'(lam) v)``;
* :func:`verify` -- a fresh :func:`synth.rightmost_roots` on the final closed loop.

Nothing here trusts an optimizer's own number: every reported abscissa is
recomputed by :func:`verify` on the controller object that is returned.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ....controllers import (
    ArtificialDelayController,
    DynamicController,
    StaticGain,
    delay_closed_loop,
    delay_closed_loop_jacobian,
)
from ....errors import DimensionError, InvalidValueError
from ....spectrum import rightmost_roots
from ....systems import DelayedFeedbackPlant, DelaySystem

__all__ = [
    "MINIMIZE",
    "Status",
    "History",
    "StabilizationResult",
    "Parameterization",
    "AbscissaEval",
    "abscissa_and_gradient",
    "root_sensitivities",
    "verify",
    "check_inputs",
    "INNER_DEGREE",
    "MethodOutput",
    "Recorder",
    "finish",
    "is_minimize",
]

#: Pass ``target=MINIMIZE`` to minimize the spectral abscissa instead of stopping at a target.
MINIMIZE = "minimize"


class Status(enum.Enum):
    """How a stabilization run ended; ``.value`` is a human message with the fix."""

    target_reached = "verified spectral abscissa is below the target"
    converged = "minimization converged (stationary point or no further verified decrease)"
    max_iterations = "iteration limit reached before the target; try increasing maxiter or another method"
    stalled = "no verified decrease possible from the last iterate (step region collapsed); try another start"
    target_not_reached = "finished without reaching the target abscissa; the target may be infeasible for this structure"
    numerical_failure = "root computation or solver failed; try another start or method"
    verification_failed = "the independent root computation did not converge on the final controller"

    @property
    def message(self) -> str:
        return self.value


@dataclass(frozen=True)
class History:
    """Per-iteration convergence record.

    Attributes
    ----------
    abscissa : ndarray, shape (k,)
        Spectral abscissa of each accepted iterate (row 0 = the start), from
        the optimizer's inner root computation (fixed degree, uncertified);
        only the final value is re-verified (``StabilizationResult.abscissa``).
    rightmost : ndarray, shape (k, 3)
        Real parts of the first three roots listed by
        :func:`synth.rightmost_roots` (a conjugate pair fills two entries, as
        in the thesis's Figs. 3.7, 3.12, 3.15), NaN-padded.
    parameters : ndarray, shape (k, n_p)
        Full controller parameter vector at each iteration.
    """

    abscissa: np.ndarray
    rightmost: np.ndarray
    parameters: np.ndarray

    def __len__(self) -> int:
        return int(self.abscissa.size)

    def __iter__(self):
        """Rows of :attr:`rightmost` without NaN padding (one per iteration)."""
        for row in self.rightmost:
            yield row[np.isfinite(row)]

    @classmethod
    def from_lists(cls, absc: list, right: list, params: list) -> "History":
        n_p = len(params[0]) if params else 0
        return cls(
            np.asarray(absc, dtype=float).reshape(-1),
            np.asarray(right, dtype=float).reshape(-1, 3),
            np.asarray(params, dtype=float).reshape(-1, n_p),
        )


@dataclass(frozen=True)
class StabilizationResult:
    """Result of :func:`synth.design.delay.methods.stabilize`.

    Attributes
    ----------
    success : bool
        Stabilize mode (``target`` a float): verified abscissa ``< target``.
        Minimize mode: the run ended normally (``converged``) with a verified,
        finite abscissa -- check :attr:`stable` for ``abscissa < 0``.
    status : Status
    method : str
    controller : controller
        Same type as the start controller, with the optimized parameters.
    abscissa : float
        Verified by a fresh :func:`synth.rightmost_roots` on the final closed loop.
    roots : ndarray of complex
        The verified rightmost roots.
    iterations : int
    history : History
    seconds : float
    message : str
    target : float or str
    plant : DelayedFeedbackPlant
    controller0 : controller
    certified : bool
        The verifying root computation certified (argument principle) that
        no root right of its region was missed.
    """

    success: bool
    status: Status
    method: str
    controller: Any
    abscissa: float
    roots: np.ndarray
    iterations: int
    history: History
    seconds: float
    message: str
    target: Any
    plant: DelayedFeedbackPlant
    controller0: Any
    certified: bool = False

    @property
    def stable(self) -> bool:
        """Verified spectral abscissa is negative."""
        return bool(self.abscissa < 0.0)

    @property
    def parameters(self) -> np.ndarray:
        return self.controller.parameters


#: Collocation degree of the optimizers' inner (uncertified) root computations.
INNER_DEGREE = 24

_CONTROLLERS = (StaticGain, DynamicController, ArtificialDelayController)


def check_inputs(plant: Any, controller0: Any, target: Any) -> None:
    """Raise at once on wrong plant, controller or target."""
    if not isinstance(plant, DelayedFeedbackPlant):
        raise InvalidValueError(f"plant must be a synth.DelayedFeedbackPlant, got {type(plant).__name__}")
    if not isinstance(controller0, _CONTROLLERS):
        raise InvalidValueError(
            "controller0 must be a StaticGain, DynamicController or ArtificialDelayController, "
            f"got {type(controller0).__name__}"
        )
    delay_closed_loop(plant, controller0)  # raises DimensionError on mismatched sizes
    if isinstance(target, str):
        if target != MINIMIZE:
            raise InvalidValueError(f"target must be a float or 'minimize', got {target!r}")
    else:
        try:
            t = float(target)
        except (TypeError, ValueError):
            raise InvalidValueError(f"target must be a float or 'minimize', got {target!r}") from None
        if not np.isfinite(t):
            raise InvalidValueError(f"target must be finite, got {target!r}")


@dataclass(frozen=True)
class Parameterization:
    """Free parameters ``q = p[mask]`` of a controller; the others stay at ``p0``.

    Parameters
    ----------
    controller0 : controller
    free : None, sequence of bool, or sequence of str
        ``None``: every parameter for :class:`StaticGain` and
        :class:`ArtificialDelayController`; ``Ac`` and ``Bc`` for a
        :class:`DynamicController` (the thesis's eq. 3.6 structure ``u = xc``
        keeps ``Cc``, ``Dc`` fixed).  A boolean mask of length
        ``len(controller0.parameters)``, a list of parameter names, or a
        list of integer indices into ``controller0.parameters``.
    max_gain : float, optional
        Box ``|q_j| <= max_gain`` on the free parameters (None: unbounded).
        Some structures improve without bound as gains grow (e.g. ``tau_c = 0``);
        the box keeps the design and the root computations finite.

    Examples
    --------
    >>> from synth import DynamicController
    >>> c = DynamicController(Ac=[[-1.0]], Bc=[[-1.0]], Cc=[[1.0]], Dc=[[0.0]])
    >>> Parameterization.build(c, None).names
    ('Ac[0,0]', 'Bc[0,0]')
    """

    controller0: Any
    mask: np.ndarray
    max_gain: float = np.inf

    @classmethod
    def build(cls, controller0: Any, free: Any, max_gain: Any = None) -> "Parameterization":
        names = controller0.parameter_names
        n = len(names)
        if free is None:
            if isinstance(controller0, DynamicController):
                mask = np.array([nm.startswith(("Ac[", "Bc[")) for nm in names])
            else:
                mask = np.ones(n, dtype=bool)
        else:
            free = list(free)
            if free and all(isinstance(f, str) for f in free):
                unknown = [f for f in free if f not in names]
                if unknown:
                    raise InvalidValueError(f"free names {unknown} are not parameters; expected some of {list(names)}")
                mask = np.array([nm in free for nm in names])
            elif free and all(isinstance(f, (int, np.integer)) and not isinstance(f, (bool, np.bool_)) for f in free):
                bad = [f for f in free if not 0 <= int(f) < n]
                if bad:
                    raise DimensionError(f"free indices {bad} out of range; expected 0..{n - 1} for {list(names)}")
                mask = np.zeros(n, dtype=bool)
                mask[[int(f) for f in free]] = True
            else:
                if len(free) != n or not all(isinstance(f, (bool, np.bool_)) for f in free):
                    raise DimensionError(
                        f"free must be None, {n} booleans or a list of parameter names {list(names)}; got {free!r}"
                    )
                mask = np.array(free, dtype=bool)
        if not mask.any():
            raise InvalidValueError("free selects no parameter; at least one parameter must be free")
        mask.setflags(write=False)
        if max_gain is None:
            bound = np.inf
        else:
            try:
                bound = float(max_gain)
            except (TypeError, ValueError):
                raise InvalidValueError(f"max_gain must be a positive float or None, got {max_gain!r}") from None
            if not bound > 0:
                raise InvalidValueError(f"max_gain must be a positive float or None, got {max_gain!r}")
            if np.any(np.abs(controller0.parameters[mask]) > bound):
                raise InvalidValueError(f"controller0 has a free parameter beyond max_gain={bound:g}")
        return cls(controller0, mask, bound)

    def inside(self, q: np.ndarray) -> bool:
        """``|q_j| <= max_gain`` for every free parameter."""
        return bool(np.all(np.abs(q) <= self.max_gain))

    def clip_step(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Largest ``t dq`` (``0 <= t <= 1``) with ``q + t dq`` inside the box."""
        if not np.isfinite(self.max_gain):
            return dq
        t = 1.0
        for qj, dj in zip(q, dq):
            if dj > 0:
                t = min(t, (self.max_gain - qj) / dj)
            elif dj < 0:
                t = min(t, (-self.max_gain - qj) / dj)
        return max(t, 0.0) * dq

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(nm for nm, f in zip(self.controller0.parameter_names, self.mask) if f)

    @property
    def q0(self) -> np.ndarray:
        return self.controller0.parameters[self.mask].copy()

    def full(self, q: np.ndarray) -> np.ndarray:
        p = self.controller0.parameters.copy()
        p[self.mask] = q
        return p

    def controller(self, q: np.ndarray) -> Any:
        return self.controller0.with_parameters(self.full(q))


@dataclass(frozen=True)
class AbscissaEval:
    """Spectral abscissa at one parameter point, with roots and a gradient.

    ``gradient`` is ``d alpha / d q`` of the rightmost root (imag >= 0 member of
    a pair); ``active`` counts the roots within ``active_tol`` of the abscissa
    (conjugates counted once); ``smooth`` is ``active == 1``.
    """

    abscissa: float
    roots: np.ndarray
    gradient: np.ndarray
    active: int
    smooth: bool
    ok: bool


def root_sensitivities(system: DelaySystem, lam: complex, derivs: Sequence[DelaySystem]) -> np.ndarray:
    """``d lam / d p_j = -w^H (dDelta/dp_j) v / (w^H Delta'(lam) v)`` for a simple root.

    ``dDelta/dp_j(lam) = derivs[j].char_matrix(lam) - lam I``.  Uses
    :func:`synth.spectrum.root_sensitivity` when that function exists and
    returns finite numbers; near a multiple root (which it flags with NaN) the
    formula is evaluated here (large but finite: BFGS needs a direction there).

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
    try:  # prefer the colleague's implementation once present
        from ....spectrum import root_sensitivity  # type: ignore[attr-defined]
    except ImportError:
        root_sensitivity = None
    if root_sensitivity is not None:
        try:
            out = np.asarray(root_sensitivity(system, lam, derivs), dtype=complex)
            if np.all(np.isfinite(out)):
                return out
        except Exception:  # fall back to the formula below (e.g. near-multiple root flagged NaN)
            pass
    D = system.char_matrix(lam)
    U, s, Vh = np.linalg.svd(D)
    v = Vh[-1].conj()
    w = U[:, -1]
    den = w.conj() @ system.char_matrix_derivative(lam) @ v
    n = system.n
    out = np.empty(len(derivs), dtype=complex)
    for j, Jj in enumerate(derivs):
        dD = Jj.char_matrix(lam) - lam * np.eye(n)
        out[j] = -(w.conj() @ dD @ v) / den
    return out


def _distinct_upper(roots: np.ndarray) -> np.ndarray:
    """Roots with ``imag >= 0`` (one representative of each conjugate pair)."""
    return roots[roots.imag >= -1e-12 * np.maximum(1.0, np.abs(roots))]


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

    The optimizers' inner evaluations use a fixed collocation ``degree``
    without the argument-principle certificate (fast); the final answer is
    always re-verified by :func:`verify` at the default, certified settings.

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
    try:
        rr = rightmost_roots(system, count=count, degree=degree, certify=False)
    except (np.linalg.LinAlgError, ValueError, ArithmeticError, MemoryError):
        return AbscissaEval(np.inf, np.array([]), np.full(q.size, np.nan), 0, False, False)
    roots, good = _trusted_roots(rr, VERIFY_RESIDUAL_TOL)
    if not good:
        return AbscissaEval(np.inf, roots, np.full(q.size, np.nan), 0, False, False)
    alpha = float(roots[0].real)
    up = _distinct_upper(roots)
    active = int(np.sum(up.real >= alpha - active_tol * max(1.0, abs(alpha))))
    g = np.full(q.size, np.nan)
    if gradient:
        lam = up[0] if up.size else roots[0]
        derivs = delay_closed_loop_jacobian(plant, ctrl)
        derivs = [d for d, f in zip(derivs, par.mask) if f]
        try:
            g = root_sensitivities(system, complex(lam), derivs).real
        except ValueError:  # not a root to the sensitivity's tolerance
            g = np.full(q.size, np.nan)
    return AbscissaEval(alpha, roots, g, active, active <= 1, bool(np.all(np.isfinite(roots))))


def rightmost_three(roots: np.ndarray) -> list[float]:
    """Real parts of the first three listed roots, NaN-padded."""
    out = [float(z.real) for z in roots[:3]]
    return out + [np.nan] * (3 - len(out))


def _trusted_roots(rr: Any, residual_tol: float) -> tuple[np.ndarray, bool]:
    """Roots that Newton converged (or whose residual is tiny), and whether they can be trusted.

    Unconverged collocation estimates (far-left, high-frequency spurious
    eigenvalues) are dropped; the set is untrustworthy when none is left,
    a root is not finite, or an unconverged estimate lies right of the
    rightmost good root.
    """
    roots = np.asarray(rr.roots)
    res = np.asarray(rr.residuals, dtype=float)
    conv = np.asarray(getattr(rr, "root_converged", np.ones(roots.size, dtype=bool)), dtype=bool)
    if conv.shape != roots.shape:
        conv = np.full(roots.shape, bool(rr.converged))
    if roots.size == 0 or not np.all(np.isfinite(roots)):
        return roots, False
    good = conv | (res <= residual_tol)
    if not good.any():
        return roots[:0], False
    top = roots[good].real.max()
    if np.any(roots[~good].real > top):
        return roots[good], False
    return roots[good], True


#: Relative residual below which a root that Newton did not flag as converged
#: (slow, linear convergence at a near-double root) still counts as verified.
VERIFY_RESIDUAL_TOL = 1e-10


def verify(
    plant: DelayedFeedbackPlant, controller: Any, *, count: int = 6, residual_tol: float = VERIFY_RESIDUAL_TOL
) -> tuple[float, np.ndarray, bool]:
    """Fresh :func:`synth.rightmost_roots` on ``delay_closed_loop(plant, controller)``.

    Returns ``(abscissa, roots, ok, certified)``; ``ok`` needs finite roots and
    either Newton convergence or every relative residual ``<= residual_tol``;
    ``certified`` is the argument-principle certificate of the root count.
    """
    try:
        rr = rightmost_roots(delay_closed_loop(plant, controller), count=count)
    except (np.linalg.LinAlgError, ValueError, ArithmeticError, MemoryError):
        return float("nan"), np.array([], dtype=complex), False, False
    roots, ok = _trusted_roots(rr, residual_tol)
    return (float(roots[0].real) if ok else float("nan")), roots, ok, bool(rr.certified and ok)


def finish(
    *,
    method: str,
    plant: DelayedFeedbackPlant,
    controller0: Any,
    controller: Any,
    target: Any,
    status: Status,
    iterations: int,
    history: History,
    seconds: float,
    detail: str = "",
) -> StabilizationResult:
    """Verify the final controller and assemble the result (success from the verified number)."""
    alpha, roots, ok, certified = verify(plant, controller)
    if not ok:
        status = Status.verification_failed
        success = False
    elif target == MINIMIZE:
        success = status in (Status.converged, Status.stalled) and bool(np.isfinite(alpha))
    else:
        success = bool(alpha < float(target))
        if success:
            status = Status.target_reached
        elif status in (Status.target_reached, Status.converged, Status.stalled):
            status = Status.target_not_reached
    msg = f"{status.message}; verified abscissa {alpha:.6g}"
    if detail:
        msg += f" ({detail})"
    return StabilizationResult(
        success=bool(success), status=status, method=method, controller=controller, abscissa=float(alpha),
        roots=roots, iterations=int(iterations), history=history, seconds=float(seconds), message=msg,
        target=target, plant=plant, controller0=controller0, certified=certified,
    )


@dataclass(frozen=True)
class MethodOutput:
    """What a back-end hands to :func:`finish`: last iterate, status, record."""

    q: np.ndarray
    status: Status
    iterations: int
    history: History
    detail: str = ""


class Recorder:
    """Accumulates the per-iteration :class:`History`."""

    def __init__(self, par: Parameterization) -> None:
        self.par = par
        self.absc: list[float] = []
        self.right: list[list[float]] = []
        self.params: list[np.ndarray] = []

    def add(self, q: np.ndarray, ev: AbscissaEval) -> None:
        self.absc.append(ev.abscissa)
        self.right.append(rightmost_three(ev.roots))
        self.params.append(self.par.full(q))

    def history(self) -> History:
        return History.from_lists(self.absc, self.right, self.params)


def is_minimize(target: Any) -> bool:
    return isinstance(target, str) and target == MINIMIZE
