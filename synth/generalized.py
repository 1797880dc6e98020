"""The generalized plant of H-infinity design, and its closed loop with an output-feedback controller.

::

    x' = A x + sum_k A_k x(t - h_k) + B1 w + B2 u(t - tau_u)
    z  = C1 x + D11 w + D12 u
    y  = C2 x(t - tau_y) + D21 w

``w`` are the exogenous inputs (disturbances, references), ``z`` the
performance outputs, ``u`` the controls (delayed by ``tau_u``), ``y`` the
measurements (the state part delayed by ``tau_y``); ``D22 = 0``.  This is the
partitioned plant that HIFOO's ``P.A, P.B1, P.B2, ...`` and ``hinfstruct``'s
users write, with TDS-CONTROL-style input/output delays.

A controller is a :class:`synth.StaticGain` ``u = K y`` (``K`` is ``m x p``)
or a :class:`synth.DynamicController` ``xc' = Ac xc + Bc y, u = Cc xc + Dc
y`` (its ``n`` is the number of measurements ``p``).  The closed loop from
``w`` to ``z`` is a :class:`synth.DelaySystem` with inputs and outputs (state
``[x; xc]``)::

    x'  = A x + sum A_k x(t-h_k) + B2 Cc xc(t-tau_u) + B2 Dc C2 x(t-tau_u-tau_y) + B1 w + B2 Dc D21 w(t-tau_u)
    xc' = Ac xc + Bc C2 x(t-tau_y) + Bc D21 w
    z   = C1 x + D12 Cc xc + D12 Dc C2 x(t-tau_y) + (D11 + D12 Dc D21) w

Every closed-loop matrix is affine in the controller parameters (no products
of two of them), so the derivative systems of :func:`hinf_closed_loop_parts`
are exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ._validate import as_delay, as_matrix
from .controllers import DynamicController, StaticGain
from .errors import DimensionError, InvalidValueError
from ._systems_io import normalize_delay_terms as _normalize_delay_terms
from .systems import DelaySystem

__all__ = ["GeneralizedPlant", "ClosedLoopParts", "hinf_closed_loop", "hinf_closed_loop_parts", "closed_loop_parts",
           "controller_matrices"]


@dataclass(frozen=True, init=False)
class GeneralizedPlant:
    """Generalized plant with inputs ``(w, u)`` and outputs ``(z, y)`` (module docstring).

    Parameters
    ----------
    A : (n, n) array_like
    B1 : (n, nw) array_like
    B2 : (n, m) array_like
    C1 : (nz, n) array_like
    C2 : (p, n) array_like
    D11 : (nz, nw) array_like, optional (zero)
    D12 : (nz, m) array_like, optional (zero)
    D21 : (p, nw) array_like, optional (zero)
    terms : sequence of (A_k, h_k), optional
        Delayed state terms.
    tau_u, tau_y : float
        Input and measurement delays (>= 0).

    Examples
    --------
    >>> P = GeneralizedPlant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[1.0]], tau_u=0.1)
    >>> P.n, P.nw, P.m, P.nz, P.p
    (1, 1, 1, 1, 1)
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    delays: tuple[float, ...]
    matrices: tuple[np.ndarray, ...]
    tau_u: float
    tau_y: float

    def __init__(self, A: Any, B1: Any, B2: Any, C1: Any, C2: Any, D11: Any = None, D12: Any = None,
                 D21: Any = None, terms: Iterable = (), tau_u: float = 0.0, tau_y: float = 0.0) -> None:
        A = as_matrix("A", A, square=True, nonempty=True)
        n = A.shape[0]
        B1 = as_matrix("B1", B1, rows=n, cols=1 if np.ndim(B1) == 1 else None)
        B2 = as_matrix("B2", B2, rows=n, cols=1 if np.ndim(B2) == 1 else None)
        C1 = as_matrix("C1", C1, cols=n)
        C2 = as_matrix("C2", C2, cols=n)
        nw, m, nz, p = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
        for name, val in (("B1", nw), ("B2", m), ("C1", nz), ("C2", p)):
            if val == 0:
                raise DimensionError(f"matrix {name} must have at least one {'column' if name[0] == 'B' else 'row'}")
        D11 = as_matrix("D11", np.zeros((nz, nw)) if D11 is None else D11, rows=nz, cols=nw)
        D12 = as_matrix("D12", np.zeros((nz, m)) if D12 is None else D12, rows=nz, cols=m)
        D21 = as_matrix("D21", np.zeros((p, nw)) if D21 is None else D21, rows=p, cols=nw)
        A, taus, mats = _normalize_delay_terms(n, A, terms)
        vals = {"A": A, "B1": B1, "B2": B2, "C1": C1, "C2": C2, "D11": D11, "D12": D12, "D21": D21,
                "delays": taus, "matrices": mats, "tau_u": as_delay("tau_u", tau_u), "tau_y": as_delay("tau_y", tau_y)}
        for key, val in vals.items():
            object.__setattr__(self, key, val)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        return self.B1.shape[1]

    @property
    def m(self) -> int:
        return self.B2.shape[1]

    @property
    def nz(self) -> int:
        return self.C1.shape[0]

    @property
    def p(self) -> int:
        return self.C2.shape[0]

    @property
    def terms(self) -> tuple[tuple[np.ndarray, float], ...]:
        return tuple(zip(self.matrices, self.delays))

    def open_loop(self) -> DelaySystem:
        """The plant from ``w`` to ``z`` with ``u = 0``."""
        return DelaySystem(self.A, self.terms, B=self.B1, C=self.C1, D=self.D11)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GeneralizedPlant):
            return NotImplemented
        keys = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")
        return (self.delays == other.delays and (self.tau_u, self.tau_y) == (other.tau_u, other.tau_y)
                and all(np.array_equal(getattr(self, k), getattr(other, k)) for k in keys)
                and all(np.array_equal(a, b) for a, b in zip(self.matrices, other.matrices)))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"GeneralizedPlant(n={self.n}, nw={self.nw}, m={self.m}, nz={self.nz}, p={self.p}, "
                f"delays={self.delays}, tau_u={self.tau_u}, tau_y={self.tau_y})")


