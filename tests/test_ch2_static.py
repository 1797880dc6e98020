"""Chapter 2: Lemma 2.1 on the thesis's controllers, Algorithm 2.1, static limit (LP and search)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import DynamicController, StaticGain, UncertainPlant, uncertain_closed_loop
from synth.design.uncertain.algorithm21 import (
    algorithm21, char_coefficients_affine, static_limit_lp, static_supremum_lp)
from synth.design.uncertain.static import best_static_bound
from synth.errors import DimensionError, InvalidValueError
from synth.verify import tolerable_bound

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX22 = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
EX23 = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                      dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])
C225 = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
C229 = DynamicController(Ac=[[-4.5957]], Bc=[[-1.4294, 9.9279]], Cc=[[5.9040]], Dc=[[25.0799, -29.8277]])


def _brute_interval(plant, ctrl, r_grid):
    """Largest grid interval around 0 with max Re eig < 0 (independent brute-force oracle)."""
    M0, M1 = uncertain_closed_loop(plant, ctrl)
    ok = np.array([np.max(np.linalg.eigvals(M0 + r * M1).real) < 0 for r in r_grid])
    i0 = int(np.argmin(np.abs(r_grid)))
    lo = i0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    hi = i0
    while hi < len(r_grid) - 1 and ok[hi + 1]:
        hi += 1
    return r_grid[lo], r_grid[hi]


@pytest.mark.parametrize("plant, ctrl, expected", [
    (EX21, C225, (-1.1709, 1.2655)),
    (EX22, C229, (-1.1882, 1.1187)),
])
def test_thesis_dynamic_controllers_reproduce(plant, ctrl, expected):
    bound = tolerable_bound(*uncertain_closed_loop(plant, ctrl))
    assert_allclose(bound, expected, rtol=0, atol=1e-4)
    grid = np.linspace(-2, 2, 4001)
    lo, hi = _brute_interval(plant, ctrl, grid)
    assert_allclose([lo, hi], bound, atol=2e-3)


def test_example_23_printed_controller_does_not_reproduce_claim():
    ctrl = DynamicController(Ac=[[0.6120]], Bc=[[-1.3562, 0.8641, 0.8279]], Cc=[[0.3555]],
                             Dc=[[1.5051, 4.5800, -3.7494]])
    r_min, r_max = tolerable_bound(*uncertain_closed_loop(EX23, ctrl))
    assert r_max < 0.3          # claimed 1.6698
    M0, M1 = uncertain_closed_loop(EX23, ctrl)
    assert np.max(np.linalg.eigvals(M0 + 1.11 * M1).real) > 0.1   # unstable at the thesis's test point


@pytest.mark.parametrize("plant, a4", [(EX21, 2.0), (EX22, 3.0)])
def test_algorithm21_on_examples(plant, a4):
    res = algorithm21(plant)
    assert res.coefficients["a4"] == a4
    assert res.conditions["2_a4_eq_1"] is False          # the thesis's condition 2 fails on its own examples
    assert res.applies is False and res.applies_except_a4 is True
    assert_allclose(res.remark_bound, 1.0, rtol=0, atol=1e-12)


def test_algorithm21_rejects_bad_plants():
    with pytest.raises(DimensionError, match="2-state single-input"):
        algorithm21(EX23)
    with pytest.raises(InvalidValueError, match="dB = \\[\\[1\\], \\[0\\]\\]"):
        algorithm21(UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[0], [1]]))


def test_char_coefficients_affine_matches_np_poly():
    rng = np.random.default_rng(3)
    K = rng.standard_normal((1, 3))
    for r in (-0.7, 0.4):
        c, G = char_coefficients_affine(EX23, r)
        M0, M1 = uncertain_closed_loop(EX23, StaticGain(K))
        assert_allclose(c + G @ K.ravel(), np.poly(M0 + r * M1)[1:].real, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("plant", [EX21, EX22])
def test_static_limit_lp_contradiction(plant):
    at1 = static_limit_lp(plant, 1.0)
    assert not at1.feasible and at1.exact
    y = at1.farkas
    assert np.all(y >= -1e-12) and y.sum() > 0
    # Farkas: a nonnegative combination of the coefficient rows cancels K and is <= 0
    cs, Gs = zip(*(char_coefficients_affine(plant, r) for r in (-1.0, 1.0)))
    c, G = np.concatenate(cs), np.vstack(Gs)
    assert_allclose(y @ G, 0.0, atol=1e-9)
    assert y @ c <= 1e-9
    assert static_limit_lp(plant, 0.999).feasible
    assert_allclose(static_supremum_lp(plant), 1.0, rtol=1e-8)


def test_static_limit_lp_example21_is_thesis_pair():
    y = static_limit_lp(EX21, 1.0).farkas
    # rows: [c1(-1), c0(-1), c1(+1), c0(+1)]: (2.21) is c1 at r = -1, (2.24) is c0 at r = +1
    assert y[0] > 0 and y[3] > 0 and y[1] == 0 and y[2] == 0


def test_static_limit_lp_bad_input():
    with pytest.raises(InvalidValueError, match="R must be positive"):
        static_limit_lp(EX21, 0.0)
    two_input = UncertainPlant(A=np.eye(2), B=np.eye(2), dB=np.eye(2))
    with pytest.raises(DimensionError, match="single-input"):
        static_limit_lp(two_input, 0.5)


@pytest.mark.parametrize("plant", [EX21, EX22])
def test_best_static_bound_approaches_but_never_exceeds_one(plant):
    res = best_static_bound(plant, starts=2, seed=1, maxfev=400)
    assert res.success
    assert 0.99 <= res.symmetric_bound <= 1.0 + 1e-9
    assert all(v <= 1.0 + 1e-9 for v in res.per_start)
    # re-verified independently by brute force on the gain found
    lo, hi = _brute_interval(plant, StaticGain(res.K), np.linspace(-1.2, 1.2, 2401))
    assert lo >= -1.0 - 2e-3 and hi <= 1.0 + 2e-3


def test_best_static_bound_bad_input():
    with pytest.raises(InvalidValueError, match="starts must be a positive integer"):
        best_static_bound(EX21, starts=0)
    with pytest.raises(InvalidValueError, match="scale must be positive"):
        best_static_bound(EX21, scale=-1.0)
    with pytest.raises(InvalidValueError, match="maxfev must be a positive integer"):
        best_static_bound(EX21, maxfev=0)
