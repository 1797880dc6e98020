"""Lemma 2.1 (tolerable_bound): thesis examples, brute-force scans, both methods."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import synth
from synth.errors import DimensionError, InvalidValueError, NotHurwitzError
from synth.verify import tolerable_bound
from synth.verify.lemma21 import bialternate_sum, crossing_candidates, kronecker_sum

METHODS = ("bialternate", "kronecker")


def abscissa(M):
    return float(np.max(np.linalg.eigvals(M).real))


def brute_force_side(M0, M1, sign, r_end, n_grid=1001, iters=60):
    """First r on [0, sign * r_end] where max Re eig(M0 + r M1) >= 0 (scan + bisection)."""
    grid = sign * np.linspace(0.0, r_end, n_grid)
    alphas = np.array([abscissa(M0 + r * M1) for r in grid])
    bad = np.nonzero(alphas >= 0)[0]
    if bad.size == 0:
        return sign * np.inf
    lo, hi = grid[bad[0] - 1], grid[bad[0]]
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if abscissa(M0 + mid * M1) >= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def ex21():
    p = synth.UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    c = synth.DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]], Cc=[[0.8173]],
                                Dc=[[-40.8416, 51.1517]])
    return synth.uncertain_closed_loop(p, c)


def ex22():
    p = synth.UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
    c = synth.DynamicController(Ac=[[-4.5957]], Bc=[[-1.4294, 9.9279]], Cc=[[5.9040]],
                                Dc=[[25.0799, -29.8277]])
    return synth.uncertain_closed_loop(p, c)


def ex23():
    p = synth.UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                             dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])
    c = synth.DynamicController(Ac=[[0.6120]], Bc=[[-1.3562, 0.8641, 0.8279]], Cc=[[0.3555]],
                                Dc=[[1.5051, 4.5800, -3.7494]])
    return synth.uncertain_closed_loop(p, c)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("loop, thesis", [(ex21, (-1.1709, 1.2655)), (ex22, (-1.1882, 1.1187))])
def test_thesis_examples_21_22(loop, thesis, method):
    M0, M1 = loop()
    r_min, r_max = tolerable_bound(M0, M1, method=method)
    assert_allclose([r_min, r_max], thesis, rtol=0, atol=5e-5)
    # brute-force oracle
    assert_allclose(r_max, brute_force_side(M0, M1, +1, 3.0), rtol=1e-9)
    assert_allclose(r_min, brute_force_side(M0, M1, -1, 3.0), rtol=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_example_23_rounding_zeros_are_not_crossings(method):
    """Printed controller (2.32): H has eigenvalues ~ -2e-11 that are rounding zeros.

    The thesis prints (-21.3666, 1.6698); with the printed controller the loop
    is stable for every r < 0 (scan to -1e6) and loses stability at r = 0.2408.
    """
    M0, M1 = ex23()
    r_min, r_max = tolerable_bound(M0, M1, method=method)
    assert r_min == -np.inf
    assert_allclose(r_max, brute_force_side(M0, M1, +1, 2.0), rtol=1e-9)
    assert_allclose(r_max, 0.24076, atol=1e-5)
    for r in -np.geomspace(1e-3, 1e6, 200):
        assert abscissa(M0 + r * M1) < 0
    assert abscissa(M0 + 1.6 * M1) > 0  # the thesis's r_max = 1.6698 is not tolerable


def random_pair(rng, n):
    M0 = rng.standard_normal((n, n))
    M0 -= (abscissa(M0) + rng.uniform(0.1, 1.0)) * np.eye(n)
    return M0, rng.standard_normal((n, n))


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_random_against_brute_force(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(3):
        M0, M1 = random_pair(rng, n)
        kr = tolerable_bound(M0, M1, method="kronecker")
        bi = tolerable_bound(M0, M1, method="bialternate")
        assert_allclose(bi, kr, rtol=1e-8)
        for sign, r in ((-1, bi[0]), (+1, bi[1])):
            r_end = 1.5 * abs(r) if np.isfinite(r) else 50.0
            assert_allclose(r, brute_force_side(M0, M1, sign, r_end), rtol=1e-8)


def test_real_crossing_and_pair_crossing():
    # real eigenvalue through 0 at r = 1 ; pair r - 2 +- j through the axis at r = 2
    M0 = np.array([[-1.0, 0, 0], [0, -2.0, 1.0], [0, -1.0, -2.0]])
    M1 = np.diag([1.0, 1.0, 1.0])
    for m in METHODS:
        assert_allclose(tolerable_bound(M0, M1, method=m), (-np.inf, 1.0), rtol=1e-12)
        assert_allclose(tolerable_bound(M0, M1 * np.array([0, 1, 1.0]), method=m), (-np.inf, 2.0),
                        rtol=1e-12)


def test_rank_one_uncertainty_one_side_infinite():
    # M0 + r e1 e1^T on a diagonal matrix: only r < 1 matters
    M0 = np.diag([-1.0, -2.0, -3.0, -4.0])
    M1 = np.zeros((4, 4))
    M1[0, 0] = 1.0
    for m in METHODS:
        assert tolerable_bound(M0, M1, method=m) == (-np.inf, 1.0)


def test_bialternate_sum_eigenvalues():
    rng = np.random.default_rng(7)
    A = rng.standard_normal((5, 5))
    mu = np.linalg.eigvals(A)
    want = np.array([mu[i] + mu[j] for i in range(5) for j in range(i + 1, 5)])
    got = np.linalg.eigvals(bialternate_sum(A))
    # match each wanted value to its nearest computed one
    dist = np.abs(want[:, None] - got[None, :])
    assert_allclose(dist.min(axis=1), 0.0, atol=1e-10)
    assert bialternate_sum(A).shape == (10, 10)
    assert kronecker_sum(A).shape == (25, 25)


def test_candidates_reject_unknown_method():
    with pytest.raises(InvalidValueError, match="method must be one of"):
        crossing_candidates(np.eye(2), np.eye(2), method="lyapunov")


def test_rejected_inputs():
    with pytest.raises(NotHurwitzError, match="M0 must be Hurwitz"):
        tolerable_bound([[1.0]], [[1.0]])
    with pytest.raises(NotHurwitzError, match="spectral abscissa"):
        tolerable_bound([[0.0, 1.0], [-1.0, 0.0]], np.eye(2))  # marginal: not Hurwitz
    with pytest.raises(DimensionError, match="same shape"):
        tolerable_bound(-np.eye(2), np.eye(3))
    with pytest.raises(DimensionError, match="M0 must be square"):
        tolerable_bound(np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(InvalidValueError, match="M1 contains NaN"):
        tolerable_bound(-np.eye(2), [[np.nan, 0], [0, 0]])
    with pytest.raises(InvalidValueError, match="M0 contains NaN or infinite"):
        tolerable_bound([[-np.inf]], [[1.0]])
    with pytest.raises(InvalidValueError, match="method must be one of"):
        tolerable_bound(-np.eye(2), np.eye(2), method="exact")
    with pytest.raises(InvalidValueError, match="zero_tol must be positive"):
        tolerable_bound(-np.eye(2), np.eye(2), zero_tol=0.0)


@pytest.mark.parametrize("n", [3, 4, 6])
def test_rank_one_random_against_brute_force(n):
    """Rank-one M1 = b k^T makes most test-matrix eigenvalues exactly zero (rounding zeros)."""
    rng = np.random.default_rng(300 + n)
    for _ in range(3):
        M0, _ = random_pair(rng, n)
        M1 = np.outer(rng.standard_normal(n), rng.standard_normal(n))
        bi = tolerable_bound(M0, M1)
        assert_allclose(tolerable_bound(M0, M1, method="kronecker"), bi, rtol=1e-8)
        for sign, r in ((-1, bi[0]), (+1, bi[1])):
            r_end = 1.5 * abs(r) if np.isfinite(r) else 50.0
            assert_allclose(r, brute_force_side(M0, M1, sign, r_end), rtol=1e-8)


def test_interval_reports_the_crossing_eigenvalue():
    from synth.verify import ToleranceInterval, tolerable_interval

    M0, M1 = ex21()
    iv = tolerable_interval(M0, M1)
    assert isinstance(iv, ToleranceInterval) and tuple(iv) == tolerable_bound(M0, M1)
    for r, mu in ((iv.r_min, iv.mu_min), (iv.r_max, iv.mu_max)):
        ev = np.linalg.eigvals(M0 + r * M1)
        assert_allclose(np.min(np.abs(ev - mu)), 0.0, atol=1e-9)
        assert_allclose(mu.real, 0.0, atol=1e-7)
    real = tolerable_interval(np.diag([-1.0, -2.0]), np.diag([1.0, 0.0]))
    assert_allclose(real.mu_max, 0.0, atol=1e-12)
    assert np.isnan(real.mu_min)
    assert real.candidates == (1.0, 3.0)


@pytest.mark.parametrize("spurious", [-4.33e8, -5e10, -2e12])
def test_a_rounding_zero_candidate_is_not_a_crossing(spurious):
    """Mutation input: a far candidate 1/lambda from a rounding zero that slipped past the zero filter.

    The printed Ex. 2.3 loop is Hurwitz for every r < 0 (scan in the test above); a far
    candidate used to pass the axis test, whose tolerance grows with ||M(r)|| (the
    kronecker form returned r_min = -4.33e8 on a BLAS whose rounding zeros were larger).
    """
    from synth.verify.lemma21 import first_crossing

    M0, M1 = ex23()
    r, mu = first_crossing(M0, M1, np.array([spurious]), 1e-7, -1.0)
    assert r == -np.inf and np.isnan(mu.real)
    for x in (spurious, 0.1 * spurious):
        assert abscissa(M0 + x * M1) < 0


def test_kronecker_agrees_on_a_marginal_static_design():
    """synth's best static gain of Ex. 2.3 (abscissa -2.8e-7 at r = 0): the kronecker form stopped at
    r = 0.8918 (a debris candidate accepted by the axis test on a loop whose roots sit 3e-8 left of it).
    """
    p = synth.UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                             dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])
    M0, M1 = synth.uncertain_closed_loop(p, synth.StaticGain([[1.5000097377900543, 31.403271101196456,
                                                               -21.935514393074012]]))
    bi = tolerable_bound(M0, M1)
    kr = tolerable_bound(M0, M1, method="kronecker")
    assert_allclose(kr, bi, rtol=1e-10)
    assert kr[0] == -np.inf and 0.999 < kr[1] < 1.0
    for r in (0.5, 0.8918, 0.95, 0.999):   # Hurwitz, if only just: every root left of the axis
        assert abscissa(M0 + r * M1) < 0
    assert abscissa(M0 + 1.0001 * M1) > 0
