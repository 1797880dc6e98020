"""Stabilization of chapter-3 delay loops: one call, one registry of back-ends.

``stabilize(plant, controller0, method=...)`` tunes the free parameters of
``controller0`` so that the closed loop ``delay_closed_loop(plant, controller)``
has a spectral abscissa below ``target`` (stabilize mode, like the thesis's
Algorithm 3.1) or as small as possible (``target="minimize"``), and certifies
the result.  The back-ends are the entries of :data:`METHODS`
(:mod:`.registry`); :data:`DEFAULT_METHOD` names the default once.
:func:`lmi_max_delay` (:mod:`.lmi_krasovskii`) is the delay-dependent LMI
baseline, a method of its own kind (it certifies a delay, not a spectrum).
"""

from __future__ import annotations

from .base import MINIMIZE as MINIMIZE
from .base import History as History
from .base import StabilizationResult as StabilizationResult
from .base import Status as Status
from .bfgs import BFGSOptions as BFGSOptions
from .casadi_sa import CasadiOptions as CasadiOptions
from .cpp import CPPOptions as CPPOptions
from .hybrid import HybridOptions as HybridOptions
from .nelder_mead import NelderMeadOptions as NelderMeadOptions
from .registry import DEFAULT_METHOD as DEFAULT_METHOD
from .registry import METHODS as METHODS
from .registry import PENDING as PENDING
from .registry import Backend as Backend
from .registry import optimize as optimize
from .registry import stabilize as stabilize

__all__ = [
    "MINIMIZE", "History", "StabilizationResult", "Status", "BFGSOptions", "CPPOptions", "CasadiOptions",
    "NelderMeadOptions", "HybridOptions", "Backend", "stabilize", "optimize", "METHODS", "PENDING", "DEFAULT_METHOD",
    "lmi_max_delay",
    "LMIDelayResult",
]


def __getattr__(name: str):
    if name in ("lmi_max_delay", "LMIDelayResult"):
        from . import lmi_krasovskii
        return getattr(lmi_krasovskii, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
