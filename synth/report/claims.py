"""Thesis-vs-synth comparison rows of one example: dispatch to the chapter's row builders.

The status policy itself (tolerances, status words, :class:`~.compare.Comparison`) is
:mod:`synth.report.compare`; the row builders :mod:`.rows_uncertain` and :mod:`.rows_delay`
apply it.  This module only picks the builder by problem kind, so that the policy module
imports no row builder (no import cycle).
"""

from __future__ import annotations

from typing import Any, Mapping

from ..records import DesignRecord
from . import rows_delay, rows_uncertain
from .compare import Comparison
from .jsonrec import record_from_json

__all__ = ["compare", "compare_entry"]


def compare(kind: str, thesis: Mapping[str, Any] | None, designs: list, sweeps: Mapping[str, list] | None = None,
            facts: Mapping[str, Any] | None = None, delays: Mapping[str, float] | None = None) -> list[Comparison]:
    """Every comparison row of one example.

    Parameters
    ----------
    kind : str
        ``"uncertain"`` or ``"delay"`` (other kinds have no thesis rows).
    thesis : mapping or None
        The problem's ``[thesis]`` table; empty or ``None`` gives ``[]``:
        a problem without thesis claims has results and figures only.
    designs, sweeps
        :class:`~synth.records.DesignRecord` objects (or their JSON dicts).
    facts : mapping
        Named analysis results of the runner.
    delays : mapping
        The file's ``tau_a``, ``tau_s``, ``tau_c`` (arithmetic checks of stated totals).
    """
    if not thesis:
        return []
    recs = [_record(d) for d in designs]
    pts = {k: [_record(p) for p in v] for k, v in (sweeps or {}).items()}
    if kind == "uncertain":
        return rows_uncertain.rows(thesis, recs, facts or {})
    if kind == "delay":
        return rows_delay.rows(thesis, recs, pts, facts or {}, delays or {})
    return []


def compare_entry(entry: Mapping[str, Any], thesis: Mapping[str, Any] | None,
                  delays: Mapping[str, float] | None = None) -> list[Comparison]:
    """:func:`compare` on a results.json example entry."""
    return compare(entry.get("kind"), thesis, entry.get("designs", []), entry.get("sweeps", {}),
                   entry.get("facts", {}), delays)


def _record(d: Any):
    return d if isinstance(d, DesignRecord) else record_from_json(d)
