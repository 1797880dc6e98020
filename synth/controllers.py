"""Controllers and the closed-loop builders.

Controllers
-----------
* :class:`StaticGain` -- ``u = K y`` with ``y = C x(t - tau_s)`` (state feedback: ``C = I``).
* :class:`DynamicController` -- ``z' = Ac z + Bc y, u = Cc z + Dc y`` of any order.
* :class:`ArtificialDelayController` -- thesis eq. (3.11):
  ``xc' = Ac xc(t - tau_c) + Bc x(t - tau_s), u = Cc xc(t - tau_a)``.

Closed loops
------------
* :func:`uncertain_closed_loop` -- ``(M0, M1)`` with ``x_cl' = (M0 + r M1) x_cl``
  (thesis eqs. 2.26, 2.30 and the Example 2.3 loop).
* :func:`delay_closed_loop` -- a :class:`~synth.systems.DelaySystem`
  (thesis eqs. 3.4, 3.8, 3.10, 3.13, 3.24, 3.31).
* :func:`delay_closed_loop_jacobian` -- the closed loop is affine in the
  controller parameters; this returns the derivative system for each one.

Nobody assembles a closed-loop matrix by hand.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Union

import numpy as np

from ._validate import as_delay, as_matrix, as_vector
from .errors import DimensionError
from .systems import DelayedFeedbackPlant, DelaySystem, UncertainPlant

__all__ = [
    "StaticGain",
    "DynamicController",
    "ArtificialDelayController",
    "Controller",
    "uncertain_closed_loop",
    "delay_closed_loop",
    "delay_closed_loop_jacobian",
]


@dataclass(frozen=True)
class StaticGain:
    """Static feedback ``u = K y`` (``K`` is m x p; state feedback ``u = K x`` when ``C = I``).

    Examples
    --------
    >>> StaticGain([[1.0, 2.0]]).parameters.tolist()
    [1.0, 2.0]
    """

    K: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", as_matrix("K", self.K))

    @property
    def order(self) -> int:
        return 0

    @property
    def parameter_names(self) -> tuple[str, ...]:
        m, n = self.K.shape
        return tuple(f"K[{i},{j}]" for i in range(m) for j in range(n))

    @property
    def parameters(self) -> np.ndarray:
        """Flat parameter vector (``K`` row-major)."""
        return self.K.ravel().copy()

    def with_parameters(self, p) -> "StaticGain":
        p = as_vector("parameters", p, size=self.K.size)
        return StaticGain(p.reshape(self.K.shape))


@dataclass(frozen=True)
class DynamicController:
    """Dynamic feedback ``z' = Ac z + Bc y, u = Cc z + Dc y`` of the measurement ``y``.

    With ``C = I`` (state feedback) ``y = x`` and ``p = n``; the property
    :attr:`n` is the number of controller inputs (``p``).

    Parameters
    ----------
    Ac : (nc, nc) array_like
    Bc : (nc, p) array_like
    Cc : (m, nc) array_like
    Dc : (m, p) array_like

    Examples
    --------
    The controller (2.25) of Example 2.1:

    >>> c = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]],
    ...                       Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    >>> c.order, c.n, c.m
    (1, 2, 1)
    """

    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray

    def __post_init__(self) -> None:
        Ac = as_matrix("Ac", self.Ac, square=True)
        nc = Ac.shape[0]
        Bc = as_matrix("Bc", self.Bc, rows=nc)
        n = Bc.shape[1]
        Cc = as_matrix("Cc", self.Cc, cols=nc)
        m = Cc.shape[0]
        Dc = as_matrix("Dc", self.Dc, rows=m, cols=n)
        for key, val in (("Ac", Ac), ("Bc", Bc), ("Cc", Cc), ("Dc", Dc)):
            object.__setattr__(self, key, val)

    @property
    def order(self) -> int:
        return self.Ac.shape[0]

    @property
    def n(self) -> int:
        return self.Bc.shape[1]

    @property
    def m(self) -> int:
        return self.Cc.shape[0]

    @property
    def parameter_names(self) -> tuple[str, ...]:
        names = []
        for key in ("Ac", "Bc", "Cc", "Dc"):
            M = getattr(self, key)
            names += [f"{key}[{i},{j}]" for i in range(M.shape[0]) for j in range(M.shape[1])]
        return tuple(names)

    @property
    def parameters(self) -> np.ndarray:
        return np.concatenate([getattr(self, k).ravel() for k in ("Ac", "Bc", "Cc", "Dc")])

    def with_parameters(self, p) -> "DynamicController":
        p = as_vector("parameters", p, size=self.parameters.size)
        out, i = {}, 0
        for key in ("Ac", "Bc", "Cc", "Dc"):
            shape = getattr(self, key).shape
            size = shape[0] * shape[1]
            out[key] = p[i:i + size].reshape(shape)
            i += size
        return DynamicController(**out)


@dataclass(frozen=True)
class ArtificialDelayController:
    """The thesis's controller with an artificial delay, eq. (3.11).

    ``xc' = Ac xc(t - tau_c) + Bc x(t - tau_s)``, ``u = Cc xc(t - tau_a)``.
    The thesis's scalar case is ``Ac = [[a_c]], Bc = [[b_c]], Cc = [[1]]``.
    The design parameters are ``Ac`` and ``Bc``; ``Cc`` is fixed
    (default identity) and ``tau_c`` is part of the controller.

    Examples
    --------
    Example 3.4 as the thesis prints it (eq. 3.14 and the Appendix C.1
    convention ``K = [k1, k2] = [b_c, a_c]``) -- a loop that is *unstable*
    (a real root near +2.27 at every delay); only the swapped reading
    ``a_c = -6.9719, b_c = -13.9439`` stabilizes (see the report):

    >>> c = ArtificialDelayController.scalar(a_c=-13.9439, b_c=-6.9719, tau_c=0.3565)
    >>> c.parameters.tolist()
    [-13.9439, -6.9719]
    """

    Ac: np.ndarray
    Bc: np.ndarray
    tau_c: float = 0.0
    Cc: np.ndarray | None = None

    def __post_init__(self) -> None:
        Ac = as_matrix("Ac", self.Ac, square=True)
        nc = Ac.shape[0]
        Bc = as_matrix("Bc", self.Bc, rows=nc)
        Cc = np.eye(nc) if self.Cc is None else self.Cc
        Cc = as_matrix("Cc", Cc, cols=nc)
        object.__setattr__(self, "Ac", Ac)
        object.__setattr__(self, "Bc", Bc)
        object.__setattr__(self, "Cc", Cc)
        object.__setattr__(self, "tau_c", as_delay("tau_c", self.tau_c))

    @classmethod
    def scalar(cls, a_c: float, b_c: float, tau_c: float = 0.0) -> "ArtificialDelayController":
        """Scalar controller ``xc' = a_c xc(t - tau_c) + b_c x(t - tau_s), u = xc(t - tau_a)``."""
        return cls(Ac=[[a_c]], Bc=[[b_c]], tau_c=tau_c)

    @property
    def order(self) -> int:
        return self.Ac.shape[0]

    @property
    def parameter_names(self) -> tuple[str, ...]:
        names = []
        for key in ("Ac", "Bc"):
            M = getattr(self, key)
            names += [f"{key}[{i},{j}]" for i in range(M.shape[0]) for j in range(M.shape[1])]
        return tuple(names)

    @property
    def parameters(self) -> np.ndarray:
        """Flat parameters ``(Ac, Bc)``; for the scalar case ``[a_c, b_c]``."""
        return np.concatenate([self.Ac.ravel(), self.Bc.ravel()])

    def with_parameters(self, p) -> "ArtificialDelayController":
        p = as_vector("parameters", p, size=self.Ac.size + self.Bc.size)
        nA = self.Ac.size
        return replace(self, Ac=p[:nA].reshape(self.Ac.shape), Bc=p[nA:].reshape(self.Bc.shape))

    def with_tau_c(self, tau_c: float) -> "ArtificialDelayController":
        return replace(self, tau_c=tau_c)


