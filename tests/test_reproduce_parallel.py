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


WINDOW = """name = "window"
title = "Fig. 3.14 at tau_c = 0.7 and 0.75: the second point's window is found only by a warm retry"
kind = "delay"

[plant]
a = 2.0
b = 1.0

[synthesis]
family = "artificial-delay"
method = "nelder-mead"
design_at_delays = false
max_delay = false
sweep = "fig3_14"
sweep_values = [0.7, 0.75]
sweep_tau_s = 0.25
sweep_tol = 0.01
"""


def _window(tmp_path):
    path = tmp_path / "window.toml"
    path.write_text(WINDOW)
    return load_problem(path)


def test_warm_retry_finds_the_narrow_window_in_the_pool(tmp_path):
    # the first pass from gains (-1, -1) finds no stable start at tau_c = 0.75 (its upward scan in steps
    # of 0.05 steps over the window near tau_a = 0.81 .. 0.849); the retry from the tau_c = 0.7 design does
    first, second = _entries([_window(tmp_path)], 2)["window"][0].sweeps["fig3_14"]
    assert first.verified and "warm_start_from" not in first.info
    assert second.verified and second.certificate.figures["stable"] and second.info["warm_start_from"] == 0.7
    assert 0.8 < second.values["tau_max"] < 0.86 < second.info["t_fail"] + 0.02


@pytest.mark.slow
def test_warm_retries_parallel_equal_serial(tmp_path):
    problem = _window(tmp_path)
    serial, parallel = _entries([problem], 1), _entries([problem], 2)
    pts1, pts2 = serial["window"][0].sweeps["fig3_14"], parallel["window"][0].sweeps["fig3_14"]
    assert [p.values for p in pts1] == [p.values for p in pts2] and pts1[1].info["warm_start_from"] == 0.7
    assert json.dumps(serial["window"][1], sort_keys=True) == json.dumps(parallel["window"][1], sort_keys=True)


def _fake_point(item):
    """A stand-in for ``run_point``: certified stable iff started from a neighbour at most 1 away."""
    from synth.records import DesignRecord
    from synth.verify.certificate import Certificate, Status

    ok = item.warm_from is not None and abs(item.warm_from - item.sweep_value) <= 1.0
    cert = Certificate("delay-loop", Status.CERTIFIED, -0.1 if ok else 0.1, "fake", {"stable": ok})
    return DesignRecord("artificial-delay", "synth", controller={"a_c": -item.sweep_value, "b_c": -2.0},
                        values={"tau_max": 0.5 + item.sweep_value if ok else None}, certificate=cert,
                        info={"sweep_value": item.sweep_value, "warm_start_from": item.warm_from,
                              "windows": [[0.4 + item.sweep_value, 0.5 + item.sweep_value, 0.6]] if ok else []})


def test_run_items_retries_from_ever_nearer_neighbours(monkeypatch):
    import dataclasses

    import synth.design.delay.sweeps as sw

    calls = []
    monkeypatch.setattr(sw, "run_point", lambda it: calls.append((it.sweep_value, it.warm_from, it.t_start,
                                                                  it.gains)) or _fake_point(it))
    base = sw.fig3_14_items([0.0, 1.0, 2.0, 3.5, 6.0])
    # points 0 and 6 certify on their own (a warm start from themselves, for the fake)
    items = [dataclasses.replace(base[0], warm_from=0.0)] + base[1:4] + [dataclasses.replace(base[4], warm_from=6.0)]
    recs = sw.run_items(items)
    assert [r.values["tau_max"] for r in recs] == [0.5, 1.5, 2.5, None, 6.5]
    retries = [(v, w) for v, w, _, _ in calls[5:]]
    # round 1: each from its nearest certified point; round 2: 2 from 1 (nearer), 3.5 has none nearer than
    # 6 (2.5 away); round 3: 3.5 from 2 (1.5 away); then nothing nearer: farther untried points are not tried
    assert retries == [(1.0, 0.0), (2.0, 0.0), (3.5, 6.0), (2.0, 1.0), (3.5, 2.0)]
    t_start, gains = calls[5][2], calls[5][3]
    assert t_start == 0.4 and gains == (-0.0, -2.0)  # the window's lower end and the neighbour's gains
    assert recs[3].info["warm_retries_failed"] == [6.0, 2.0]


@pytest.mark.slow   # ~20 s per run on the shared machine: ex3_1's whole example, serially and in the pool
def test_ex3_1_entry_is_bit_identical_serial_and_in_the_pool():
    """Issue 21: ``reproduce --only ex3_1`` was said to change the last digits of results.json
    (-0.4572312644271427 -> ...432) against a full run.  On one machine the worker count does not
    change a bit: the serial path (this process) and a 2-worker pool (one BLAS thread per worker,
    fresh processes) give the identical JSON entry."""
    problem = load_problem(ROOT / "problems" / "ex3_1.toml")
    serial, pooled = _entries([problem], 1)["ex3_1"][1], _entries([problem], 2)["ex3_1"][1]
    assert json.dumps(serial, sort_keys=True) == json.dumps(pooled, sort_keys=True)
    printed = next(d for d in serial["designs"] if d["role"] == "thesis-printed")
    assert printed["spectral_abscissa"] == pytest.approx(-0.45723126442714, abs=1e-13)
