"""Conversion of results to plain JSON types (shared by design runners and the report)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(obj: Any) -> Any:
    """Convert ``obj`` to plain JSON types.

    NumPy scalars and arrays become Python numbers and (nested) lists,
    tuples become lists, ``inf``/``nan`` become ``None`` (JSON ``null``),
    complex numbers become ``{"re", "im"}``, paths become strings.

    Raises
    ------
    TypeError
        An object with no JSON form (the message names its type).

    Examples
    --------
    >>> to_jsonable({"r": np.float64(np.inf), "K": np.array([[1, 2]]), "n": np.int64(3)})
    {'r': None, 'K': [[1, 2]], 'n': 3}
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, (complex, np.complexfloating)):
        return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot convert an object of type {type(obj).__name__} to JSON")