Controller = Union[StaticGain, DynamicController, ArtificialDelayController]


def _check_dims(n: int, m: int, controller: Controller, p: int | None = None) -> None:
    """Check that ``controller`` maps ``p`` measurements (default ``n``: state feedback) to ``m`` inputs."""
    p = n if p is None else p
    what = "states" if p == n else "measurements"
    if isinstance(controller, StaticGain):
        if controller.K.shape != (m, p):
            raise DimensionError(f"static gain K has shape {controller.K.shape}; expected ({m}, {p}) for this plant "
                                 f"(m={m} inputs, p={p} {what})")
    elif isinstance(controller, DynamicController):
        if controller.n != p or controller.m != m:
            raise DimensionError(
                f"dynamic controller maps {controller.n} {what} to {controller.m} inputs; "
                f"the plant has {'n' if p == n else 'p'}={p}, m={m}"
            )
    elif isinstance(controller, ArtificialDelayController):
        if controller.Bc.shape[1] != p or controller.Cc.shape[0] != m:
            raise DimensionError(
                f"artificial-delay controller has Bc {controller.Bc.shape} and Cc {controller.Cc.shape}; "
                f"expected Bc with {p} columns (p {what}) and Cc with {m} rows"
            )
    else:
        raise TypeError(f"unknown controller type {type(controller).__name__}")


