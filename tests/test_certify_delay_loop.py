"""certify_delay_loop against Lambert W; honest INACCURATE/FAILED; a broken root locator is caught."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import lambertw

import synth.verify.certify as certify_mod
from synth import DelaySystem, rightmost_roots
from synth.errors import DimensionError, InvalidValueError
from synth.verify import Certificate, Status, certify_delay_loop, ray_delay_margin


def lambert_abscissa(a, b, tau, branches=range(-3, 4)):
    """x' = a x + b x(t - tau): roots a + W_k(b tau e^{-a tau}) / tau; the abscissa is branch 0."""
    return max((a + lambertw(b * tau * np.exp(-a * tau), k) / tau).real for k in branches)


@pytest.mark.parametrize("a, b, tau", [(0.0, -1.0, 1.0), (2.0, -2.1, 0.3), (2.0, -2.1, 0.6), (-1.0, 0.5, 2.0)])
def test_scalar_against_lambert_w(a, b, tau):
    c = certify_delay_loop(DelaySystem([[a]], [([[b]], tau)]))
    assert c.status is Status.CERTIFIED, c.message
    assert_allclose(c.value, lambert_abscissa(a, b, tau), atol=1e-9)
    assert c.figures["stable"] is (c.value < 0)
    assert Certificate.from_json(c.to_json()) == c


def test_decay_verdict_and_ode():
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])           # abscissa -0.3181
    assert certify_delay_loop(s, decay=0.3).figures["stable"] is True
    assert certify_delay_loop(s, decay=0.35).figures["stable"] is False
    ode = certify_delay_loop(DelaySystem([[-1.0, 5.0], [0.0, -2.0]]))
    assert ode.certified and ode.value == pytest.approx(-1.0, abs=1e-12)


def test_marginal_is_not_certified():
    c = certify_delay_loop(DelaySystem([[0.0]]))           # root at 0: abscissa 0 is within eps of -decay
    assert c.status is Status.INACCURATE and "marginal" in c.message


def test_count_budget_gives_honest_inaccurate():
    c = certify_delay_loop(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), max_points=100)
    assert c.status is Status.INACCURATE and "max_points" in c.message
    # the smaller rectangle of Re >= 0 still fits the budget: the verdict comes from that third count
    assert c.figures["count_at_decay"] == 0 and c.figures["stable"] is True
    tiny = certify_delay_loop(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), max_points=100, decay=0.3)
    assert tiny.status is Status.INACCURATE


def test_broken_root_locator_is_caught(monkeypatch):
    """Mutation: a one-degree-too-low collocation (fixed N = 2) misplaces the abscissa; the counts notice."""
    s = DelaySystem([[2.0]], [([[-2.1]], 0.6)])
    good = certify_delay_loop(s)
    monkeypatch.setattr(certify_mod, "rightmost_roots",
                        lambda system, count, certify: rightmost_roots(system, count, degree=2, certify=False))
    bad = certify_delay_loop(s)
    assert good.certified and not bad.certified
    assert abs(bad.figures["abscissa"] - good.value) > 1e-3      # the misplaced estimate ...
    assert bad.value is None and "withheld" in bad.message        # ... is not passed on as the value
    lo, hi = bad.figures["abscissa_bracket"]
    assert (lo is None or lo <= good.value) and (hi is None or good.value <= hi) and (lo, hi) != (None, None)


def test_missed_rightmost_pair_is_caught(monkeypatch):
    """Mutation: a locator that skips the rightmost pair returns genuine roots; only the count above sees it."""
    import dataclasses

    def skipping(system, count, certify):
        r = rightmost_roots(system, count + 2, certify=False)
        return dataclasses.replace(r, roots=r.roots[2:], residuals=r.residuals[2:])

    monkeypatch.setattr(certify_mod, "rightmost_roots", skipping)
    c = certify_delay_loop(DelaySystem([[0.0]], [([[-1.0]], 1.0)]))   # pairs -0.318 +- 1.337j, -2.062 +- 7.589j
    assert c.status is Status.INACCURATE and c.figures["count_above"] == 2
    assert c.figures["stable"] is True          # the verdict still follows from the count at -decay
    # the located -2.062 is 6x too far left: withheld; the counts bracket the true -0.3181 in [-2.062, 0]
    assert c.value is None
    lo, hi = c.figures["abscissa_bracket"]
    assert_allclose(lo, -2.0623, atol=1e-4)
    assert hi == 0.0 and lo < lambert_abscissa(0.0, -1.0, 1.0) < hi


@pytest.mark.slow
def test_spurious_high_gain_root_is_withheld():
    """An artificial-delay loop with a_c = -1.2e5 (three delays, so no 2 x 2 root box applies): the
    collocation's rightmost pair 23.016 +- 72.1j is spurious (Newton did not converge; no root in
    Re >= 23.016), the true abscissa is 17.418 (a root with sigma_min(Delta) = 5e-16), 32 % left of it.
    The certificate used to carry 23.016 as its value (~13 s)."""
    a, ac, bc = 1.5162758418703166, -123852.73796890062, -1256.1856955876517
    ta, ts, tc = 0.502488454099826, 0.27846122055417355, 0.5063921919029565
    s = DelaySystem([[a, 0.0], [0.0, 0.0]], [([[0.0, 1.0], [0.0, 0.0]], ta), ([[0.0, 0.0], [0.0, ac]], tc),
                                            ([[0.0, 0.0], [bc, 0.0]], ts)])
    z = 17.41796194442393 + 5.5905486231468196j
    assert np.linalg.svd(s.char_matrix(z), compute_uv=False)[-1] < 1e-12     # a genuine root, right of 0
    c = certify_delay_loop(s)
    assert c.status is Status.INACCURATE and c.figures["count_below"] == 0
    assert c.value is None and c.figures["abscissa"] > 23.0
    lo, hi = c.figures["abscissa_bracket"]
    assert lo is None and z.real < hi < c.figures["abscissa"]


def test_bad_inputs():
    with pytest.raises(DimensionError, match="A0 must have at least one row"):  # rejected when built
        certify_delay_loop(DelaySystem(np.zeros((0, 0))))
    with pytest.raises(InvalidValueError, match="decay"):
        certify_delay_loop(DelaySystem([[-1.0]]), decay=-1.0)
    with pytest.raises(InvalidValueError, match="system must be"):
        certify_delay_loop(np.eye(2))
    with pytest.raises(InvalidValueError, match="A0 has entries of magnitude"):  # rejected when built
        certify_delay_loop(DelaySystem([[1e200]], [([[1e200]], 1.0)]))


def test_ray_success_needs_a_check():
    """A family that jumps at s = 1 (no root on the axis there): bisection converges, the check refuses."""
    jump = lambda s: DelaySystem([[-1.0 if s < 1.0 else 1.0]])
    r = ray_delay_margin(jump, s_max=2.0)
    assert_allclose(r.tau, 1.0, rtol=1e-9)
    assert not r.success and "axis_residual" in r.message
    smooth = ray_delay_margin(lambda s: DelaySystem([[s - 1.0]]), s_max=2.0)
    assert smooth.success and smooth.scale == pytest.approx(1.0, rel=1e-9)
