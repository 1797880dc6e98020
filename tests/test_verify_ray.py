"""ray_delay_margin: single-delay agreement, commensurate two-delay oracle, switches, errors."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

import synth
from synth import DelaySystem
from synth.errors import InvalidValueError, NotHurwitzError
from synth.verify import delay_margin, ray_delay_margin


def test_single_delay_matches_delay_margin():
    rng = np.random.default_rng(31)
    found = 0
    while found < 4:
        n = 1 + found % 3
        A, Ad = rng.standard_normal((n, n)), rng.standard_normal((n, n))
        if np.max(np.linalg.eigvals(A + Ad).real) >= 0:
            continue
        ref = delay_margin(A, Ad)
        if not np.isfinite(ref.tau) or ref.tau > 4.0:
            continue
        found += 1
        r = ray_delay_margin(lambda s: DelaySystem(A, [(Ad, s)]), s_max=5.0)
        assert r.success and r.method == "ray"
        assert_allclose(r.tau, ref.tau, rtol=1e-9)
        assert_allclose(r.omega, ref.omega, rtol=1e-8)


def commensurate_oracle(a0, a1, a2, n_grid=4001):
    """x' = a0 x + a1 x(t - s) + a2 x(t - 2 s): z = e^{-j w s} solves a2 z^2 + a1 z + a0 - j w = 0."""
    def zk(w, k):
        z = np.roots([a2, a1, a0 - 1j * w])
        return z[np.argsort(np.abs(z))][k]

    best = np.inf
    W = np.linspace(1e-6, abs(a0) + abs(a1) + abs(a2) + 1.0, n_grid)
    for k in range(2):
        F = np.array([abs(zk(w, k)) - 1.0 for w in W])
        for i in np.nonzero(F[:-1] * F[1:] < 0)[0]:
            wc = brentq(lambda w: abs(zk(w, k)) - 1.0, W[i], W[i + 1], xtol=1e-15)
            best = min(best, (-np.angle(zk(wc, k))) % (2 * np.pi) / wc)
    return best


@pytest.mark.parametrize("a0, a1, a2", [(-1.0, -2.0, 0.5), (0.5, -1.5, -0.3), (1.0, -0.6, -1.2)])
def test_two_delay_scalar_commensurate(a0, a1, a2):
    r = ray_delay_margin(lambda s: DelaySystem([[a0]], [([[a1]], s), ([[a2]], 2 * s)]), s_max=10.0)
    assert_allclose(r.tau, commensurate_oracle(a0, a1, a2), rtol=1e-9)
    lam = 1j * r.omega
    assert abs(lam - a0 - a1 * np.exp(-lam * r.tau) - a2 * np.exp(-2 * lam * r.tau)) < 1e-10


def test_first_loss_with_switches():
    """A0(s) = g(s) +- j with g = (s-1)(s-2)(s-3): lost at 1, regained at 2, lost at 3."""
    g = lambda s: (s - 1) * (s - 2) * (s - 3)
    pair = lambda s: DelaySystem([[g(s), 1.0], [-1.0, g(s)]], [(np.zeros((2, 2)), 1.0)])
    r = ray_delay_margin(pair, s_max=4.0)
    assert_allclose([r.tau, r.omega], [1.0, 1.0], rtol=1e-10)
    real = lambda s: DelaySystem([[g(s)]])  # ODE family, real root through 0 (bisection path)
    r = ray_delay_margin(real, s_max=4.0)
    assert_allclose(r.tau, 1.0, rtol=1e-10)
    assert "bisection" in r.message
    # starting inside the second stable window, the first loss is at 3
    r = ray_delay_margin(lambda s: real(2.2 + s), s_max=2.0)
    assert_allclose(r.tau, 0.8, rtol=1e-9)


def test_artificial_delay_controller_fixed_tau_c():
    """Loop delays tau_a = tau_s = s while the controller delay tau_c = 0.2 is held fixed."""
    c = synth.ArtificialDelayController.scalar(a_c=-2.0, b_c=-3.0, tau_c=0.2)
    base = synth.DelayedFeedbackPlant.scalar(a=1.0, b=1.0)
    fam = lambda s: synth.delay_closed_loop(base.with_delays(tau_a=s, tau_s=s), c)
    r = ray_delay_margin(fam, s_max=1.0)
    assert r.success and 0.0 < r.tau < 1.0
    sys_ = fam(r.tau)
    assert np.linalg.svd(sys_.char_matrix(1j * r.omega), compute_uv=False)[-1] < 1e-9
    assert synth.spectral_abscissa(fam(0.98 * r.tau)) < 0 < synth.spectral_abscissa(fam(1.02 * r.tau))


def test_stable_up_to_s_max():
    r = ray_delay_margin(lambda s: DelaySystem([[-2.0]], [([[1.0]], s)]), s_max=3.0)
    assert r.tau == np.inf and np.isnan(r.omega) and r.success
    assert r.message == "stable up to s_max = 3"


def test_rejected_inputs():
    fam = lambda s: DelaySystem([[2.0]], [([[-2.1]], s)])
    with pytest.raises(NotHurwitzError, match="family\\(0\\) must be stable"):
        ray_delay_margin(lambda s: DelaySystem([[1.0]], [([[-0.5]], s)]), s_max=1.0)
    with pytest.raises(InvalidValueError, match="s_max must be positive"):
        ray_delay_margin(fam, s_max=0.0)
    with pytest.raises(InvalidValueError, match="s_max must be a finite"):
        ray_delay_margin(fam, s_max=np.inf)
    with pytest.raises(InvalidValueError, match="must return a synth.DelaySystem"):
        ray_delay_margin(lambda s: np.eye(1), s_max=1.0)
    with pytest.raises(InvalidValueError, match="min_steps must be an integer"):
        ray_delay_margin(fam, s_max=1.0, min_steps=1)
    with pytest.raises(InvalidValueError, match="family must be a callable"):
        ray_delay_margin(3.0, s_max=1.0)


def test_short_instability_window_not_skipped():
    """Unstable only on (0.1, 0.3) of a ray to s_max = 50: the first loss is still found."""
    g = lambda s: (s - 0.1) * (s - 0.3) * (s - 30.0)
    fam = lambda s: DelaySystem([[g(s), 2.0], [-2.0, g(s)]], [(np.zeros((2, 2)), 1.0)])
    r = ray_delay_margin(fam, s_max=50.0)
    assert_allclose([r.tau, r.omega], [0.1, 2.0], rtol=1e-9)


def test_newton_leaving_the_family_domain_is_a_failed_refinement_not_a_crash():
    """Regression (Ex 3.6 delay margin): Newton on (omega, s) stepped to s < 0, where the family raises."""
    from synth.errors import InvalidValueError
    from synth.verify._crossing import refine_crossing

    def delta(lam, s):
        if s < 0:
            raise InvalidValueError("delay scale must be non-negative")
        e = np.exp(-lam * s)
        return np.array([[lam + 2 * e]]), np.array([[1 - 2 * s * e]]), np.array([[-2 * lam * e]])

    cp = refine_crossing(delta, 5.0, 1e-3)  # far start: the first steps leave s >= 0
    assert not cp.converged or cp.p >= 0
    assert np.isfinite(cp.omega)