def uncertain_closed_loop(plant: UncertainPlant, controller: Controller) -> tuple[np.ndarray, np.ndarray]:
    """Closed loop ``x_cl' = (M0 + r M1) x_cl`` of an uncertain plant.

    Static ``u = K x``: ``M0 = A + B K``, ``M1 = dA + dB K``.
    Dynamic, state ``(x, z)``::

        M0 = [[A + B Dc, B Cc], [Bc, Ac]],   M1 = [[dA + dB Dc, dB Cc], [0, 0]]

    Examples
    --------
    Example 2.1 with the thesis's controller (2.25) reproduces eq. (2.26):

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> c = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]],
    ...                       Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    >>> M0, M1 = uncertain_closed_loop(p, c)
    >>> M0[0].round(4).tolist(), M1[0].round(4).tolist()
    ([41.8416, -52.1517, -0.8173], [-40.8416, 51.1517, 0.8173])
    """
    _check_dims(plant.n, plant.m, controller)
    A, B, dA, dB = plant.A, plant.B, plant.dA, plant.dB
    if isinstance(controller, StaticGain):
        K = controller.K
        return A + B @ K, dA + dB @ K
    if isinstance(controller, DynamicController):
        c = controller
        nc = c.order
        M0 = np.block([[A + B @ c.Dc, B @ c.Cc], [c.Bc, c.Ac]])
        M1 = np.block([[dA + dB @ c.Dc, dB @ c.Cc], [np.zeros((nc, plant.n)), np.zeros((nc, nc))]])
        return M0, M1
    raise TypeError("uncertain_closed_loop takes a StaticGain or a DynamicController")


