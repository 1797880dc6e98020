"""Runner of ``kind = "hinf"`` problems (objective ``min-hinf``): ``run(problem) -> ExampleResult``.

One record per back-end (``synthesis.method``, then ``compare_methods``),
all from the same start, each with the certified norm of its final
controller (``values["hinf_norm"]``) and of the start
(``values["hinf_norm_start"]``, ``None`` when the start lacks the decay).
"""

from __future__ import annotations

from typing import Any

from ..base import ExampleResult
from .records import design_record as design_record  # re-exported
from .records import designs as designs  # re-exported

__all__ = ["run", "designs", "design_record"]


def run(problem: Any, *, executor: Any = None, progress: bool = False) -> ExampleResult:
    """Run ``min-hinf`` through :mod:`synth.objectives` (``executor`` and ``progress`` unused: seconds each)."""
    from ...objectives import get

    run_ = get("min-hinf").run(problem, problem.synthesis, None)
    return ExampleResult(problem.name, list(run_.records), timings=dict(run_.artifacts.get("timings", {})),
                         problem=problem, outcomes=(run_.outcome,))
