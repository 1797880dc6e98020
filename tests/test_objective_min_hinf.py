"""The ``min-hinf`` objective: its outcome is derived from the record's certificate and norms."""

from __future__ import annotations

from pathlib import Path

import pytest

import synth
from synth.objectives import get
from synth.records import DesignRecord
from synth.verify.certificate import Certificate, Status

ROOT = Path(__file__).resolve().parents[1]


def _rec(norm, start, status=Status.CERTIFIED):
    cert = Certificate("hinf-design", status, norm, "test", {})
    return DesignRecord("static", "synth", {"order": 0, "k": [[1.0]]}, {"hinf_norm": norm, "hinf_norm_start": start},
                        cert, {})


@pytest.mark.parametrize("records, value", [
    ([], "not met"),
    ([_rec(None, 2.0, Status.FAILED)], "not met"),
    ([_rec(1.5, 2.0, Status.INACCURATE)], "not met"),
    ([_rec(2.0, 2.0)], "marginal"),
    ([_rec(2.5, 2.0)], "marginal"),
    ([_rec(1.5, 2.0)], "met"),
    ([_rec(1.5, None)], "met"),
    ([_rec(3.0, 4.0, Status.INACCURATE), _rec(1.5, 2.0)], "met"),
])
def test_min_hinf_outcome_rules(records, value):
    assert get("min-hinf").judge(records, {"decay": 0.0}, {}).value == value


def test_min_hinf_problem_goes_through_the_registry():
    res = synth.solve(ROOT / "problems" / "hinf" / "hinf_ex2_1.toml")
    (o,) = res.outcomes
    assert o.objective == "min-hinf" and o.value == "met"
    best = min(res.designs, key=lambda d: d.values["hinf_norm"])
    assert best.info["outcome"]["value"] == "met" and best.values["hinf_norm"] < best.values["hinf_norm_start"]
