"""What every example runner returns: the contract between design and report.

A runner ``run(problem, *, executor=None, progress=False) -> ExampleResult``
lives in ``synth/design/uncertain/runner.py`` (chapter 2) and
``synth/design/delay/runner.py`` (chapter 3); :func:`synth.api.solve`
dispatches to it by ``problem.kind``.

The design stage hands over *data only*: certified design records, sweep
points, and named facts (analysis results that are not designs, such as
"Algorithm 2.1 applies" or an LP order limit).  It writes no comparison with
the thesis, no status word and no prose: :mod:`synth.report` compares the
records with the problem's ``[thesis]`` table under its one status policy.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from ..records import DesignRecord

__all__ = ["ExampleResult"]


@dataclass(frozen=True)
class ExampleResult:
    """Results of one problem file.

    Attributes
    ----------
    name : str
        Problem name (``"ex2_1"``).
    designs : list of DesignRecord
        Every design with its certificate; ``record.verified`` is derived from
        it.  ``record.info["role"]`` says what the design is (vocabulary in
        ``docs/architecture.md``: ``"thesis-printed"``, ``"best-static"``,
        ``"quadratic"``, ``"dynamic"``, ``"min-abscissa"``,
        ``"max-known-delay"``, ...).
    sweeps : dict of str to list of DesignRecord
        ``{"fig3_10": [point, ...]}``; each point's ``info`` has ``sweep``,
        ``sweep_value`` (and ``role``).
    facts : dict
        Named JSON-ready analysis results that are not designs
        (``{"algorithm21": {...}, "static_limit": {...}, "order_limits": {...}}``),
        each with its certificate (``Certificate.to_json()``) where one applies.
    artifacts : dict
        Data for figures only (histories, traces); not written to results.json.
    timings : dict
        Wall-clock seconds of named stages.
    problem : Any
        The problem that produced this.
    outcomes : tuple of synth.objectives.Outcome
        One per requested objective (``met | not met | marginal`` with the
        reason, derived from the certificates); ``synth solve`` exits 0 only
        when every one is met.
    """

    name: str
    designs: list[DesignRecord]
    sweeps: dict[str, list[DesignRecord]] = field(default_factory=dict)
    facts: dict[str, Any] = field(default_factory=dict)
    artifacts: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    problem: Any = None
    outcomes: tuple = ()

    def with_sweep(self, name: str, records: list[DesignRecord]) -> "ExampleResult":
        """A copy with ``sweeps[name] = records`` run elsewhere (see ``runner.sweep_plan``).

        The stage timing ``sweep_<name>`` is the sum of the points' own
        ``info["seconds"]`` (their CPU-side wall time, wherever they ran).

        Examples
        --------
        >>> r = ExampleResult("demo", []).with_sweep("s", [DesignRecord("static", "synth", info={"seconds": 1.5})])
        >>> len(r.sweeps["s"]), r.timings
        (1, {'sweep_s': 1.5})
        """
        seconds = float(sum(r.info.get("seconds", 0.0) or 0.0 for r in records))
        return replace(self, sweeps={**self.sweeps, name: list(records)},
                       timings={**self.timings, f"sweep_{name}": seconds})