def delay_closed_loop(plant: DelayedFeedbackPlant, controller: Controller) -> DelaySystem:
    """Closed loop of a delayed-feedback plant as a :class:`DelaySystem`.

    The plant is ``x' = A x + sum_k A_k x(t - h_k) + B u(t - tau_a)``, measured
    as ``y = C x(t - tau_s)`` (``C = I``: state feedback, the thesis's case);
    the state-delay terms ``A_k x(t - h_k)`` enter every loop unchanged.

    * static (eq. 3.4): ``x' = A x + B K C x(t - tau_a - tau_s)``;
    * dynamic (eqs. 3.8, 3.10), state ``(x, z)``::

        x' = A x + B Cc z(t - tau_a) + B Dc C x(t - tau_a - tau_s)
        z' = Ac z + Bc C x(t - tau_s)

    * artificial delay (eqs. 3.13, 3.24, 3.31), state ``(x, xc)``::

        x'  = A x + B Cc xc(t - tau_a)
        xc' = Ac xc(t - tau_c) + Bc C x(t - tau_s)

    Raises
    ------
    DimensionError
        The controller does not map ``p`` measurements to ``m`` inputs.

    Examples
    --------
    Example 3.4 (all delays 0.3565) with the printed gains gives eq. (3.14)
    literally (that reading is unstable; see :class:`ArtificialDelayController`):

    >>> p = DelayedFeedbackPlant.scalar(a=2, b=1, tau_a=0.3565, tau_s=0.3565)
    >>> c = ArtificialDelayController.scalar(a_c=-13.9439, b_c=-6.9719, tau_c=0.3565)
    >>> s = delay_closed_loop(p, c)
    >>> s.delays, s.A0.tolist(), s.matrices[0].tolist()
    ((0.3565,), [[2.0, 0.0], [0.0, 0.0]], [[0.0, 1.0], [-6.9719, -13.9439]])

    Output feedback of a double integrator measuring position, no delay:
    ``u = -y`` gives ``x' = [[0, 1], [-1, 0]] x``:

    >>> q = DelayedFeedbackPlant([[0, 1], [0, 0]], [[0], [1]], C=[[1, 0]])
    >>> delay_closed_loop(q, StaticGain([[-1.0]])).A0.tolist()
    [[0.0, 1.0], [-1.0, 0.0]]
    """
    n, m = plant.n, plant.m
    _check_dims(n, m, controller, plant.p)
    A, B, C, ta, ts = plant.A, plant.B, plant.C, plant.tau_a, plant.tau_s
    if isinstance(controller, StaticGain):
        return DelaySystem(A, [(B @ controller.K @ C, ta + ts)] + list(plant.state_delays))
    nc = controller.order
    N = n + nc

    def block(top_left=None, top_right=None, bottom_left=None, bottom_right=None) -> np.ndarray:
        M = np.zeros((N, N))
        for (r, c), X in (((slice(0, n), slice(0, n)), top_left), ((slice(0, n), slice(n, N)), top_right),
                          ((slice(n, N), slice(0, n)), bottom_left), ((slice(n, N), slice(n, N)), bottom_right)):
            if X is not None:
                M[r, c] = X
        return M

    state = [(block(top_left=Ak), h) for Ak, h in plant.state_delays]
    if isinstance(controller, DynamicController):
        c = controller
        A0 = block(top_left=A, bottom_right=c.Ac)
        return DelaySystem(A0, [(block(top_right=B @ c.Cc), ta), (block(top_left=B @ c.Dc @ C), ta + ts),
                                (block(bottom_left=c.Bc @ C), ts)] + state)
    if isinstance(controller, ArtificialDelayController):
        c = controller
        A0 = block(top_left=A)
        return DelaySystem(A0, [(block(top_right=B @ c.Cc), ta), (block(bottom_right=c.Ac), c.tau_c),
                                (block(bottom_left=c.Bc @ C), ts)] + state)
    raise TypeError(f"unknown controller type {type(controller).__name__}")


def delay_closed_loop_jacobian(plant: DelayedFeedbackPlant, controller: Controller) -> tuple[DelaySystem, ...]:
    """Derivative of the closed loop with respect to each controller parameter.

    The closed loop is affine in ``controller.parameters``; the ``j``-th
    returned system holds ``d A0 / d p_j`` and ``d A_k / d p_j`` on the same
    delays, so that ``d Delta(lam) / d p_j = D_j.char_matrix(lam) - lam I``.

    Examples
    --------
    >>> p = DelayedFeedbackPlant.scalar(a=2, b=1, tau_a=0.3, tau_s=0.3)
    >>> J = delay_closed_loop_jacobian(p, StaticGain([[-2.0]]))
    >>> J[0].matrices[0].tolist()
    [[1.0]]
    """
    # the plant's own terms (A and every state-delay matrix) are zeroed: the derivative systems keep the
    # loop's delays (same tuple as delay_closed_loop(plant, controller)) and hold only what p_j moves
    zero_plant = replace(plant, A=np.zeros_like(plant.A),
                         state_delays=tuple((np.zeros_like(Ak), h) for Ak, h in plant.state_delays))
    p0 = controller.parameters
    # constant part (e.g. B Cc of the artificial-delay loop, where Cc is fixed)
    base = delay_closed_loop(zero_plant, controller.with_parameters(np.zeros(p0.size)))
    out = []
    for j in range(p0.size):
        e = np.zeros(p0.size)
        e[j] = 1.0
        s = delay_closed_loop(zero_plant, controller.with_parameters(e))
        out.append(DelaySystem(s.A0 - base.A0, [(M - M0, t) for M, M0, t in zip(s.matrices, base.matrices, s.delays)]))
    return tuple(out)
