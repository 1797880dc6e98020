"""certify_delay_margin and analyze_delay_system: analytic margins, disagreement and instability at 0."""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import DelaySystem
from synth.verify import Status, analyze_delay_system, certify_delay_margin


@pytest.mark.parametrize("a, b, tau", [(2.0, -2.1, 1.0), (2.0, -2.1, 0.25), (-1.0, -3.0, 2.0)])
def test_single_delay_margin_is_analytic(a, b, tau):
    c = certify_delay_margin(DelaySystem([[a]], [([[b]], tau)]))
    want = np.arccos(-a / b) / np.sqrt(b * b - a * a) / tau
    assert c.status is Status.CERTIFIED, c.message
    assert_allclose(c.value, want, rtol=1e-10)
    assert c.figures["count_below"] == 0 and c.figures["count_above"] == 2
    assert_allclose(c.figures["delays_at_margin"], [want * tau], rtol=1e-10)


def test_two_delay_scalar_commensurate_margin():
    """x' = -x - 2 x(t - s) + 0.5 x(t - 0.3 s): windows + counts vs tracking."""
    sys_ = DelaySystem([[-1.0]], [([[-2.0]], 1.0), ([[0.5]], 0.3)])
    c = certify_delay_margin(sys_, s_max=10.0)
    t = certify_delay_margin(sys_, s_max=10.0, track=True)
    assert c.certified and t.certified, (c.message, t.message)
    assert_allclose(c.value, t.value, rtol=1e-9)
    assert t.figures["methods"] == ["windows", "ray"]


def test_unstable_at_zero_and_never_lost():
    bad = certify_delay_margin(DelaySystem([[1.0]], [([[0.5]], 1.0)]))
    # x' = x + 0.5 x(t - s): a + b = 1.5 > 0, so no margin: s* = 0 is a decided fact, not a failure
    assert bad.status is Status.CERTIFIED and bad.value == 0.0 and "unstable at s = 0" in bad.message
    marginal = certify_delay_margin(DelaySystem([[1.0]], [([[-1.0]], 1.0)]))   # a + b = 0: root at 0 for all s
    assert marginal.status is Status.FAILED and "marginal at s = 0" in marginal.message
    inf = certify_delay_margin(DelaySystem([[-2.0]], [([[1.0]], 1.0)]))
    assert inf.certified and inf.value == np.inf


def test_analyze_json_round_trip():
    r = analyze_delay_system(DelaySystem([[0.0, 1.0], [-4.0, 0.05]], [([[0.0, 0.0], [0.5, 0.0]], 1.0)]), s_max=4.0)
    data = json.loads(json.dumps(r.to_json()))
    wins = data["stability_windows"]["windows"]
    assert len(wins) == 2 and wins[0][0] > 0                # unstable without delay, two windows on [0, 4]
    assert wins[0][0] < 1.0 < wins[0][1]                     # s = 1 (the system itself) lies in the first
    assert data["abscissa"]["status"] == "certified" and data["abscissa"]["value"] < 0
    assert data["delay_margin"]["status"] == "certified"    # no margin: unstable at s = 0 (decided)
    assert data["delay_margin"]["value"] == 0.0
