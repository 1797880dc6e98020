"""The figures' data (what is drawn), not only that a PNG exists."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from synth.design.base import ExampleResult
from synth.problems import load_problem
from synth.records import DesignRecord
from synth.report import ch2, ch3_figures
from synth.report.results import record_from_json
from synth.verify.certificate import Certificate, Status

ROOT = Path(__file__).resolve().parents[1]


def _ch2_result(name):
    path = ROOT / "reports" / "results.json"
    if not path.exists():
        pytest.skip("no reports/results.json")
    entry = json.loads(path.read_text())["examples"][name]
    return ExampleResult(name, designs=[record_from_json(d) for d in entry["designs"]],
                         problem=load_problem(ROOT / "problems" / f"{name}.toml"))


def test_abscissa_figure_is_linear_and_its_zoom_shows_the_near_zero_abscissas():
    res = _ch2_result("ex2_3")
    data = ch2.abscissa_data(res)
    assert data["yscale"] == "linear"
    lo, hi = data["ylim_zoom"]
    # the best static gain of Ex 2.3 barely decays (abscissa ~ -3e-7 at r = 0): the zoom panel must show it
    static = next(c for c in data["curves"] if c["label"].startswith("static"))
    i0 = int(np.argmin(np.abs(data["r"])))
    assert -1e-3 < static["y"][i0] < 0 and lo < static["y"][i0] < hi and hi - lo <= 2 * ch2.ZOOM
    # the full panel covers every finite value drawn
    allv = np.concatenate([c["y"] for c in data["curves"]])
    assert data["ylim_full"][0] <= allv.min() and allv.max() <= data["ylim_full"][1]


def test_simulation_horizons_follow_the_slowest_decay_rate():
    res = _ch2_result("ex2_3")
    for P in ch2.simulation_data(res):
        lo, hi = P["interval"]
        for r, a, y in zip(P["points"], P["rates"], P["traces"]):
            # the rate is the exact abscissa of M0 + r M1 (an independent eigenvalue computation here)
            M0, M1 = ch2.uncertain_closed_loop(res.problem.plant, ch2._controller(P["design"]))
            assert a == pytest.approx(np.max(np.linalg.eigvals(M0 + r * M1).real), abs=1e-12)
            fin = y[np.isfinite(y)]
            if lo < r < hi and a < 0 and not P["horizon_short"]:
                assert fin[-1] < 0.05 * fin.max(), r   # a stable trace visibly decays within the horizon
            if a > 1e-9:
                assert np.isnan(y[-1]) or fin[-1] > fin[0], r   # an unstable point is not drawn decaying
        if P["slowest_decay"]:
            assert P["t"][-1] == pytest.approx(min(max(ch2.DECAY_E_FOLDS / P["slowest_decay"], 20.0), 1e9))


def _pt(tc, windows, tau):
    cert = Certificate("delay-loop", Status.CERTIFIED, -1e-3, "hand-made")
    return DesignRecord("artificial-delay", "synth", {"tau_a": tau, "tau_s": 0.25, "tau_c": tc},
                        {"tau_max": tau, "spectral_abscissa": -1e-3}, cert,
                        {"role": "max-known-delay", "sweep_value": tc, "windows": windows})


def test_fig3_14_procedure_failures_are_not_drawn_as_zero_delay():
    pts = [_pt(0.4, [[0.0125, 0.5, 0.51]], 0.5), _pt(0.7, [[0.6, 0.8, 0.81]], 0.8)]
    d = ch3_figures.procedure_data(pts)
    assert d["x"].tolist() == [0.4, 0.7] and d["y"][0] == 0.5 and np.isnan(d["y"][1])
    assert d["fails_at_once"].tolist() == [0.7]


def test_nelder_mead_trace_has_every_iteration_and_the_roots_figure_shows_an_intermediate_state():
    from synth.design.delay import runner as R
    from synth.design.delay.stages import design_at_delays

    pr = load_problem(ROOT / "problems" / "ex3_4.toml")
    opts = R._options(pr)
    c0 = R.start_controller(pr.plant, opts["family"], order=opts["order"], biproper=opts["biproper"],
                            gains=opts["start_gains"] or None)
    rec, hist = design_at_delays(pr, opts, c0, method="nelder-mead")
    # one row per simplex iteration (plus the start), monotone best-so-far
    assert len(hist["rightmost"]) == rec.info["iterations"] + 1 > 50
    a = np.asarray(hist["abscissa"])
    assert np.all(np.diff(a) <= 1e-12)
    res = ExampleResult("ex3_4", designs=[rec], artifacts={"histories": {"design": hist}}, problem=pr)
    data = ch3_figures.roots_data(res)
    start, mid, final = (data[k][1] for k in ("start", "during", "final"))
    assert start < mid < final
    # the intermediate roots are neither the start's nor the final ones
    rightmost = {k: float(np.max(data[k][0][:, 0])) for k in data}
    assert rightmost["final"] < rightmost["during"] < rightmost["start"]
    assert abs(rightmost["during"] - rightmost["final"]) > 1e-3


def test_stabilize_count_stops_at_the_first_iterate_in_the_left_half_plane():
    from synth.design.delay import runner as R
    from synth.design.delay.stages import stabilize_count

    pr = load_problem(ROOT / "problems" / "ex3_6.toml")
    opts = R._options(pr)
    c0 = R.start_controller(pr.plant, opts["family"], order=opts["order"], biproper=opts["biproper"],
                            gains=opts["start_gains"] or None)
    info, hist = stabilize_count(pr, opts, c0)
    a = np.asarray(hist["abscissa"])
    # the count is the thesis's: every earlier iterate is in the closed right half-plane, the last one is not
    assert info["stabilize_iterations"] == len(a) - 1 and a[-1] < 0 and np.all(a[:-1] >= 0)
    assert info["stabilize_certificate"] == "certified" and info["stabilize_abscissa"] < 0
