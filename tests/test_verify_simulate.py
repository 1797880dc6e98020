"""simulate: method-of-steps exact solution, expm, Lambert W growth rates, chapter-2 loops."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import lambertw

import synth
from synth import DelaySystem
from synth.errors import DimensionError, InvalidValueError
from synth.verify import SimulationResult, simulate, tolerable_bound
from synth.verify.simulate import growth_rate


def needs_jitcdde():
    pytest.importorskip("jitcdde", reason="delay-system simulation needs jitcdde (pyproject dependency)")


def method_of_steps(t):
    """x' = -x(t - 1), x = 1 on [-1, 0]: exact piecewise polynomial on [0, 3]."""
    t = np.asarray(t, dtype=float)
    u = t - 1.0
    p3 = -0.5 - ((u**3 / 6 - u**2 + 1.5 * u) - 2.0 / 3.0)
    return np.where(t <= 1, 1 - t, np.where(t <= 2, t**2 / 2 - 2 * t + 1.5, p3))


def test_method_of_steps_exact():
    needs_jitcdde()
    res = simulate(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), t_final=3.0, n_points=301, history=1.0)
    assert isinstance(res, SimulationResult) and res.backend == "jitcdde" and res.success
    assert_allclose(res.x[:, 0], method_of_steps(res.t), rtol=0, atol=1e-7)
    assert_allclose(res.x[-1, 0], -1.0 / 6.0, atol=1e-8)


def test_tolerance_convergence():
    needs_jitcdde()
    sys_ = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    errs = [np.abs(simulate(sys_, t_final=3.0, n_points=61, rtol=tol, atol=tol * 1e-3).x[:, 0]
                   - method_of_steps(np.linspace(0, 3, 61))).max() for tol in (1e-4, 1e-8)]
    assert errs[1] < errs[0] / 100


@pytest.mark.parametrize("a, b, tau", [(2.0, -2.1, 0.4), (2.0, -2.1, 0.6)])
def test_growth_rate_matches_lambert_w(a, b, tau):
    """Example 3.1 below and above its delay margin 0.4839."""
    needs_jitcdde()
    lam = a + lambertw(b * tau * np.exp(-a * tau), 0) / tau
    res = simulate(DelaySystem([[a]], [([[b]], tau)]), t_final=40.0, n_points=2001)
    assert_allclose(res.growth_rate, lam.real, atol=0.02)
    assert res.stable == (lam.real < 0)


def test_ode_expm():
    M = np.array([[-0.1, 1.0], [-1.0, -0.1]])
    res = simulate(M, t_final=5.0, n_points=51, history=[1.0, 0.0])
    t = res.t
    want = np.exp(-0.1 * t)[:, None] * np.column_stack([np.cos(t), -np.sin(t)])
    assert res.backend == "expm"
    assert_allclose(res.x, want, rtol=0, atol=1e-12)
    assert_allclose(res.growth_rate, -0.1, atol=0.01)
    ode = simulate(DelaySystem(M), t_final=5.0, n_points=51, history=[1.0, 0.0])
    assert ode.backend == "expm"
    assert_allclose(ode.x, res.x, atol=1e-14)


def test_chapter2_loop_agrees_with_lemma21():
    p = synth.UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    c = synth.DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]], Cc=[[0.8173]],
                                Dc=[[-40.8416, 51.1517]])
    M0, M1 = synth.uncertain_closed_loop(p, c)
    r_min, r_max = tolerable_bound(M0, M1)
    for r, stable in ((0.95 * r_min, True), (0.95 * r_max, True), (1.1 * r_max, False), (1.1 * r_min, False)):
        res = simulate(M0 + r * M1, t_final=200.0, n_points=4001)
        assert res.stable == stable, r


def test_growth_rate_helper():
    t = np.linspace(0, 10, 501)
    assert_allclose(growth_rate(t, np.exp(0.2 * t)), 0.2, rtol=1e-10)
    assert growth_rate(t, np.zeros((t.size, 2))) == -np.inf


def test_rejected_inputs():
    sys_ = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    with pytest.raises(InvalidValueError, match="t_final must be positive"):
        simulate(sys_, t_final=0.0)
    with pytest.raises(InvalidValueError, match="t_final must be a finite"):
        simulate(sys_, t_final=np.nan)
    with pytest.raises(DimensionError, match="history has the wrong length; expected 1 instead of 2"):
        simulate(sys_, t_final=1.0, history=[1.0, 2.0])
    with pytest.raises(InvalidValueError, match="vector history contains NaN"):
        simulate(sys_, t_final=1.0, history=[np.nan])
    with pytest.raises(DimensionError, match="system must be square"):
        simulate(np.ones((2, 3)), t_final=1.0)
    with pytest.raises(InvalidValueError, match="n_points must be an integer >= 3"):
        simulate(sys_, t_final=1.0, n_points=2)


def test_two_delay_growth_matches_spectrum():
    """Independent of synth.spectrum's numerics: envelope growth vs collocation abscissa."""
    needs_jitcdde()
    sys_ = DelaySystem([[0.0, 1.0], [-1.0, -0.2]], [([[0, 0], [-0.5, 0]], 0.7), ([[0, 0], [0, -0.1]], 1.3)])
    res = simulate(sys_, t_final=30.0, n_points=301)
    assert_allclose(res.growth_rate, synth.spectral_abscissa(sys_), atol=0.005)
    assert not res.stable
