"""bench.md rendering: defined columns only, spreads, per-peer tables, Dolan-More profiles."""

from __future__ import annotations

import math

import pytest

from synth.bench import render


def _design_rows():
    t = lambda *v: list(v)  # noqa: E731
    return [
        {"case": "p1", "method": "bfgs", "times": t(1.0, 2.0, 3.0), "median_s": 2.0, "abscissa": -1.0,
         "certificate": "certified", "status": "converged"},
        {"case": "p1", "method": "casadi", "times": t(0.5, 0.5, 0.6), "median_s": 0.5, "abscissa": -1.0,
         "certificate": "certified", "status": "converged"},
        {"case": "p1", "method": "tdcpy", "times": t(4.0, 4.0, 5.0), "median_s": 4.0, "abscissa": 0.7,
         "certificate": "certified", "entry": "design_bfgs"},
        {"case": "p2", "method": "bfgs", "times": t(1.0), "median_s": 1.0, "abscissa": -2.0,
         "certificate": "certified", "status": "converged"},
        {"case": "p2", "method": "casadi", "times": t(3.0), "median_s": 3.0, "abscissa": -1.5,
         "certificate": "certified", "status": "converged"},
        {"case": "p2", "method": "tdcpy", "times": t(2.0), "median_s": 2.0, "abscissa": -2.0,
         "certificate": "certified", "entry": "minimize"},
        {"case": "p2", "method": "summary (default hybrid)", "ratio_hybrid": 0.1, "goal_hybrid": True},
    ]


def test_peer_table_compares_times_only_where_both_reached_the_goal():
    lines = render.peer_design_table(_design_rows())
    p1 = next(ln for ln in lines if ln.startswith("| p1 "))
    p2 = next(ln for ln in lines if ln.startswith("| p2 "))
    assert "tdcpy failed" in p1 and "not compared" in p1 and "0.5 / 0.5 / 0.6" in p1
    assert "| both | 0.5 |" in p2     # bfgs 1.0 s against tdcpy 2.0 s, both stable


def test_group_tables_have_only_defined_columns_and_a_spread():
    text = "\n".join(render.group_tables(_design_rows()))
    for ln in text.splitlines():
        if ln.startswith("| p"):
            cells = [c.strip() for c in ln.strip("|").split("|")]
            assert "—" not in cells, ln
    assert "median_s" not in text and "time [s] min / median / max" in text and "1 / 2 / 3" in text
    assert "ratio_hybrid" in text   # a summary row is its own table (the peer table replaces it in bench.md)
    md = render.render_markdown({"pieces": {"ch3_peers": _design_rows()}, "machine": {}, "repeats": 3})
    assert "ratio_hybrid" not in md and "goal_hybrid" not in md


def test_performance_profile_follows_dolan_more():
    problems, solvers, time, gap = render.profile_problems(_design_rows())
    assert problems == ["p1", "p2"] and solvers == ["bfgs", "casadi", "tdcpy"]
    # p1: tdcpy did not stabilize (gap > tolerance) -> no time; p2: casadi's abscissa is 25 % off the best
    assert math.isinf(time["p1"]["tdcpy"]) and math.isinf(time["p2"]["casadi"])
    prof = render.performance_profile(time, [1.0, 2.0, 4.0])
    assert prof["bfgs"] == [0.5, 0.5, 1.0]      # fastest on p2; 4x casadi on p1
    assert prof["casadi"] == [0.5, 0.5, 0.5]
    assert prof["tdcpy"] == [0.0, 0.5, 0.5]
    g = render.performance_profile(gap, [0.0, 0.3], ratio=False)
    assert g["casadi"] == [0.5, 1.0] and g["bfgs"] == [1.0, 1.0]
    assert gap["p1"]["tdcpy"] == pytest.approx(1.7)


def test_profile_figure_is_written_with_its_data(tmp_path):
    name, data = render.profile_figure(_design_rows(), tmp_path)
    assert (tmp_path / name).exists() and data["time"]["bfgs"][-1] == 1.0
