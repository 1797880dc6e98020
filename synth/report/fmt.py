"""One rendering of numbers for every report: ∞ for infinity, — for "not applicable".

Markdown shows an infinite value as ``∞`` (``-∞``) and a missing or
not-applicable value as ``—``; JSON writes infinity as ``null`` next to an
explicit flag ``<key>_infinite`` (``+1`` / ``-1``), so ``null`` alone always
means "not applicable" (see :func:`json_number`).

Examples
--------
>>> num(float("inf")), num(-float("inf")), num(None), num(0.123456789), num(2.5e-7)
('∞', '-∞', '—', '0.123457', '2.5e-07')
>>> interval(-float("inf"), 0.2408)
'(-∞, 0.2408)'
>>> json_number({}, "r_min", -float("inf"))
{'r_min': None, 'r_min_infinite': -1}
"""

from __future__ import annotations

import math
from typing import Any, Iterable

__all__ = ["num", "interval", "cell", "table", "json_number", "json_numbers", "NA", "INF"]

NA = "—"
INF = "∞"


def num(x: Any, digits: int = 6) -> str:
    """A number for Markdown: ``∞``/``-∞``, ``—`` for ``None``, else ``digits`` significant digits."""
    if x is None:
        return NA
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return NA
    if math.isinf(v):
        return INF if v > 0 else "-" + INF
    return f"{v:.{digits}g}"


def interval(lo: Any, hi: Any, digits: int = 6) -> str:
    """An open interval ``(lo, hi)``; ``None`` ends are unbounded (Lemma 2.1 convention)."""
    lo = -math.inf if lo is None else lo
    hi = math.inf if hi is None else hi
    return f"({num(lo, digits)}, {num(hi, digits)})"


def cell(x: Any) -> str:
    """A Markdown table cell (numbers by :func:`num`, lists bracketed, pipes escaped)."""
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(cell(v) for v in x) + "]"
    if x is None or isinstance(x, (int, float, bool)):
        return num(x)
    return str(x).replace("|", "\\|").replace("\n", " ")


def table(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    """A Markdown table."""
    header = list(header)
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def json_number(out: dict, key: str, value: Any) -> dict:
    """Write ``value`` under ``key``: infinity as ``None`` plus ``<key>_infinite = ±1``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isinf(value):
        out[key] = None
        out[f"{key}_infinite"] = 1 if value > 0 else -1
    else:
        out[key] = value
    return out


def json_numbers(obj: Any) -> Any:
    """``obj`` as plain JSON, every infinite float written as ``null`` plus ``<key>_infinite = +-1``.

    Examples
    --------
    >>> json_numbers({"margin": float("inf"), "roots": [[-1.0, 2.0]]})
    {'margin': None, 'margin_infinite': 1, 'roots': [[-1.0, 2.0]]}
    """
    from .._json import to_jsonable

    if isinstance(obj, dict):
        out: dict = {}
        for k, v in obj.items():
            if isinstance(v, float) and math.isinf(v):
                json_number(out, str(k), v)
            else:
                out[str(k)] = json_numbers(v)
        return out
    if isinstance(obj, (list, tuple)):
        return [json_numbers(v) for v in obj]
    return to_jsonable(obj)


def section_rows(rows) -> list[str]:
    """A section's comparison rows: the thesis claims are on the front page (linked), synth-only results here.

    The front page's claims table is the one place a claim row is printed; a section lists only the
    rows with status ``result`` (no thesis claim).
    """
    claims = [c for c in rows if c.status != "result"]
    own = [c for c in rows if c.status == "result"]
    out = []
    if claims:
        out += [f"Thesis claims of this example: {len(claims)} row(s) in the [claims table of the front page]"
                f"(../README.md#thesis-claims).", ""]
    elif not rows:
        out += ["No `[thesis]` table: synth's results only (no comparison rows).", ""]
    if own:
        out += ["**synth's results without a thesis claim**", "",
                table(["where", "item", "synth", "status", "evidence"],
                      [[c.ref, c.item, c.synth, c.label, c.evidence] for c in own]), ""]
    return out
