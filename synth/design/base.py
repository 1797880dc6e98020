"""What every example runner returns (the contract between design and report).

A runner ``run(problem, *, executor=None, progress=False) -> ExampleResult``
lives in ``synth/design/uncertain/runner.py`` (chapter 2) and
``synth/design/delay/runner.py`` (chapter 3); :func:`synth.api.solve`
dispatches to it by ``problem.kind``.  The report section of an example is
made by ``synth/report/ch2.py`` / ``ch3.py``:
``render(result, outdir) -> (markdown: str, figures: list[str])``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["ExampleResult"]


@dataclass(frozen=True)
class ExampleResult:
    """Certified results of one problem file.

    Attributes
    ----------
    name : str
        Problem name (``"ex2_1"``).
    designs : list of dict
        JSON-ready designs following ``synth/report/results.schema.json``;
        every one has passed the independent verifier.
    sweeps : dict
        ``{"fig3_10": [point, ...]}`` (chapter 3 only), each point JSON-ready.
    comparisons : list of dict
        Rows ``{"item", "thesis", "synth", "status", "evidence"}`` for the
        report's thesis-vs-synth table; ``status`` is one of
        ``"reproduced"``, ``"differs"``, ``"beaten"``.
    artifacts : dict
        Extra data a report section needs (histories, tracked roots, ...),
        not written to results.json.
    timings : dict
        Wall-clock seconds of named stages.
    problem : Any
        The problem that produced this.
    """

    name: str
    designs: list[dict[str, Any]]
    sweeps: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    comparisons: list[dict[str, Any]] = field(default_factory=list)
    artifacts: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    problem: Any = None
