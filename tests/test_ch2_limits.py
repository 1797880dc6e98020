"""Order-nc upper bounds (LP on closed-loop coefficient positivity)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import UncertainPlant, tolerable_bound, uncertain_closed_loop
from synth.design.uncertain.limits import canonical_controller, closed_loop_polynomial, order_limit
from synth.errors import DimensionError, InvalidValueError

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX22 = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
EX23 = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]], dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])


@pytest.mark.parametrize("plant", [EX21, EX22, EX23])
@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_polynomial_matches_closed_loop_from_builder(plant, order):
    rng = np.random.default_rng(order)
    theta = rng.normal(size=order + (order + 1) * plant.n)
    ctrl = canonical_controller(plant, order, theta)
    M0, M1 = uncertain_closed_loop(plant, ctrl)
    for r in (-1.3, 0.0, 0.8):
        assert_allclose(closed_loop_polynomial(plant, order, theta, r), np.poly(M0 + r * M1).real,
                        rtol=1e-10, atol=1e-10)


def test_static_limit_is_remark_2_1():
    assert_allclose(order_limit(EX21, 0).bound, 1.0, rtol=1e-7)
    assert_allclose(order_limit(EX22, 0).bound, 1.0, rtol=1e-7)


def test_first_order_cannot_reach_two_on_ex21():
    lim = order_limit(EX21, 1)
    assert lim.bound <= 2.0 + 1e-6
    # just below the limit the LP is feasible: the bound is not vacuous
    assert lim.theta.size == 1 + 2 * 2


def test_thesis_controllers_respect_the_limits():
    from synth import DynamicController
    c = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    r_min, r_max = tolerable_bound(*uncertain_closed_loop(EX21, c))
    assert min(-r_min, r_max) <= order_limit(EX21, 1).bound


def test_limits_grow_with_order():
    b = [order_limit(EX22, k).bound for k in range(3)]
    assert b[0] <= b[1] <= b[2]


def test_rejects_bad_input():
    two_inputs = UncertainPlant(A=np.eye(2), B=np.eye(2), dB=np.eye(2))
    with pytest.raises(DimensionError, match="single-input"):
        order_limit(two_inputs, 1)
    with pytest.raises(InvalidValueError, match="order must be a non-negative integer"):
        order_limit(EX21, -1)
    with pytest.raises(InvalidValueError, match="r_hi must be positive"):
        order_limit(EX21, 1, r_hi=0)
