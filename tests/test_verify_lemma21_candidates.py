"""Lemma 2.1 tested as Lemma 2.1: candidates against analytic crossings, first crossing wins.

No oracle here bisects or scans the abscissa: the crossings of the families
below are known in closed form (eigenvalues of block-diagonal families seen
through a random similarity), and the guardian polynomial is evaluated from
the eigenvalues of ``M(r)`` directly, without the bialternate / Kronecker
matrices of the implementation.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from synth.errors import DimensionError
from synth.verify import tolerable_bound, tolerable_interval
from synth.verify.lemma21 import crossing_candidates

METHODS = ("bialternate", "kronecker")


def similar(blocks0, blocks1, seed):
    """``S diag(B0) S^-1``, ``S diag(B1) S^-1`` for a seeded, well-conditioned ``S``."""
    from scipy.linalg import block_diag

    D0, D1 = block_diag(*blocks0), block_diag(*blocks1)
    rng = np.random.default_rng(seed)
    n = D0.shape[0]
    S = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    Si = np.linalg.inv(S)
    return S @ D0 @ Si, S @ D1 @ Si


def switching_block():
    """``[[-1 + r/3, r - 1], [2 - r, 0]]``: trace ``r/3 - 1``, det ``(r - 1)(r - 2)``.

    Hurwitz on ``r < 1``, real eigenvalue through 0 at 1 (lost), back at 2
    (regained), pair through ``+-j sqrt(2)`` at 3 (lost again).
    """
    return np.array([[-1.0, -1.0], [2.0, 0.0]]), np.array([[1 / 3, 1.0], [-1.0, 0.0]])


def pair_block(a, b, c, d):
    """Eigenvalues ``(a + r b) +- j (c + r d)``: pair crossing at ``r = -a / b``."""
    return np.array([[a, c], [-c, a]]), np.array([[b, d], [-d, b]])


def unique(x, tol=1e-7):
    out = []
    for v in np.sort(x):
        if not out or abs(v - out[-1]) > tol * max(1.0, abs(v)):
            out.append(v)
    return np.array(out)


def test_candidates_of_switching_block_are_the_analytic_roots():
    B0, B1 = switching_block()
    for method in METHODS:
        got = unique(crossing_candidates(B0, B1, method=method))
        assert_allclose(got, [1.0, 2.0, 3.0], rtol=1e-10)


def test_candidates_against_analytic_crossings_block_diagonal():
    """Real eigenvalues ``-1 + r/2`` (0 at 2), ``-3 - r`` (0 at -3); pair ``(-1 + r/4) +- j(2 + r)``.

    Candidates: ``det M = 0`` at 2, -3; pair on the axis at 4; real-real
    ``mu_1 + mu_2 = -4 - r/2 = 0`` at -8; nothing else.
    """
    P0, P1 = pair_block(-1.0, 0.25, 2.0, 1.0)
    M0, M1 = similar([[[-1.0]], [[-3.0]], P0], [[[0.5]], [[-1.0]], P1], seed=3)
    for method in METHODS:
        got = unique(crossing_candidates(M0, M1, method=method))
        assert_allclose(got, [-8.0, -3.0, 2.0, 4.0], rtol=1e-8)
    iv = tolerable_interval(M0, M1)
    assert_allclose([iv.r_min, iv.r_max], [-3.0, 2.0], rtol=1e-12)
    assert_allclose([iv.mu_min, iv.mu_max], [0.0, 0.0], atol=1e-10)


def test_pair_crossing_frequency_is_analytic():
    P0, P1 = pair_block(-2.0, 0.5, 1.0, 0.5)   # axis at r = 4 with frequency 1 + 4 * 0.5 = 3
    Q0, Q1 = pair_block(-1.0, -0.25, 3.0, 0.0)  # axis at r = -4, frequency 3
    M0, M1 = similar([P0, Q0], [P1, Q1], seed=5)
    for method in METHODS:
        iv = tolerable_interval(M0, M1, method=method)
        assert_allclose([iv.r_min, iv.r_max], [-4.0, 4.0], rtol=1e-12)
        assert_allclose([iv.mu_max, iv.mu_min], [3j, 3j], atol=1e-9)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lose_regain_lose_first_crossing_wins(method, seed):
    """Stable, lost at 1, regained on (2, 3), lost at 3: the end is 1, never 3."""
    B0, B1 = switching_block()
    P0, P1 = pair_block(-1.0, 0.2, 1.0, 0.0)   # pair crossing at r = 5; stable for r < 0
    M0, M1 = similar([B0, P0], [B1, P1], seed=seed)
    r_min, r_max = tolerable_bound(M0, M1, method=method)
    assert r_min == -np.inf
    assert_allclose(r_max, 1.0, rtol=1e-10)
    # the second window is real: M(r) is Hurwitz at r = 2.5 (closed form: trace -1/6, det 0.25)
    assert np.max(np.linalg.eigvals(M0 + 2.5 * M1).real) < 0


@pytest.mark.parametrize("seed", [0, 1])
def test_mirror_lose_regain_lose_on_negative_side(seed):
    B0, B1 = switching_block()
    M0, M1 = similar([B0], [-B1], seed=seed)  # r -> -r: ends at -1, window (-3, -2)
    assert_allclose(tolerable_bound(M0, M1), (-1.0, np.inf), rtol=1e-10)


def guardian(M0, M1, r):
    """``prod_i mu_i * prod_{i<j} (mu_i + mu_j)`` from the eigenvalues of ``M(r)`` (real)."""
    mu = np.linalg.eigvals(M0 + r * M1)
    n = mu.size
    g = np.prod(mu) * np.prod([mu[i] + mu[j] for i in range(n) for j in range(i + 1, n)])
    return float(g.real)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_candidates_are_the_real_roots_of_the_guardian_polynomial(n):
    """Every sign change of the eigenvalue-evaluated guardian polynomial is a candidate, and back."""
    rng = np.random.default_rng(40 + n)
    M0 = rng.standard_normal((n, n))
    M0 -= (np.max(np.linalg.eigvals(M0).real) + 0.5) * np.eye(n)
    M1 = rng.standard_normal((n, n))
    cands = crossing_candidates(M0, M1)
    R = 1.2 * np.max(np.abs(cands))
    grid = np.linspace(-R, R, 40001)
    g = np.array([guardian(M0, M1, r) for r in grid])
    roots = [brentq(lambda r: guardian(M0, M1, r), a, b, xtol=1e-14)
             for a, b, ga, gb in zip(grid[:-1], grid[1:], g[:-1], g[1:]) if ga * gb < 0]
    # simple roots show as sign changes; each must be a candidate and vice versa
    assert len(roots) == len(cands)
    assert_allclose(np.sort(roots), np.sort(cands), rtol=1e-6)


def test_zero_by_zero_is_rejected():
    with pytest.raises(DimensionError, match="at least 1x1"):
        tolerable_bound(np.zeros((0, 0)), np.zeros((0, 0)))
    with pytest.raises(ValueError):
        tolerable_interval([[]], [[]])
