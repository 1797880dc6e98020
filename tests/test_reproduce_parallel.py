"""``synth reproduce``'s process pool: sweep points as jobs of their own, same records as a serial run."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from synth.problems import load_problem
from synth.reproduce import _jobs, _plans, run_examples

ROOT = Path(__file__).resolve().parents[1]

TINY = """name = "tiny"
title = "two-point fig3_11 sweep"
kind = "delay"

[plant]
a = 2.0
b = 1.0

[synthesis]
family = "artificial-delay"
design_at_delays = false
max_delay = false
sweep = "fig3_11"
sweep_values = [0.1, 0.2]
sweep_tol = 0.05
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    path = Path(tmp_path_factory.mktemp("p")) / "tiny.toml"
    path.write_text(TINY)
    return load_problem(path)


def _entries(problems, workers):
    args = argparse.Namespace(workers=workers, scheduler=None, debug=False, no_progress=True, json=False)
    out = {}
    for problem, result, entry, error, _ in run_examples(problems, args, None):
        assert error is None, error
        out[problem.name] = (result, entry)
    return out


def test_jobs_split_sweeps_and_run_longest_first(tiny):
    plans = _plans([tiny])
    assert list(plans) == ["tiny"] and [it.sweep_value for it in plans["tiny"][1]] == [0.1, 0.2]
    old = {"examples": {"tiny": {"wall": 9.0, "timings": {"sweep_fig3_11": 8.0},
                                 "sweeps": {"fig3_11": [{"seconds": 2.0}, {"seconds": 6.0}]}}}}
    jobs = _jobs([tiny], plans, old)
    assert [(j[1], j[3]) for j in jobs] == [("point", 1), ("point", 0), ("example", -1)]
    assert [j[0] for j in jobs] == [6.0, 2.0, 1.0]


def test_parallel_records_equal_serial(tiny):
    serial, parallel = _entries([tiny], 1), _entries([tiny], 2)
    (r1, e1), (r2, e2) = serial["tiny"], parallel["tiny"]
    pts1, pts2 = r1.sweeps["fig3_11"], r2.sweeps["fig3_11"]
    assert [p.info["sweep_value"] for p in pts2] == [0.1, 0.2]
    assert [p.values for p in pts1] == [p.values for p in pts2]
    assert pts2[0].values["tau_max"] != pts2[1].values["tau_max"]  # the order test is not vacuous
    assert json.dumps(e1, sort_keys=True) == json.dumps(e2, sort_keys=True)
    assert r2.timings["sweep_fig3_11"] == pytest.approx(sum(p.info["seconds"] for p in pts2))


def test_plans_skip_analyses_and_sweepless_kinds():
    problems = [load_problem(ROOT / "problems" / f) for f in ("dde_window.toml", "ex2_1.toml", "ex3_1.toml",
                                                             "ex3_4.toml")]
    plans = _plans(problems)
    assert list(plans) == ["ex3_4"] and plans["ex3_4"][0] == "fig3_10"


def test_plans_leave_a_rejected_option_to_the_examples_own_job(tiny):
    import dataclasses

    bad = dataclasses.replace(tiny, name="bad", synthesis={**tiny.synthesis, "sweep_tol": -1.0})
    plans = _plans([bad, tiny])  # no exception: the example's own job reports the option error
    assert list(plans) == ["tiny"]
