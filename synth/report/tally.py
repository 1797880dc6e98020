"""The thesis-claim rows of a results document and its distinct errata (a leaf below markdown, verdict, coverage)."""

from __future__ import annotations

from typing import Mapping

from .crosscheck import cross_rows, rows_of

__all__ = ["RESULT_ONLY", "claim_rows", "errata"]


#: statuses of rows that state no thesis claim: they live in the sections, not in the front page's claims table
RESULT_ONLY = ("result",)


def _label(c: Mapping) -> str:
    return c["status"] + (" (marginal)" if c.get("marginal") else "")


def claim_rows(doc: Mapping) -> list[tuple[str, dict]]:
    """``(example, row)`` of every comparison row that states a thesis claim (status other than ``result``)."""
    cross = cross_rows(doc)
    return [(name, c) for name in doc.get("examples", {}) for c in rows_of(doc, name, cross)
            if c["status"] not in RESULT_ONLY]


def errata(doc: Mapping) -> list[tuple[str, list[tuple[str, dict]]]]:
    """Distinct thesis errors: ``(one line, [(example, row), ...])`` (rows sharing ``erratum`` are one error)."""
    groups: dict[str, list] = {}
    for name, c in claim_rows(doc):
        if c["status"] == "erratum":
            key = c.get("erratum") or f"{c.get('ref') or name}: {c['item']}: thesis {c['thesis']}, computed {c['synth']}"
            groups.setdefault(key, []).append((name, c))
    return list(groups.items())
