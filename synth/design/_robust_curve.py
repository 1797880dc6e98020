"""Reuse along a trade-off curve of :mod:`synth.design.robust_region`: a certified box covers its sub-boxes.

* :func:`_same_controller` -- a ``start_design`` must be of the start controller itself;
* :func:`_monotone` -- a point at a larger ``tau_bar`` whose ``R`` beats a point at a smaller one lends it
  its controller, covered by its own certificate
  (:func:`synth.verify.robust_region.sub_box_certificate`; a new branch and bound only where that does not
  apply).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..verify.robust_family import family_from
from ..verify.robust_region import certify_family_box, sub_box_certificate

__all__: list[str] = []


def _same_controller(a: Any, b: Any) -> bool:
    """Same controller type, order and parameters (exactly)."""
    return (type(a) is type(b) and int(a.order) == int(b.order)
            and np.array_equal(np.asarray(a.parameters, dtype=float), np.asarray(b.parameters, dtype=float)))


def _monotone(plant, designs: list, decay: float, max_cells: int) -> list:
    """A box certified at a larger ``tau_bar`` contains the box at a smaller one with the same ``R``:
    where a later point's controller beats an earlier point's ``R``, re-certify it on the smaller box
    and adopt it (the curve ``R*(tau_bar)`` is non-increasing)."""
    out = list(designs)
    for i in range(len(out)):
        for j in range(len(out)):
            a, b = out[i], out[j]
            if not (b.certified and b.tau_bar >= a.tau_bar and b.R > a.R + 1e-12):
                continue
            c = sub_box_certificate(b.certificate, (-b.R, b.R), (0.0, a.tau_bar), decay) or certify_family_box(
                family_from(plant, b.controller), (-b.R, b.R), (0.0, a.tau_bar), decay=decay, max_cells=max_cells)
            if c.certified:
                out[i] = dataclasses.replace(
                    b, tau_bar=a.tau_bar, decay=decay, certificate=c, status=c.status, sampled=math.nan,
                    evaluations=a.evaluations, seconds=a.seconds,
                    message=f"certified R = {b.R:.4g} at tau_bar = {a.tau_bar:.4g} with decay {decay:g} (controller "
                            f"of the tau_bar = {b.tau_bar:.4g} point, which beat this point's own search: "
                            f"R = {a.R:.4g})")
    return out
