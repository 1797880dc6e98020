"""Objectives: one registry, one module per objective (``base.py`` holds the interface).

Every objective run returns an :class:`Outcome` -- ``met``, ``not met`` or
``marginal`` with the reason -- derived from the certificates of its designs
and the objective's criterion (:mod:`.base`).  The searches live in
:mod:`synth.design`; the certificates in :mod:`synth.verify`.
"""

from .base import MARGINAL as MARGINAL
from .base import MARGINAL_TOL as MARGINAL_TOL
from .base import MET as MET
from .base import NOT_MET as NOT_MET
from .base import Objective as Objective
from .base import ObjectiveRun as ObjectiveRun
from .base import Outcome as Outcome
from .registry import OBJECTIVES as OBJECTIVES
from .registry import get as get

__all__ = ["MET", "NOT_MET", "MARGINAL", "MARGINAL_TOL", "Objective", "ObjectiveRun", "Outcome", "OBJECTIVES", "get"]
