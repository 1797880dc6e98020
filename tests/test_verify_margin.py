"""delay_margin: analytic scalar values, fst vs exact, Lambert W and spectrum oracles."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import lambertw

import synth
from synth.errors import DimensionError, InvalidValueError, NotHurwitzError
from synth.verify import DelayMarginResult, delay_margin

METHODS = ("exact", "fst")


def analytic(a, b):
    """x' = a x + b x(t - tau), a + b < 0: tau* = arccos(-a/b) / sqrt(b^2 - a^2) if |b| > |a|."""
    if abs(b) <= abs(a):
        return np.inf
    return np.arccos(-a / b) / np.sqrt(b * b - a * a)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("a, b", [(2.0, -2.1), (0.0, -1.0), (-1.0, -3.0), (1.0, -5.0), (-0.5, -0.6),
                                  (-2.0, 1.0), (-2.0, -1.5), (-1.0, 0.999)])
def test_scalar_analytic(a, b, method):
    r = delay_margin([[a]], [[b]], method=method)
    want = analytic(a, b)
    assert isinstance(r, DelayMarginResult) and r.success and r.method == method
    if np.isinf(want):
        assert r.tau == np.inf and np.isnan(r.omega) and r.crossings == ()
    else:
        assert_allclose(r.tau, want, rtol=1e-12)
        assert_allclose(r.omega, np.sqrt(b * b - a * a), rtol=1e-12)
        # Lambert W oracle: the principal branch root is on the imaginary axis at tau*
        lam = a + lambertw(b * r.tau * np.exp(-a * r.tau), 0) / r.tau
        assert_allclose(lam.real, 0.0, atol=1e-10)
        assert_allclose(abs(lam.imag), r.omega, rtol=1e-10)
    assert float(r) == r.tau


def test_thesis_example_31():
    """x' = 2 x - 2.1 x(t - tau): thesis (FST) prints 0.4839; the static bound is 1/a = 0.5."""
    for m in METHODS:
        r = delay_margin([[2.0]], [[-2.1]], method=m)
        assert_allclose(r.tau, 0.4839, atol=5e-5)
        assert r.tau < 0.5


def stable_pairs(rng, n, count):
    out = []
    while len(out) < count:
        A, Ad = rng.standard_normal((n, n)), rng.standard_normal((n, n))
        if np.max(np.linalg.eigvals(A + Ad).real) < 0:
            out.append((A, Ad))
    return out


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_methods_agree_random(n):
    rng = np.random.default_rng(2024 + n)
    for A, Ad in stable_pairs(rng, n, 4):
        ex = delay_margin(A, Ad, method="exact")
        fs = delay_margin(A, Ad, method="fst")
        assert ex.success and fs.success
        assert len(ex.crossings) == len(fs.crossings)
        assert_allclose(np.array(ex.crossings).reshape(-1, 2), np.array(fs.crossings).reshape(-1, 2),
                        rtol=1e-9)


def test_rank_deficient_delay_matrix():
    rng = np.random.default_rng(5)
    for A, _ in stable_pairs(rng, 3, 3):
        Ad = -np.outer(rng.standard_normal(3), rng.standard_normal(3))  # rank 1
        if np.max(np.linalg.eigvals(A + Ad).real) >= 0:
            continue
        ex, fs = delay_margin(A, Ad), delay_margin(A, Ad, method="fst")
        assert_allclose(ex.tau, fs.tau, rtol=1e-9)
    assert delay_margin(-np.eye(2), np.zeros((2, 2))).tau == np.inf
    assert delay_margin(-np.eye(2), np.zeros((2, 2)), method="fst").tau == np.inf


def test_root_on_axis_at_margin_spectrum_oracle():
    """Collocation spectrum (synth.spectrum): abscissa < 0 just before tau*, ~0 at tau*, > 0 after."""
    rng = np.random.default_rng(11)
    checked = 0
    for A, Ad in stable_pairs(rng, 2, 4):
        r = delay_margin(A, Ad)
        if not np.isfinite(r.tau):
            continue
        checked += 1
        alpha = [synth.spectral_abscissa(synth.DelaySystem(A, [(Ad, r.tau * f)])) for f in (0.99, 1.0, 1.01)]
        assert alpha[0] < 0 < alpha[2]
        assert_allclose(alpha[1], 0.0, atol=1e-8)
    assert checked >= 2


def test_crossings_are_sorted_and_on_axis():
    A = np.array([[0.0, 1.0], [-4.0, -0.5]])
    Ad = np.array([[0.0, 0.0], [-1.0, -0.3]])
    r = delay_margin(A, Ad)
    assert len(r.crossings) == 2
    taus = [t for t, _ in r.crossings]
    assert taus == sorted(taus) and r.tau == taus[0]
    for tau, w in r.crossings:
        D = 1j * w * np.eye(2) - A - Ad * np.exp(-1j * w * tau)
        assert np.linalg.svd(D, compute_uv=False)[-1] < 1e-10


def test_rejected_inputs():
    with pytest.raises(NotHurwitzError, match="A \\+ Ad must be Hurwitz"):
        delay_margin([[1.0]], [[-0.5]])
    with pytest.raises(DimensionError, match="same shape"):
        delay_margin(-np.eye(2), np.eye(3))
    with pytest.raises(DimensionError, match="Ad must be square"):
        delay_margin(-np.eye(2), np.ones((2, 3)))
    with pytest.raises(InvalidValueError, match="A contains NaN"):
        delay_margin([[np.nan]], [[0.0]])
    with pytest.raises(InvalidValueError, match="method must be one of"):
        delay_margin([[-1.0]], [[0.5]], method="lmi")
    with pytest.raises(InvalidValueError, match="n_grid must be an integer"):
        delay_margin([[-1.0]], [[0.5]], method="fst", n_grid=3)
    with pytest.raises(InvalidValueError, match="unit_tol must be positive"):
        delay_margin([[-1.0]], [[0.5]], unit_tol=-1.0)


@pytest.mark.parametrize("method", METHODS)
def test_decoupled_blocks_take_the_smaller_margin(method):
    """diag(a_i) + diag(b_i) x(t - tau): the margin is the smallest scalar margin."""
    a, b = np.array([-1.0, 2.0, 0.5]), np.array([0.0, -3.0, -4.0])
    r = delay_margin(np.diag(a), np.diag(b), method=method)
    scalar = sorted(analytic(ai, bi) for ai, bi in zip(a, b) if bi != 0.0)
    assert_allclose([t for t, _ in r.crossings], scalar, rtol=1e-12)
    assert_allclose(r.tau, scalar[0], rtol=1e-12)
