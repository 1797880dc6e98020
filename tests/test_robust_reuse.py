"""A certified box covers its sub-boxes: :func:`synth.verify.robust_region.sub_box_certificate` and its use
by the trade-off curves (the previous point's certificate covers the next point's start box, no new run).

Oracle: the closed form of the scalar loop ``x' = x - g x(t - tau)`` (stable iff ``g > 1`` and
``tau < arccos(1/g) / sqrt(g^2 - 1)``), and a fresh branch and bound on the sub-box.
"""

from __future__ import annotations

import math

import pytest

import synth
from synth.design import robust_region as D
from synth.errors import InvalidValueError
from synth.verify.certificate import Certificate, Status
from synth.verify.robust_family import AffineDelayFamily
from synth.verify.robust_region import certify_family_box, sub_box_certificate

FAM = AffineDelayFamily([[1.0]], [[0.0]], [([[-3.0]], [[-3.0]], 1.0)])  # g = 3 (1 + r)


def _tc(g):
    return math.acos(1.0 / g) / math.sqrt(g * g - 1.0)


@pytest.fixture(scope="module")
def box_cert():
    c = certify_family_box(FAM, (-0.1, 0.1), (0.0, 0.9 * _tc(3.3)), decay=0.05)
    assert c.certified
    return c


def test_sub_boxes_are_covered_and_agree_with_a_fresh_run(box_cert):
    t1 = box_cert.figures["box"]["t"][1]
    for r_range, t_range in (((-0.1, 0.1), (0.0, t1)), ((-0.05, 0.1), (0.0, 0.5 * t1)), ((0.0, 0.0), (0.1, 0.2))):
        c = sub_box_certificate(box_cert, r_range, t_range, 0.05)
        assert c is not None and c.status is Status.CERTIFIED and c.kind == "robust-region"
        assert c.figures["box"] == {"r": list(r_range), "t": list(t_range)}
        assert c.figures["contained_in"]["box"] == box_cert.figures["box"]
        assert c.value == pytest.approx(min(-r_range[0], r_range[1]))
        # the closed form (largest gain of the sub-box) and a fresh branch and bound agree
        assert t_range[1] < _tc(3.0 * (1.0 + r_range[1]))
        assert certify_family_box(FAM, r_range, t_range, decay=0.05).certified
    assert sub_box_certificate(box_cert, (-0.1, 0.1), (0.0, t1), 0.0).certified  # a smaller decay


@pytest.mark.parametrize("r_range, t_range, decay", [
    ((-0.1, 0.11), (0.0, 0.1), 0.05),   # r beyond the box
    ((-0.11, 0.1), (0.0, 0.1), 0.05),
    ((-0.1, 0.1), (0.0, 0.9), 0.05),    # t beyond the box
    ((-0.1, 0.1), (0.0, 0.1), 0.06),    # a larger decay than was proven
])
def test_a_box_not_inside_is_not_covered(box_cert, r_range, t_range, decay):
    assert sub_box_certificate(box_cert, r_range, t_range, decay) is None


def test_only_a_certified_robust_region_certificate_covers(box_cert):
    box = box_cert.figures["box"]
    for status in (Status.INACCURATE, Status.FAILED):
        c = Certificate("robust-region", status, 0.1, "not proven", dict(box_cert.figures))
        assert sub_box_certificate(c, (-0.05, 0.05), (0.0, 0.1), 0.0) is None
    other = Certificate("delay-loop", Status.CERTIFIED, -1.0, "a point", {"box": box, "decay": 0.05})
    assert sub_box_certificate(other, (-0.05, 0.05), (0.0, 0.1), 0.0) is None
    assert sub_box_certificate(None, (-0.05, 0.05), (0.0, 0.1), 0.0) is None


