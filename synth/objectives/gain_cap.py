"""The outcome's note on the problem file's gain bound ``max_gain`` (:mod:`synth.problems.gain_cap`).

:func:`bound_note` is the sentence an outcome that is not met gets when the
file gave ``max_gain``: whether the bound was active (an entry of the design
at the bound) and so may be what kept the objective from being met.

Examples
--------
>>> bound_note([], 2.0)
' (every gain was bounded by max_gain = 2; the search returned no design)'
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..problems.gain_cap import given_cap as given_cap

__all__ = ["given_cap", "largest_entry", "bound_note", "ACTIVE_RTOL"]

#: An entry within this relative distance of ``max_gain`` counts as at the bound (the box was active).
ACTIVE_RTOL = 1e-3


def largest_entry(fields: Any) -> float | None:
    """The largest modulus of the controller's entries (``k``, ``Ac``, ``Bc``, ``Cc``, ``Dc``, ``a_c``, ``b_c``) in a record's fields."""
    vals = []
    for key in ("k", "K", "Ac", "Bc", "Cc", "Dc", "a_c", "b_c"):
        v = (fields or {}).get(key)
        if v is not None:
            a = np.abs(np.asarray(v, dtype=float)).ravel()
            vals.extend(a[np.isfinite(a)].tolist())
    return max(vals) if vals else None


def bound_note(records, cap: float) -> str:
    """The outcome's note on the bound ``max_gain = cap`` (see the module docstring)."""
    if not records:
        return f" (every gain was bounded by max_gain = {cap:g}; the search returned no design)"
    big = [e for e in (largest_entry(r.controller) for r in records) if e is not None]
    top = max(big) if big else None
    if top is not None and math.isfinite(top) and top >= cap * (1 - ACTIVE_RTOL):
        return (f" (the gain bound max_gain = {cap:g} is active: an entry of the design has modulus {top:.4g}, "
                "at the bound; the bound may be what keeps the objective from being met -- a larger max_gain "
                "may meet it)")
    tail = f"; the design's largest entry is {top:.4g}, inside it" if top is not None else ""
    return f" (every gain was bounded by max_gain = {cap:g}, not active at the design{tail})"
