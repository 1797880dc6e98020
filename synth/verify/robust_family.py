"""Closed loops that are affine in an uncertain scalar ``r`` and scale with one loop delay ``t``.

The family is ::

    x' = (P0 + r Q0) x(t) + sum_k (P_k + r Q_k) x(t - t tau_k),

``r`` the uncertain parameter, ``t >= 0`` the loop delay along the problem's
delay direction (the ray ``tau_k``: the delays of the closed loop at ``t = 1``).
:func:`family_from` builds it from any plant whose ``.at(r)`` is a
:class:`~synth.systems.DelayedFeedbackPlant` (an uncertain plant with input /
sensing delays) and a controller, through :func:`synth.delay_closed_loop` --
nobody assembles the matrices by hand.  The loop delay ``t`` is the total
round-trip delay of :class:`synth.verify.loop_family.LoopFamily`: ``tau_a =
r_a t``, ``tau_s = r_s t`` with ``r_a + r_s = 1`` (input delay only when the
plant's delays are both zero).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import as_delay, as_matrix, as_scalar
from ..controllers import ArtificialDelayController, delay_closed_loop
from ..errors import DimensionError, InvalidValueError
from ..systems import DelayedFeedbackPlant, DelaySystem, UncertainPlant
from .loop_family import LoopFamily

__all__ = ["AffineDelayFamily", "UncertainDelayedPlant", "family_from", "AFFINE_RTOL"]

#: relative tolerance of the affinity check at a third ``r`` in :func:`family_from`
AFFINE_RTOL = 1e-9


def _frozen(name: str, M: Any, n: int | None = None) -> np.ndarray:
    M = as_matrix(name, M, square=True, nonempty=True) if n is None else as_matrix(name, M, rows=n, cols=n)
    M = np.array(M, dtype=float)
    M.setflags(write=False)
    return M


@dataclass(frozen=True, init=False)
class AffineDelayFamily:
    """``x' = (P0 + r Q0) x + sum_k (P_k + r Q_k) x(t - t tau_k)`` (module docstring).

    Parameters
    ----------
    P0, Q0 : (N, N) array_like
        Undelayed part and its direction of uncertainty.
    terms : sequence of (P_k, Q_k, tau_k)
        Delayed parts, their directions and the ray ``tau_k > 0`` (the delay at ``t = 1``).

    Raises
    ------
    DimensionError
        Matrices of different sizes.
    InvalidValueError
        NaN/inf entries, a ray delay that is not positive and finite.

    Examples
    --------
    ``x' = x - (3 + 3 r) x(t - t)`` (the plant ``1/(s - 1)``, gain ``3 (1 + r)``):

    >>> fam = AffineDelayFamily([[1.0]], [[0.0]], [([[-3.0]], [[-3.0]], 1.0)])
    >>> s = fam.at(0.5, 0.2)
    >>> s.delays, s.matrices[0].tolist()
    ((0.2,), [[-4.5]])
    """

    P0: np.ndarray
    Q0: np.ndarray
    P: tuple[np.ndarray, ...]
    Q: tuple[np.ndarray, ...]
    taus: tuple[float, ...]

    def __init__(self, P0: Any, Q0: Any, terms: Any = ()) -> None:
        P0 = _frozen("P0", P0)
        n = P0.shape[0]
        Q0 = _frozen("Q0", Q0, n)
        P, Q, taus = [], [], []
        try:
            terms = list(terms)
        except TypeError:
            raise DimensionError("terms must be a sequence of (P_k, Q_k, tau_k) triples") from None
        for k, term in enumerate(terms, start=1):
            try:
                Pk, Qk, tk = term
            except (TypeError, ValueError):
                raise DimensionError(f"term {k} must be a triple (P{k}, Q{k}, tau{k})") from None
            tk = as_scalar(f"tau{k}", tk, positive=True)
            P.append(_frozen(f"P{k}", Pk, n))
            Q.append(_frozen(f"Q{k}", Qk, n))
            taus.append(tk)
        object.__setattr__(self, "P0", P0)
        object.__setattr__(self, "Q0", Q0)
        object.__setattr__(self, "P", tuple(P))
        object.__setattr__(self, "Q", tuple(Q))
        object.__setattr__(self, "taus", tuple(taus))

    @property
    def n(self) -> int:
        """State dimension of the closed loop."""
        return self.P0.shape[0]

    def at(self, r: float, t: float) -> DelaySystem:
        """The closed loop at uncertainty ``r`` and loop delay ``t >= 0``."""
        r = as_scalar("r", r)
        t = as_delay("t", t)
        return DelaySystem(self.P0 + r * self.Q0,
                           [(Pk + r * Qk, t * tk) for Pk, Qk, tk in zip(self.P, self.Q, self.taus)])

    def ray(self, r: float) -> DelaySystem:
        """The loop at ``r`` and ``t = 1``: its delays are the ray of :func:`synth.stability_windows`."""
        return self.at(r, 1.0)

    def norms(self, r_lo: float, r_hi: float, decay: float = 0.0, t_max: float = 0.0) -> dict:
        """Bounds over ``r in [r_lo, r_hi]`` used by the certificate (2-norms; convex in ``r``).

        ``N0 = max_r ||P0 + r Q0||``, ``Nk[k] = max_r ||P_k + r Q_k||`` (attained at an end of the
        interval, a norm of an affine function being convex), ``q0 = ||Q0||``, ``qk[k] = ||Q_k||``,
        and ``W = N0 + sum_k Nk[k] e^{decay t_max tau_k}``: every root with ``Re >= -decay`` has
        modulus at most ``W + decay`` (``|s| <= ||A0|| + sum ||A_k|| |e^{-s tau}|``).
        """
        def nmax(P, Q):
            return max(float(np.linalg.norm(P + r_lo * Q, 2)), float(np.linalg.norm(P + r_hi * Q, 2)))

        N0 = nmax(self.P0, self.Q0)
        Nk = np.array([nmax(P, Q) for P, Q in zip(self.P, self.Q)])
        taus = np.array(self.taus)
        W = N0 + float(np.sum(Nk * np.exp(decay * t_max * taus)))
        return {"N0": N0, "Nk": Nk, "q0": float(np.linalg.norm(self.Q0, 2)),
                "qk": np.array([float(np.linalg.norm(Q, 2)) for Q in self.Q]),
                "pk": np.array([float(np.linalg.norm(P, 2)) for P in self.P]), "W": W}


@dataclass(frozen=True)
class UncertainDelayedPlant:
    """``x' = (A + r dA) x + (B + r dB) u(t - tau_a)``, measured as ``x(t - tau_s)``.

    A small adapter: an :class:`~synth.systems.UncertainPlant` with delays,
    whose :meth:`at` is a :class:`~synth.systems.DelayedFeedbackPlant` (the
    interface :func:`family_from` needs).

    Examples
    --------
    >>> p = UncertainDelayedPlant(UncertainPlant([[1.0]], [[1.0]], dB=[[1.0]]), tau_a=0.1)
    >>> p.at(0.5).B.tolist(), p.at(0.5).tau_a
    ([[1.5]], 0.1)
    """

    uncertain: UncertainPlant
    tau_a: float = 0.0
    tau_s: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.uncertain, UncertainPlant):
            raise InvalidValueError(f"uncertain must be a synth.UncertainPlant; got {type(self.uncertain).__name__}")
        object.__setattr__(self, "tau_a", as_delay("tau_a", self.tau_a))
        object.__setattr__(self, "tau_s", as_delay("tau_s", self.tau_s))

    @property
    def n(self) -> int:
        return self.uncertain.n

    @property
    def m(self) -> int:
        return self.uncertain.m

    def at(self, r: float) -> DelayedFeedbackPlant:
        """The delayed plant at uncertainty ``r``."""
        A, B = self.uncertain.at(as_scalar("r", r))
        return DelayedFeedbackPlant(A, B, self.tau_a, self.tau_s)


def _loop(plant: Any, controller: Any, r: float, t: float) -> DelaySystem:
    p = plant.at(r)
    if not isinstance(p, DelayedFeedbackPlant):
        raise InvalidValueError(f"plant.at(r) must be a synth.DelayedFeedbackPlant; got {type(p).__name__}")
    return LoopFamily.of(p).system(controller, t)


def family_from(plant: Any, controller: Any) -> AffineDelayFamily:
    """The closed loop of ``plant`` and ``controller`` as an :class:`AffineDelayFamily`.

    Closes the loop with :func:`synth.delay_closed_loop` at ``r = 0`` and
    ``r = 1`` along the loop delay ``t = 1`` (module docstring), takes ``P =
    M(0)``, ``Q = M(1) - M(0)``, and checks affinity at ``r = -0.7`` and the
    delay scaling at ``t = 2``.

    Parameters
    ----------
    plant : object with ``.at(r) -> DelayedFeedbackPlant``
        E.g. :class:`UncertainDelayedPlant` or an uncertain delayed plant of :func:`synth.delayed_plant`.
    controller : StaticGain or DynamicController (or an ArtificialDelayController with ``tau_c = 0``)

    Raises
    ------
    InvalidValueError
        ``plant`` has no ``.at``; the loop is not affine in ``r`` or its
        delays do not scale with ``t`` (an artificial delay ``tau_c > 0`` is
        held, not scaled: not supported).

    Examples
    --------
    >>> from synth import StaticGain
    >>> p = UncertainDelayedPlant(UncertainPlant([[1.0]], [[1.0]], dB=[[1.0]]), tau_a=0.3)
    >>> fam = family_from(p, StaticGain([[-3.0]]))
    >>> fam.P[0].tolist(), fam.Q[0].tolist(), fam.taus
    ([[-3.0]], [[-3.0]], (1.0,))
    """
    if not callable(getattr(plant, "at", None)):
        raise InvalidValueError(f"plant must have a method .at(r) returning a DelayedFeedbackPlant; "
                                f"got {type(plant).__name__}")
    if isinstance(controller, ArtificialDelayController) and controller.tau_c > 0:
        raise InvalidValueError("controller.tau_c must be 0: a held artificial delay does not scale with the "
                                "loop delay (not supported by the robust region)")
    s0, s1 = _loop(plant, controller, 0.0, 1.0), _loop(plant, controller, 1.0, 1.0)
    if s0.delays != s1.delays:
        raise InvalidValueError("the closed loop's delays depend on r: not an affine family")
    fam = AffineDelayFamily(s0.A0, s1.A0 - s0.A0,
                            [(M0, M1 - M0, t) for M0, M1, t in zip(s0.matrices, s1.matrices, s0.delays)])
    for r, t in ((-0.7, 1.0), (0.3, 2.0)):
        ref, got = _loop(plant, controller, r, t), fam.at(r, t)
        scale = 1.0 + float(np.abs(ref.A0).max()) + sum(float(np.abs(M).max()) for M in ref.matrices)
        same = (len(ref.delays) == len(got.delays)
                and np.allclose(ref.delays, got.delays, rtol=1e-12, atol=0.0)
                and np.abs(ref.A0 - got.A0).max() <= AFFINE_RTOL * scale
                and all(np.abs(a - b).max() <= AFFINE_RTOL * scale for a, b in zip(ref.matrices, got.matrices)))
        if not same:
            raise InvalidValueError(f"the closed loop is not affine in r with delays proportional to t "
                                    f"(check at r = {r:g}, t = {t:g} failed)")
    return fam