def test_tradeoff_reuses_the_previous_points_certificate(monkeypatch):
    """robust_tradeoff: the 0.1 point starts from the 0.3 point's R, whose box contains the new one: covered."""
    calls = []
    real = D.certify_family_box

    def spy(fam, r_range, t_range, **kw):
        calls.append((tuple(r_range), tuple(t_range)))
        return real(fam, r_range, t_range, **kw)

    monkeypatch.setattr(D, "certify_family_box", spy)
    p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    curve = D.robust_tradeoff(p, synth.StaticGain([[-2.0]]), [0.1, 0.3], tol=0.3, size_max=1.0)
    far, near = curve[1], curve[0]
    assert far.certified and near.certified and far.R > 0
    assert ((-far.R, far.R), (0.0, 0.1)) not in calls  # the start box of the 0.1 point was not run again
    assert near.R >= far.R
    cert = near.certificate
    if near.R == far.R:  # the bisection found nothing larger: the derived certificate is the result's
        assert "contained_in" in cert.figures
    # whatever certificate stands, the closed form (decay 0, so necessary) agrees: g = -k (1 + r) > 1 on
    # [-R, R], and tau_bar below the crossing delay of the largest gain
    k = -float(near.controller.K[0, 0])
    assert k * (1.0 - near.R) > 1.0 and 0.1 < _tc(k * (1.0 + near.R))


def test_start_design_must_be_of_the_start_controller():
    p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    d = D.maximize_robust_region(p, synth.StaticGain([[-2.0]]), tau_bar=0.2, tol=0.5, size_max=1.0)
    with pytest.raises(InvalidValueError, match="start_design must be a RobustRegionDesign of controller0"):
        D.maximize_robust_region(p, synth.StaticGain([[-2.5]]), tau_bar=0.1, tol=0.5, size_max=1.0,
                                 start_size=d.R, start_design=d)
    with pytest.raises(InvalidValueError, match="start_design"):
        D.maximize_robust_region(p, d.controller, tau_bar=0.1, tol=0.5, size_max=1.0, start_design="no")


def test_corners_false_keeps_the_verdict():
    """Without the first look at the corners the proof is the same: a box with an unstable corner
    (t beyond the crossing delay of the largest gain) is still not certified, a stable box still is."""
    tc = _tc(3.3)
    ok = certify_family_box(FAM, (-0.1, 0.1), (0.0, 0.9 * tc), decay=0.0, corners=False)
    assert ok.certified and ok.figures["corners"] == []
    with_corners = certify_family_box(FAM, (-0.1, 0.1), (0.0, 0.9 * tc), decay=0.0)
    assert with_corners.certified and len(with_corners.figures["corners"]) == 4
    bad = certify_family_box(FAM, (-0.1, 0.1), (0.0, 1.02 * tc), decay=0.0, corners=False, max_cells=20000)
    assert not bad.certified
    quick = certify_family_box(FAM, (-0.1, 0.1), (0.0, 1.02 * tc), decay=0.0)
    assert quick.status is Status.FAILED and quick.figures["counterexample"]["r"] == pytest.approx(0.1)


def test_monotone_lends_a_larger_points_controller_under_its_own_certificate(monkeypatch):
    """_monotone: the tau_bar = 0.3 point (R = 0.4) beats the 0.1 point (R = 0.2): the 0.1 point adopts its
    controller, covered by its certificate (no new branch and bound); the closed form agrees."""
    from synth.design import _robust_curve as C

    p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    k2, k3 = synth.StaticGain([[-2.0]]), synth.StaticGain([[-3.0]])
    big = synth.certify_robust_region(p, k2, 0.4, 0.3, decay=0.05)
    small = synth.certify_robust_region(p, k3, 0.2, 0.1, decay=0.05)
    assert big.certified and small.certified
    designs = [D.RobustRegionDesign(k3, 0.2, 0.1, 0.05, small, small.status, -0.1, 3, 0.0, "own"),
               D.RobustRegionDesign(k2, 0.4, 0.3, 0.05, big, big.status, -0.1, 5, 0.0, "own")]
    monkeypatch.setattr(C, "certify_family_box", lambda *a, **k: pytest.fail("a new branch and bound ran"))
    out = C._monotone(p, designs, 0.05, 200000)
    assert out[1] is designs[1]
    a = out[0]
    assert a.controller is k2 and a.R == 0.4 and a.tau_bar == 0.1 and a.certified
    assert a.certificate.figures["contained_in"]["box"] == big.figures["box"] and a.evaluations == 3
    g_lo, g_hi = 2.0 * (1 - 0.4), 2.0 * (1 + 0.4)  # x' = x - g x(t - tau), g = 2 (1 + r)
    assert g_lo > 1.0 and 0.1 < _tc(g_hi)
