"""Chapter 2 beyond the thesis: the "max-uncertainty" objective on plants with uncertainty in A and B, any n, m."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from synth import StaticGain, UncertainPlant, uncertain_closed_loop
from synth.design.uncertain import TolerableBoundResult, maximize_tolerable_bound
from synth.design.uncertain.runner import run
from synth.errors import InvalidValueError
from synth.problems import load_problem

ROOT = Path(__file__).resolve().parents[1]

# x1' = x1 + (1 + r) u1, x2' = 2 x2 + u2, x3' = (-1 + r) x3.  Hand analysis (not Lemma 2.1): x3 is
# uncontrollable with eigenvalue -1 + r, so every closed loop loses stability exactly at r = 1; at r = -1
# the row x1' = x1 receives no input, so +1 is an eigenvalue whatever the controller.  Hence no
# controller tolerates |r| < R for R > 1, and every design's r_max is exactly 1.
DIAG = UncertainPlant(A=np.diag([1.0, 2.0, -1.0]), B=[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]],
                      dA=np.diag([0.0, 0.0, 1.0]), dB=[[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])


def _scan_abscissa(plant, controller, rs):
    M0, M1 = uncertain_closed_loop(plant, controller)
    return np.array([np.max(np.linalg.eigvals(M0 + r * M1).real) for r in rs])


def test_static_max_uncertainty_against_hand_analysis():
    res = maximize_tolerable_bound(DIAG, 0, static_starts=1, static_maxfev=300, k_max=100.0)
    assert isinstance(res, TolerableBoundResult) and res.certified and res.certificate.kind == "uncertain-interval"
    assert abs(res.r_max - 1.0) < 1e-9                        # the uncontrollable mode crosses at r = 1
    assert 0.99 < res.symmetric_bound <= 1.0
    inside = np.linspace(res.r_min, res.r_max, 202)[1:-1]       # brute force, independent of Lemma 2.1
    assert np.all(_scan_abscissa(DIAG, res.controller, inside) < 0)
    assert _scan_abscissa(DIAG, res.controller, [res.r_min * 1.001, 1.001]).min() > 0


def test_dynamic_max_uncertainty_mimo_respects_the_structural_limit():
    static = maximize_tolerable_bound(DIAG, 0, static_starts=1, static_maxfev=300, k_max=100.0)
    res = maximize_tolerable_bound(DIAG, 1, starts=0, initial=[static.controller], p_max=100.0, ladder=(),
                                   max_rounds=3)
    assert res.order == 1 and res.controller.order == 1 and res.controller.m == 2 and res.controller.n == 3
    assert res.certified and res.symmetric_bound <= 1.0 + 1e-9   # x3 is uncontrollable: nothing beats 1
    assert res.symmetric_bound >= static.symmetric_bound * (1 - 1e-6)  # the static gain was a start
    inside = np.linspace(res.r_min, res.r_max, 202)[1:-1]
    assert np.all(_scan_abscissa(DIAG, res.controller, inside) < 0)


def test_max_uncertainty_bad_input_and_failure():
    with pytest.raises(InvalidValueError, match="plant must be a synth.UncertainPlant"):
        maximize_tolerable_bound("plant", 1)
    with pytest.raises(InvalidValueError, match="order must be an integer >= 0"):
        maximize_tolerable_bound(DIAG, -1)
    with pytest.raises(InvalidValueError, match="order must be an integer >= 0"):
        maximize_tolerable_bound(DIAG, True)
    # x' = x + r u: no control at r = 0, so nothing stabilizes: a FAILED result, not a number
    res = maximize_tolerable_bound(UncertainPlant(A=[[1.0]], B=[[0.0]], dB=[[1.0]]), 0, static_starts=1,
                                   static_maxfev=50)
    assert res.status.value == "failed" and res.controller is None and res.certificate is None
    assert res.symmetric_bound == 0.0 and not res.certified


def test_problem_with_uncertainty_in_a_and_b_end_to_end():
    pr = load_problem(ROOT / "problems" / "unc_ab_3x2.toml")
    assert pr.plant.n == 3 and pr.plant.m == 2 and np.any(pr.plant.dA) and np.any(pr.plant.dB) and not pr.thesis
    quick = dataclasses.replace(pr, synthesis=dict(pr.synthesis, static_starts=1, static_maxfev=150, max_rounds=2,
                                                   rounding_samples=5))
    res = run(quick)
    roles = {d.info["role"] for d in res.designs}
    assert roles == {"best-static", "quadratic", "dynamic"}        # no thesis table: no thesis-printed records
    for d in res.designs:
        js = d.to_json()
        json.dumps(js, allow_nan=False)
        assert js["certificate"]["status"] in ("certified", "inaccurate")
        assert js["verified"] == (js["certificate"]["status"] == "certified")
        assert d.values["r_max"] is not None and d.values["r_max"] < 1.0   # B(r) = (1 - r) B vanishes at r = 1
    assert "static_limit" not in res.facts and "algorithm21" not in res.facts   # single-input / class (2.4) only
    json.dumps(res.facts, allow_nan=False)


@pytest.mark.slow
def test_unc_ab_3x2_runs_in_synth_solve(tmp_path):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "synth", "solve", str(ROOT / "problems" / "unc_ab_3x2.toml")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode in (0, 2), out.stderr


def test_search_bound_is_the_verified_bound():
    """The search objective's interval must be the verified one (same Lemma 2.1 functions), checked by a scan."""
    from synth.design.uncertain.common import quick_bound, verified_bound

    plant = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]], dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])
    from scipy.signal import place_poles

    K0 = -place_poles(plant.A, plant.B, [-1.0, -2.0, -3.0]).gain_matrix
    rng = np.random.default_rng(3)
    seen = 0
    for _ in range(40):
        ctrl = StaticGain(K0 + rng.normal(scale=0.5, size=K0.shape))
        q, v = quick_bound(plant, ctrl), verified_bound(plant, ctrl)
        assert (q is None) == (v is None)
        if v is None:
            continue
        seen += 1
        np.testing.assert_allclose(q, v, rtol=1e-9)
        for end in v:
            if np.isfinite(end):   # brute force: stable just inside, unstable just outside
                assert _scan_abscissa(plant, ctrl, [end * 0.999])[0] < 0 < _scan_abscissa(plant, ctrl, [end * 1.001])[0]
    assert seen >= 10
    with pytest.raises(ValueError):        # a non-finite closed loop is an error for reported numbers
        verified_bound(plant, StaticGain([[np.nan, 0.0, 0.0]]))
