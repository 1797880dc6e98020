"""Start controllers of the delay objectives: the structure's default, or the decoupled static design.

A dynamic structure whose ``Bc`` and ``Dc`` are free starts from the best
static design at the problem's delays, embedded with a decoupled controller
state (:meth:`synth.structure.Structure.embed_static`): the start's loop
spectrum is the static loop's plus ``eig(Ac)``, so the dynamic design can only
improve on the static one (:func:`keep_better` enforces it on the certified values).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..problems.gain_cap import within
from ..structure import Structure

__all__ = ["start_for", "static_design"]


def static_design(problem: Any, opts: Mapping[str, Any]):
    """The certified minimum-abscissa static design at the problem's delays (a ``StabilizationResult``)."""
    from ..design.delay.maxdelay import GAIN_BOUND, minimize_abscissa
    from ..problems.gain_cap import capped

    plant = problem.plant
    s = Structure("static")
    return minimize_abscissa(plant, s.start(plant), (plant.tau_a, plant.tau_s, problem.tau_c), method=opts["method"],
                             seed=opts["seed"], max_gain=capped(problem, GAIN_BOUND), free=s.mask(plant))


def start_for(problem: Any, opts: Mapping[str, Any], structure: Structure) -> tuple[Any, dict]:
    """``(controller0, info)``: ``start_gains`` if given, else the decoupled static design, else the default."""
    plant = problem.plant
    if opts.get("start_gains"):
        return structure.start(plant, opts["start_gains"]), {"start": "start_gains"}
    if structure.kind == "dynamic" and structure.embed_static(plant, [[0.0] * plant.p] * plant.m, -1.0) is not None:
        r = static_design(problem, opts)
        alpha = r.abscissa if r.certified and math.isfinite(r.abscissa) else float("nan")
        c0 = within(problem, structure.embed_static(plant, r.controller.K, alpha))
        return c0, {"start": "decoupled static design", "static_abscissa": alpha,
                    "static_K": r.controller.K.tolist()}
    return structure.start(plant), {"start": "structure default"}
