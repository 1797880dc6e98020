"""Field readers of problem files (a leaf of synth.problems): every error names the file and the field."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .._validate import as_matrix
from ..errors import ProblemFileError

__all__ = ["_where", "_check_keys", "_is_number", "_number", "_matrix", "_delay_tables"]


def _where(path, key):
    return f"{path}: field {key!r}" if path else f"field {key!r}"


def _check_keys(path, table: str, data: Mapping, allowed: set, required: set = frozenset()) -> None:
    unknown = set(data) - allowed
    if unknown:
        raise ProblemFileError(
            f"{path}: unknown field(s) {sorted(unknown)} in [{table}]; expected some of {sorted(allowed)}"
        )
    missing = set(required) - set(data)
    if missing:
        raise ProblemFileError(f"{path}: missing field(s) {sorted(missing)} in [{table}]")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(where, key: str, value: Any) -> float:
    if not _is_number(value) or not math.isfinite(value):
        raise ProblemFileError(f"{_where(where, key)} must be a finite number; got {value!r}")
    return float(value)


def _matrix(where, key: str, value: Any, *, rows: int | None = None, cols: int | None = None,
            square: bool = False) -> np.ndarray:
    """A matrix given as a list of rows; ragged rows and non-numbers are named."""
    example = "e.g. [[1.0, 0.0], [0.0, 1.0]]"
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise ProblemFileError(f"{_where(where, key)} must be a matrix given as a list of rows ({example}); "
                               f"got {value!r}")
    width = len(value[0])
    for i, row in enumerate(value, start=1):
        if len(row) != width:
            raise ProblemFileError(
                f"{where}: {key} row {i} has {len(row)} entr{'y' if len(row) == 1 else 'ies'}; expected {width}"
            )
        for j, x in enumerate(row, start=1):
            if not _is_number(x):
                raise ProblemFileError(f"{where}: {key}[{i},{j}] must be a number; got {x!r}")
    try:
        return as_matrix(key, value, rows=rows, cols=cols, square=square)
    except ValueError as exc:
        raise ProblemFileError(f"{where}: {exc}") from None


def _delay_tables(where, table: str, terms: Any, key: str, n: int, *, nonempty: bool,
                  positive: bool) -> list[tuple[np.ndarray, float]]:
    """An array of tables ``[[table]]`` with a delay ``key`` and an ``n x n`` matrix ``A``: ``[(A, delay), ...]``.

    ``nonempty``: at least one table is required; ``positive``: delays must be ``> 0`` (else ``>= 0``).
    """
    if not isinstance(terms, list) or (nonempty and not terms) or not all(isinstance(t, Mapping) for t in terms):
        what = "a non-empty array" if nonempty else "an array"
        raise ProblemFileError(f"{_where(where, table)} must be {what} of tables [[{table}]] with {key} and A; "
                               f"got {terms!r}")
    out = []
    for i, t in enumerate(terms, start=1):
        label = f"{table}[{i}]"
        _check_keys(where, label, t, {key, "A"}, {key, "A"})
        h = t[key]
        if not _is_number(h) or not math.isfinite(h) or (h <= 0 if positive else h < 0):
            raise ProblemFileError(f"{_where(where, label + '.' + key)} must be a finite "
                                   f"{'positive' if positive else 'non-negative'} number; got {h!r}")
        out.append((_matrix(where, f"{label}.A", t["A"], rows=n, cols=n), float(h)))
    return out
