"""certify_interval: guardian-root proof against brute force, too-large / too-small claims, narrow dips."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth.errors import DimensionError, InvalidValueError
from synth.verify import Status, certify_interval, tolerable_bound
import synth


def abscissa(M):
    return float(np.max(np.linalg.eigvals(M).real))


def brute_force_side(M0, M1, sign, r_end, n_grid=1001, iters=60):
    """First r on [0, sign * r_end] where max Re eig(M0 + r M1) >= 0 (scan + bisection)."""
    grid = sign * np.linspace(0.0, r_end, n_grid)
    bad = np.nonzero([abscissa(M0 + r * M1) >= 0 for r in grid])[0]
    if bad.size == 0:
        return sign * np.inf
    lo, hi = grid[bad[0] - 1], grid[bad[0]]
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if abscissa(M0 + mid * M1) >= 0 else (mid, hi)
    return 0.5 * (lo + hi)


def random_pair(rng, n):
    M0 = rng.standard_normal((n, n))
    M0 -= (abscissa(M0) + rng.uniform(0.1, 1.0)) * np.eye(n)
    return M0, rng.standard_normal((n, n))


def loop(A, B, dA=None, dB=None, ctrl=None):
    p = synth.UncertainPlant(A=A, B=B, dA=dA, dB=dB)
    return lambda: synth.uncertain_closed_loop(p, synth.DynamicController(**ctrl))


ex21 = loop([[1, -1], [1, 2]], [[-1], [-2]], dB=[[1], [0]], ctrl=dict(
    Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]]))
ex22 = loop([[1, -1], [1, 3]], [[1], [2]], dB=[[1], [0]], ctrl=dict(
    Ac=[[-4.5957]], Bc=[[-1.4294, 9.9279]], Cc=[[5.9040]], Dc=[[25.0799, -29.8277]]))
ex23 = loop([[1, -1, -1], [1, 2, -2], [0, 0, 0]], [[0], [0], [1]], dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]],
            ctrl=dict(Ac=[[0.6120]], Bc=[[-1.3562, 0.8641, 0.8279]], Cc=[[0.3555]], Dc=[[1.5051, 4.5800, -3.7494]]))


def similar(B0, B1, seed):
    rng = np.random.default_rng(seed)
    S = np.eye(B0.shape[0]) + 0.3 * rng.standard_normal(B0.shape)
    Si = np.linalg.inv(S)
    return S @ B0 @ Si, S @ B1 @ Si


def switching_block():
    """``[[-1 + r/3, r - 1], [2 - r, 0]]``: Hurwitz on r < 1, lost at 1, back on (2, 3), lost at 3."""
    return np.array([[-1.0, -1.0], [2.0, 0.0]]), np.array([[1 / 3, 1.0], [-1.0, 0.0]])


@pytest.mark.parametrize("loop", [ex21, ex22, ex23])
def test_thesis_loops_certified_and_bigger_claims_rejected(loop):
    M0, M1 = loop()
    lo, hi = tolerable_bound(M0, M1)
    c = certify_interval(M0, M1, lo, hi)
    assert c.status is Status.CERTIFIED, c.message
    assert_allclose(c.value, min(-lo, hi), rtol=1e-15)
    assert c.figures["ends_cross"][1] is True
    grow = lambda x: x * 1.01 if math.isfinite(x) else x
    shrink = lambda x: x * 0.99 if math.isfinite(x) else -1.0
    assert certify_interval(M0, M1, grow(lo), grow(hi)).status is Status.INACCURATE
    assert certify_interval(M0, M1, shrink(lo), shrink(hi)).status is Status.INACCURATE


def test_random_pairs_agree_with_brute_force():
    rng = np.random.default_rng(11)
    for n in (2, 3, 4, 5):
        M0, M1 = random_pair(rng, n)
        lo, hi = tolerable_bound(M0, M1)
        assert certify_interval(M0, M1, lo, hi).certified
        for sign, r in ((-1, lo), (1, hi)):
            r_end = 1.5 * abs(r) if np.isfinite(r) else 50.0
            assert_allclose(r, brute_force_side(M0, M1, sign, r_end), rtol=1e-8)


def test_claim_spanning_an_instability_window_is_rejected():
    """Lost at 1, regained on (2, 3): the claim (-inf, 3) has a crossing inside."""
    B0, B1 = switching_block()
    M0, M1 = similar(B0, B1, seed=2)
    assert certify_interval(M0, M1, -np.inf, 1.0).certified
    bad = certify_interval(M0, M1, -np.inf, 3.0)
    assert bad.status is Status.INACCURATE and "not Hurwitz" in bad.message


def test_narrow_dip_missed_by_any_coarse_grid_is_found():
    """det = (r - 1)(r - 1 - 1e-7): unstable only on (1, 1 + 1e-7) inside the claim (-inf, 3)."""
    eps = 1e-7
    M0 = np.array([[-1.0, -1.0], [1.0 + eps, 0.0]])   # [[-1 + r/3, r - 1], [1 + eps - r, 0]]
    M1 = np.array([[1 / 3, 1.0], [-1.0, 0.0]])
    grid = np.linspace(0.0, 2.999, 3001)
    assert all(np.max(np.linalg.eigvals(M0 + r * M1).real) < 0 for r in grid)  # a scan sees nothing
    c = certify_interval(M0, M1, -np.inf, 3.0)
    assert c.status is Status.INACCURATE
    assert certify_interval(M0, M1, -np.inf, 1.0).certified


def test_rejected_inputs():
    with pytest.raises(DimensionError, match="at least 1x1"):
        certify_interval(np.zeros((0, 0)), np.zeros((0, 0)), -1.0, 1.0)
    with pytest.raises(InvalidValueError, match="r_min < 0 < r_max"):
        certify_interval(-np.eye(2), np.eye(2), 0.5, 1.0)
    with pytest.raises(InvalidValueError, match="r_min < 0 < r_max"):
        certify_interval(-np.eye(2), np.eye(2), math.nan, 1.0)
