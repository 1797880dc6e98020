"""A results.json design entry back to a :class:`~synth.records.DesignRecord` (a leaf of synth.report)."""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..records import VALUE_KEYS, DesignRecord

__all__ = ["record_from_json"]


def record_from_json(data: Mapping) -> Any:
    """Inverse of :func:`record_json` (infinite flags restored; ``verified`` recomputed)."""
    data = dict(data)
    for key in VALUE_KEYS:
        flag = data.pop(f"{key}_infinite", 0)
        if flag:
            data[key] = math.copysign(math.inf, flag)
    return DesignRecord.from_json(data)
