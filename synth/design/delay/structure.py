"""Controller structures of the chapter-3 runner: start controllers for any plant size.

The thesis's scalar loops start from ``K = [-1, -1]`` (Appendix C):
``a_c, b_c`` with ``Cc = 1, Dc = 0``.  For a plant with ``n`` states and ``m``
inputs the default starts are ``u = -B^T x`` (static), ``Ac = -I_q``,
``Bc = -[B^T; 0]``, ``Cc = [I_m, 0]``, ``Dc = 0`` (dynamic of order ``q``;
``Dc`` free when ``biproper``), ``Ac = -I_m``, ``Bc = -B^T`` (artificial
delay).  ``start_gains`` overrides the free parameters (in the order of
``controller.parameter_names``).
"""

from __future__ import annotations

import numpy as np

from ...controllers import ArtificialDelayController, DynamicController, StaticGain
from ...errors import InvalidValueError
from ...systems import DelayedFeedbackPlant
from .loops import FAMILIES
from .methods.base import Parameterization

__all__ = ["start_controller", "free_mask", "SCALAR_START"]

#: the thesis's start (Appendix C) for the scalar structures
SCALAR_START = (-1.0, -1.0)


def _default(plant: DelayedFeedbackPlant, family: str, order: int):
    n, m = plant.n, plant.m
    Bt = plant.B.T
    if family == "static":
        return StaticGain(-Bt)
    if family == "dynamic":
        q = order
        Bc = np.zeros((q, n))
        Bc[:min(q, m)] = -Bt[:min(q, m)]
        return DynamicController(-np.eye(q), Bc, np.eye(m, q), np.zeros((m, n)))
    return ArtificialDelayController(Ac=-np.eye(m), Bc=-Bt)


def free_mask(controller, biproper: bool) -> tuple[bool, ...] | None:
    """Free parameters: the default (:class:`~.methods.base.Parameterization`), plus ``Dc`` when biproper."""
    if not (biproper and isinstance(controller, DynamicController)):
        return None
    return tuple(nm.startswith(("Ac[", "Bc[", "Dc[")) for nm in controller.parameter_names)


def start_controller(plant: DelayedFeedbackPlant, family: str, *, order: int = 1, biproper: bool = False,
                     gains=None):
    """The start controller of ``family`` for ``plant`` (see the module docstring).

    Examples
    --------
    >>> p = DelayedFeedbackPlant([[0, 1, 0], [0, 0, 1], [1, 0, 0]], [[0, 0], [1, 0], [0, 1]])
    >>> start_controller(p, "dynamic", order=2).parameters.size  # Ac 2x2, Bc 2x3, Cc 2x2, Dc 2x3
    20
    >>> start_controller(DelayedFeedbackPlant.scalar(2.0, 1.0), "artificial-delay", gains=[-1, -2]).parameters.tolist()
    [-1.0, -2.0]
    """
    if family not in FAMILIES:
        raise InvalidValueError(f"synthesis.family must be one of {FAMILIES}; got {family!r}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise InvalidValueError(f"synthesis.order must be a positive integer; got {order!r}")
    c = _default(plant, family, int(order))
    if gains is None:
        return c
    par = Parameterization.build(c, free_mask(c, biproper))
    g = np.asarray(gains, dtype=float).ravel()
    if g.size != par.q0.size:
        raise InvalidValueError(f"synthesis.start_gains must have {par.q0.size} entries for family {family!r} "
                                f"(free parameters {list(par.names)}); got {list(gains)!r}")
    return par.controller(g)
