"""Field readers of problem files (a leaf of synth.problems): every error names the file and the field."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .._validate import as_matrix
from ..errors import ProblemFileError

__all__ = ["_where", "_check_keys", "_is_number", "_number", "_matrix"]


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
