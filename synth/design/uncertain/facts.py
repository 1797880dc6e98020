"""Chapter-2 facts: analysis results about a plant that are not designs.

* ``algorithm21`` -- which conditions of Algorithm 2.1 hold (plants of the
  thesis's class (2.4) only: ``n = 2``, ``m = 1``, ``dA = 0``, ``dB = e1``);
* ``remark21_bound`` -- the static bound of Remark 2.1 evaluated on the plant;
* ``static_limit`` -- the LP bound on every static symmetric bound
  (single input), with the Farkas certificate just above it and, when a
  value is given, at that value;
* ``order_limits`` -- ``{order: bound}``, the LP bound of
  :func:`~synth.design.uncertain.limits.order_limit` per controller order
  (a necessary condition: coefficient positivity);
* ``supremum`` -- the supremum over *all* LTI controllers
  (:func:`synth.verify.tolerable_supremum`, Pick matrix) with no decay
  requirement (``all_lti``) and with every eigenvalue ``<= -SUPREMUM_DECAY``
  (``decay``), each with its certificate; ``reason`` when the uncertainty
  is not rank one.

The runner adds ``quadratic_bracket`` (the LMI bisection's ``[R, R_upper]``
with its status, :mod:`.lmi`).  Every entry is JSON-ready; certificates are
``Certificate.to_json()``.
"""

from __future__ import annotations

import math

import numpy as np

from ..._json import to_jsonable
from .algorithm21 import algorithm21, farkas_certificate, static_limit_lp, static_supremum_lp
from ...verify.supremum import tolerable_supremum
from .limits import order_limit

__all__ = ["analysis_facts", "in_class_24", "supremum_fact", "SUPREMUM_DECAY"]

_ABOVE = 1e-6   # the Farkas certificate is computed at R = sup (1 + _ABOVE)
#: Decay rate of the second supremum fact (and of the designs' second bound).
SUPREMUM_DECAY = 1e-3


def in_class_24(plant) -> bool:
    """The plant has the form (2.4) of Algorithm 2.1: ``n = 2``, ``m = 1``, ``dA = 0``, ``dB = (1, 0)^T``."""
    return plant.n == 2 and plant.m == 1 and not np.any(plant.dA) and np.array_equal(plant.dB, [[1.0], [0.0]])


def _static_limit(plant, at: float | None) -> dict:
    sup = static_supremum_lp(plant)
    out = {"supremum": sup, "exact": bool(plant.n == 2 and not np.any(plant.dA)),
           "method": "LP on the characteristic coefficients at r = +-R (positivity is necessary; "
                     "exact for n = 2 with dA = 0)"}
    if math.isfinite(sup):
        R = sup * (1.0 + _ABOVE)
        out["certificate"] = farkas_certificate(plant, static_limit_lp(plant, R)).to_json()
    if at is not None:
        lp = static_limit_lp(plant, at)
        out["at"] = {"R": float(at), "feasible": bool(lp.feasible), "t": lp.t,
                     "certificate": farkas_certificate(plant, lp).to_json()}
    return out


def supremum_fact(plant) -> dict:
    """The ``supremum`` fact: :func:`synth.verify.tolerable_supremum` at decay 0 and ``SUPREMUM_DECAY``.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> f = supremum_fact(UncertainPlant(A=[[1.0]], B=[[2.0]], dB=[[1.0]]))
    >>> round(f["all_lti"]["value"], 9), f["all_lti"]["attained"], f["decay"]["decay"]
    (2.0, False, 0.001)
    """
    out = {"all_lti": tolerable_supremum(plant).to_json(),
           "decay": tolerable_supremum(plant, SUPREMUM_DECAY).to_json(),
           "method": "Nevanlinna-Pick: the Pick matrix of psi(R T) at the invariant zeros of "
                     "[[sI - A, -B], [f^T, g^T]] in the region (exact over all LTI controllers)"}
    return to_jsonable(out)


def analysis_facts(plant, orders, *, static_at: float | None = None) -> dict:
    """The facts of one plant (see the module docstring); only those that apply.

    Parameters
    ----------
    plant : UncertainPlant
    orders : sequence of int
        Controller orders whose LP limit is computed (single input only).
    static_at : float, optional
        Also decide the static LP at this half-width (e.g. a published limit).

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> f = analysis_facts(UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]]), [1])
    >>> sorted(f), round(f["order_limits"]["1"], 6), f["static_limit"]["certificate"]["status"]
    (['algorithm21', 'order_limits', 'remark21_bound', 'static_limit', 'supremum'], 2.0, 'certified')
    >>> round(f["supremum"]["all_lti"]["value"], 6), f["supremum"]["all_lti"]["certificate"]["status"]
    (1.828427, 'certified')
    """
    facts: dict = {}
    if in_class_24(plant):
        a21 = algorithm21(plant)
        facts["algorithm21"] = {
            "applies": a21.applies, "applies_except_a4": a21.applies_except_a4,
            "applies_typo_reading": a21.applies_typo_reading, "conditions": a21.conditions,
            "failing": [k for k, v in a21.conditions.items() if v is not True], "coefficients": a21.coefficients,
        }
        facts["remark21_bound"] = {"value": a21.remark_bound,
                                   "formula": "|(b1 (a4 - 1) - a2 b2) / (1 + a4)|"}
    facts["supremum"] = supremum_fact(plant)
    if plant.m == 1:
        facts["static_limit"] = _static_limit(plant, static_at)
        facts["order_limits"] = {str(k): order_limit(plant, k).bound for k in sorted(set(orders))}
    return to_jsonable(facts)
