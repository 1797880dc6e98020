"""Controller structures of the delay runner: the :class:`synth.structure.Structure` of a problem.

The structure comes from the ``[synthesis]`` options (``family``/``structure``,
``order``, ``biproper``, ``fixed``; :func:`synth.problems.options.structure_of`).
Every entry is free unless fixed; the default starts are those of
:meth:`synth.structure.Structure.start` (for the thesis's scalar loops
``K = [-1, -1]`` of Appendix C comes from ``start_gains``).
``start_gains`` overrides the free parameters (in the order of
``controller.parameter_names``).
"""

from __future__ import annotations

from typing import Any, Mapping

from ...errors import InvalidValueError
from ...problems.options import structure_of
from ...systems import DelayedFeedbackPlant
from .loops import FAMILIES

__all__ = ["start_controller", "free_of", "structure_of", "SCALAR_START"]

#: the thesis's start (Appendix C) for the scalar structures
SCALAR_START = (-1.0, -1.0)


def free_of(problem_or_plant: Any, opts: Mapping) -> tuple[bool, ...]:
    """The free-entry mask of the options' structure on the problem's plant."""
    plant = getattr(problem_or_plant, "plant", problem_or_plant)
    return structure_of(opts).mask(plant)


def start_controller(plant: DelayedFeedbackPlant, family: str, *, order: int = 1, biproper: bool = True,
                     gains=None, fixed: Mapping | None = None):
    """The start controller of ``family`` for ``plant`` (:meth:`synth.structure.Structure.start`).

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
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise InvalidValueError(f"synthesis.order must be a positive integer; got {order!r}")
    s = structure_of({"family": family, "order": order, "biproper": biproper, "fixed": fixed or {}})
    return s.start(plant, gains)
