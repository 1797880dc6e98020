"""The interface every objective implements, and the :class:`Outcome` of a run.

An objective is one module of :mod:`synth.objectives` holding one
:class:`Objective` subclass, listed in :data:`synth.objectives.registry.OBJECTIVES`.
It declares three things:

* ``criterion`` -- the success criterion in words (``synth options`` lists it);
* :meth:`Objective.search` -- the search (a wrapper of a function of
  :mod:`synth.design`; no new numerics here) returning design records, each
  carrying the certificate of :mod:`synth.verify` that backs its numbers;
* :meth:`Objective.judge` -- the :class:`Outcome`, derived from those
  certificates and the criterion only (never from the search's own status words).

:meth:`Objective.run` chains the two and returns an :class:`ObjectiveRun`.
``verified`` (on each record) keeps meaning "the numbers are certified"; the
outcome says whether the objective was met.

Outcome rules (shared)
----------------------
* ``not met``: no design (an empty search, with the reason), a certificate that
  is not ``certified``, or certified numbers that violate the criterion (e.g. an
  abscissa of +0.3 for ``stabilize``);
* ``marginal``: certified and meeting the criterion, but within
  :data:`MARGINAL_TOL` of its threshold (a root practically on the boundary,
  e.g. parked at ``s = 0``) or only as a supremum approached (a search still
  succeeding at its upper end);
* ``met``: otherwise.

To add an objective: one module with a subclass, one line in the registry.

Examples
--------
>>> o = Outcome("stabilize", NOT_MET, "certified abscissa +0.3 > -0 (unstable)")
>>> o.met, o.line()
(False, 'outcome: stabilize not met -- certified abscissa +0.3 > -0 (unstable)')
>>> judge_abscissa("stabilize", None, 0.0).value
'not met'
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import InvalidValueError

__all__ = ["MET", "NOT_MET", "MARGINAL", "OUTCOMES", "MARGINAL_TOL", "Outcome", "ObjectiveRun", "Objective",
           "judge_abscissa", "best_record", "uncertified_reason"]

MET, NOT_MET, MARGINAL = "met", "not met", "marginal"
OUTCOMES = (MET, NOT_MET, MARGINAL)
#: A certified value within ``MARGINAL_TOL * max(1, |threshold|)`` of its threshold is ``marginal``
#: (an abscissa in ``(-1e-2, 0)`` for a stability criterion; a decay within 1e-2 of zero).
MARGINAL_TOL = 1e-2


@dataclass(frozen=True)
class Outcome:
    """Whether one objective was met: ``value`` in ``met | not met | marginal`` and the reason."""

    objective: str
    value: str
    reason: str

    def __post_init__(self) -> None:
        if self.value not in OUTCOMES:
            raise InvalidValueError(f"Outcome.value must be one of {OUTCOMES}; got {self.value!r}")
        if not self.reason:
            raise InvalidValueError("Outcome.reason must say why")

    @property
    def met(self) -> bool:
        """``value == "met"``."""
        return self.value == MET

    def line(self) -> str:
        """``outcome: <objective> <value> -- <reason>`` (what ``synth solve`` prints)."""
        return f"outcome: {self.objective} {self.value} -- {self.reason}"

    def to_json(self) -> dict:
        return {"objective": self.objective, "value": self.value, "reason": self.reason}


@dataclass(frozen=True)
class ObjectiveRun:
    """One objective run: its outcome, the records it made (certified), the structure used, artifacts."""

    objective: str
    outcome: Outcome
    records: tuple = ()
    structure: Mapping[str, Any] = field(default_factory=dict)
    artifacts: Mapping[str, Any] = field(default_factory=dict)


def _num(x: float) -> str:
    return f"{x:+.4g}"


def uncertified_reason(cert: Any) -> str:
    """Why a record's numbers are not certified, for an outcome's reason: ``no certificate`` or its status and message.

    Examples
    --------
    >>> uncertified_reason(None)
    'no certificate'
    """
    return "no certificate" if cert is None else f"certificate {cert.status.value}: {cert.message}"


def judge_abscissa(objective: str, record: Any, decay: float = 0.0) -> Outcome:
    """Outcome of a stability criterion ``certified abscissa <= -decay`` (and ``< 0``) on ``record``.

    Derived from ``record.certificate`` only: its status, its value (the
    abscissa) and ``figures["stable"]`` when present.
    """
    if record is None:
        return Outcome(objective, NOT_MET, "the search returned no design")
    cert = record.certificate
    if cert is None or not cert.certified or cert.value is None or not math.isfinite(cert.value):
        return Outcome(objective, NOT_MET, f"the design's abscissa is not certified ({uncertified_reason(cert)})")
    alpha, thr = float(cert.value), -float(decay)
    # figures["stable"] is the verdict at the certificate's own decay (a stabilize-mode run certifies at its target)
    unstable = cert.figures.get("stable") is False and float(cert.figures.get("decay", 0.0) or 0.0) == 0.0
    if alpha >= 0 or unstable:
        return Outcome(objective, NOT_MET, f"certified abscissa {_num(alpha)} >= 0: the loop is not stable")
    if alpha > thr:
        return Outcome(objective, NOT_MET, f"certified abscissa {_num(alpha)} > {_num(thr)} (required decay {decay:g})")
    if thr - alpha < MARGINAL_TOL * max(1.0, abs(thr)):
        return Outcome(objective, MARGINAL, f"certified abscissa {_num(alpha)} is within {MARGINAL_TOL:g} of "
                                            f"{_num(thr)}: a root practically on the boundary")
    return Outcome(objective, MET, f"certified abscissa {_num(alpha)} <= {_num(thr)}")


def best_record(records, key: str, *, largest: bool = False):
    """The verified record with the smallest (``largest``: largest) ``values[key]``, else the first record."""
    ok = [r for r in records if r.verified and r.values.get(key) is not None]
    if ok:
        return (max if largest else min)(ok, key=lambda r: r.values[key])
    return records[0] if records else None


class Objective(ABC):
    """One objective: a name, a success criterion, a search and a judge (see the module docstring)."""

    #: registry name, e.g. ``"stabilize"``
    name: str = ""
    #: the success criterion in words
    criterion: str = ""
    #: problem kinds it runs on
    kinds: tuple = ("delay",)

    @abstractmethod
    def search(self, problem: Any, opts: Mapping[str, Any], structure: Any) -> tuple[list, dict]:
        """Run the search and certify: ``(records, artifacts)``; records carry their certificates."""

    @abstractmethod
    def judge(self, records: list, opts: Mapping[str, Any], artifacts: Mapping[str, Any]) -> Outcome:
        """The :class:`Outcome` from the records' certificates and :attr:`criterion`."""

    def run(self, problem: Any, opts: Mapping[str, Any], structure: Any, **context: Any) -> ObjectiveRun:
        """:meth:`search` then :meth:`judge`; the records get ``info["structure"]`` and ``info["outcome"]``.

        ``context`` (e.g. ``executor``, extra ``starts``) is passed on to :meth:`search`, for the
        objectives whose search takes it; none is needed.
        """
        records, art = self.search(problem, opts, structure, **context) if context else \
            self.search(problem, opts, structure)
        outcome = self.judge(records, opts, art)
        from .gain_cap import bound_note, given_cap

        cap = given_cap(problem)
        if cap is not None and outcome.value != MET:  # say whether the file's gain bound limited the search
            outcome = Outcome(outcome.objective, outcome.value, outcome.reason + bound_note(records, cap))
        sj = structure.to_json(problem.plant) if structure is not None else {}
        out = []
        for r in records:
            info = {**r.info, "structure": sj, "outcome": outcome.to_json(), "objective": self.name}
            out.append(type(r)(r.family, r.source, r.controller, r.values, r.certificate, info))
        return ObjectiveRun(self.name, outcome, tuple(out), sj, art)
