"""The objective outcomes of one example (met / not met / marginal) and the controller structure each used.

Read from :attr:`synth.design.base.ExampleResult.outcomes` (derived by :mod:`synth.objectives`
from the certificates) and the records' ``info["structure"]``; nothing is decided here.
"""

from __future__ import annotations

__all__ = ["outcome_lines"]


def outcome_lines(result) -> list[str]:
    """Markdown lines: one per objective run, with its outcome, reason and the structure actually used.

    Examples
    --------
    >>> from synth.design.base import ExampleResult
    >>> from synth.objectives.base import Outcome
    >>> r = ExampleResult("x", [], outcomes=(Outcome("stabilize", "not met", "certified abscissa +0.3 >= 0"),))
    >>> outcome_lines(r)
    ['**Objectives** (outcome derived from the certificates and the criterion)', '', '- stabilize: **not met** -- certified abscissa +0.3 >= 0', '']
    """
    outcomes = tuple(getattr(result, "outcomes", ()) or ())
    if not outcomes:
        return []
    lines = ["**Objectives** (outcome derived from the certificates and the criterion)", ""]
    for o in outcomes:
        structs = {d.info["structure"].get("text") for d in result.designs
                   if d.info.get("objective") == o.objective and isinstance(d.info.get("structure"), dict)
                   and d.info["structure"].get("text")}
        where = f"; structure: {'; '.join(sorted(structs))}" if structs else ""
        lines.append(f"- {o.objective}: **{o.value}** -- {o.reason}{where}")
    return lines + [""]
