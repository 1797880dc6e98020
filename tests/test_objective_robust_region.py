"""The ``max-robust-region`` objective: outcome rules, and a problem file checked against the closed form."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import synth
from synth.objectives import get
from synth.records import DesignRecord
from synth.verify.certificate import Certificate, Status

ROOT = Path(__file__).resolve().parents[1]


def _rec(R, status=Status.CERTIFIED):
    cert = Certificate("robust-region", status, R, "test", {})
    return DesignRecord("static", "synth", {"order": 0, "k": [[-2.0]]}, {"robust_R": R, "tau_bar": 0.2}, cert, {})


@pytest.mark.parametrize("records, decay, value", [
    ([], 0.05, "not met"),
    ([_rec(0.0)], 0.05, "not met"),
    ([_rec(0.5, Status.INACCURATE)], 0.05, "not met"),
    ([_rec(0.5)], 0.0, "marginal"),
    ([_rec(0.5)], 0.05, "met"),
])
def test_max_robust_region_outcome_rules(records, decay, value):
    assert get("max-robust-region").judge(records, {"decay": decay}, {}).value == value


def _tau_crossing(g: float) -> float:
    """Closed form for x' = x - g x(t - tau), g > 1: the first crossing delay arccos(1/g)/sqrt(g^2 - 1)."""
    return math.acos(1.0 / g) / math.sqrt(g * g - 1.0)


def test_robust_scalar_problem_meets_and_agrees_with_the_closed_form():
    res = synth.solve(ROOT / "problems" / "robust" / "robust_scalar.toml")
    (o,) = res.outcomes
    assert o.objective == "max-robust-region" and o.value == "met"
    (rec,) = res.designs
    R, tb, k = rec.values["robust_R"], rec.values["tau_bar"], float(np.ravel(rec.controller["k"])[0])
    assert R > 0.5 and tb == 0.2
    # outside oracle: the loop x' = x + k (1 + r) x(t - tau) is stable on the box iff every g = -k(1+r) in
    # [-k(1-R), -k(1+R)] exceeds 1 and its crossing delay exceeds tau_bar (the crossing delay falls with g)
    g_lo, g_hi = -k * (1 - R), -k * (1 + R)
    assert g_lo > 1.0 and _tau_crossing(g_hi) > tb
    # and the certified R is not far below what the closed form allows for this k (bisection tol, decay 0.05)
    rs = np.linspace(R, 1.0, 400)
    ok = [r for r in rs if -k * (1 - r) > 1 and _tau_crossing(-k * (1 + r)) > tb]
    assert max(ok) < R + 0.1