def controller_matrices(plant: GeneralizedPlant, controller) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(Ac, Bc, Cc, Dc)`` of a static (``nc = 0``) or dynamic output-feedback controller, shapes checked."""
    if isinstance(controller, StaticGain):
        Dc = controller.K
        if Dc.shape != (plant.m, plant.p):
            raise DimensionError(f"static gain K has shape {Dc.shape}; expected (m, p) = ({plant.m}, {plant.p})")
        return np.zeros((0, 0)), np.zeros((0, plant.p)), np.zeros((plant.m, 0)), Dc
    if isinstance(controller, DynamicController):
        if controller.n != plant.p or controller.m != plant.m:
            raise DimensionError(f"dynamic controller maps {controller.n} measurements to {controller.m} inputs; "
                                 f"the plant has p={plant.p} measurements and m={plant.m} inputs")
        return controller.Ac, controller.Bc, controller.Cc, controller.Dc
    raise InvalidValueError(f"controller must be a synth.StaticGain or synth.DynamicController; "
                            f"got {type(controller).__name__}")


@dataclass(frozen=True)
class ClosedLoopParts:
    """The closed loop's matrices in a fixed structure (the same delays for every controller).

    ``A0``, ``A_terms`` ``((M, delay), ...)``, ``B``, ``B_terms``, ``C``,
    ``C_terms``, ``D`` as in :class:`synth.DelaySystem` (unmerged).
    """

    A0: np.ndarray
    A_terms: tuple
    B: np.ndarray
    B_terms: tuple
    C: np.ndarray
    C_terms: tuple
    D: np.ndarray

    def system(self) -> DelaySystem:
        return DelaySystem(self.A0, self.A_terms, B=self.B, C=self.C, D=self.D,
                           B_delayed=self.B_terms, C_delayed=self.C_terms)

    def state_system(self) -> DelaySystem:
        return DelaySystem(self.A0, self.A_terms)

    def minus(self, other: "ClosedLoopParts") -> "ClosedLoopParts":
        def d(a, b):
            return tuple((x - y, h) for (x, h), (y, _) in zip(a, b))
        return ClosedLoopParts(self.A0 - other.A0, d(self.A_terms, other.A_terms), self.B - other.B,
                               d(self.B_terms, other.B_terms), self.C - other.C, d(self.C_terms, other.C_terms),
                               self.D - other.D)


def _parts(plant: GeneralizedPlant, Ac, Bc, Cc, Dc) -> ClosedLoopParts:
    n, nc = plant.n, Ac.shape[0]
    N = n + nc
    P = plant

    def blk(tl=None, tr=None, bl=None, br=None):
        M = np.zeros((N, N))
        if tl is not None:
            M[:n, :n] = tl
        if tr is not None:
            M[:n, n:] = tr
        if bl is not None:
            M[n:, :n] = bl
        if br is not None:
            M[n:, n:] = br
        return M

    A0 = blk(P.A, None, None, Ac)
    A_terms = tuple((blk(Ak), h) for Ak, h in P.terms) + (
        (blk(None, P.B2 @ Cc), P.tau_u),
        (blk(P.B2 @ Dc @ P.C2), P.tau_u + P.tau_y),
        (blk(None, None, Bc @ P.C2), P.tau_y),
    )
    B = np.vstack([P.B1, Bc @ P.D21])
    B_terms = ((np.vstack([P.B2 @ Dc @ P.D21, np.zeros((nc, P.nw))]), P.tau_u),)
    C = np.hstack([P.C1, P.D12 @ Cc])
    C_terms = ((np.hstack([P.D12 @ Dc @ P.C2, np.zeros((P.nz, nc))]), P.tau_y),)
    D = P.D11 + P.D12 @ Dc @ P.D21
    return ClosedLoopParts(A0, A_terms, B, B_terms, C, C_terms, D)


def closed_loop_parts(plant: GeneralizedPlant, controller) -> ClosedLoopParts:
    """The closed loop's matrices (no derivatives; the optimizers' fast path)."""
    return _parts(plant, *controller_matrices(plant, controller))


def hinf_closed_loop_parts(plant: GeneralizedPlant, controller) -> tuple[ClosedLoopParts, tuple[ClosedLoopParts, ...]]:
    """The closed loop's matrices and their exact derivatives w.r.t. ``controller.parameters``.

    Returns
    -------
    parts : ClosedLoopParts
    derivatives : tuple of ClosedLoopParts
        ``d(parts)/d p_j`` (the loop is affine in the parameters, see the module docstring).
    """
    if not isinstance(plant, GeneralizedPlant):
        raise InvalidValueError(f"plant must be a synth.GeneralizedPlant; got {type(plant).__name__}")
    mats = controller_matrices(plant, controller)
    parts = _parts(plant, *mats)
    q = controller.parameters
    zero = _parts(plant, *controller_matrices(plant, controller.with_parameters(np.zeros_like(q))))
    ders = []
    for j in range(q.size):
        e = np.zeros_like(q)
        e[j] = 1.0
        ders.append(_parts(plant, *controller_matrices(plant, controller.with_parameters(e))).minus(zero))
    return parts, tuple(ders)


def hinf_closed_loop(plant: GeneralizedPlant, controller) -> DelaySystem:
    """Closed loop from ``w`` to ``z`` of ``plant`` with ``controller`` (module docstring).

    Examples
    --------
    ``x' = x + w + u``, ``z = x``, ``y = x``, ``u = -3 y``: ``G(s) = 1 / (s + 2)``.

    >>> from synth import StaticGain
    >>> P = GeneralizedPlant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[1.0]])
    >>> cl = hinf_closed_loop(P, StaticGain([[-3.0]]))
    >>> cl.A0.tolist(), complex(cl.transfer(0.0)[0, 0]).real
    ([[-2.0]], 0.5)
    """
    if not isinstance(plant, GeneralizedPlant):
        raise InvalidValueError(f"plant must be a synth.GeneralizedPlant; got {type(plant).__name__}")
    return _parts(plant, *controller_matrices(plant, controller)).system()
