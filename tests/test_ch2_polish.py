"""Fixed-order polishing on the p + r q structure (synth.design.uncertain.polish).

Oracles: the Lemma 2.1 interval of the realized closed loop (synth.tolerable_bound, Kronecker /
bialternate eigenvalues -- not the crossing polynomial), transfer-function values of the
realizations, and the Pick-matrix supremum over all LTI controllers.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import place_poles

from synth import UncertainPlant
from synth.controllers import DynamicController, StaticGain, uncertain_closed_loop
from synth.design.uncertain.limits import canonical_controller
from synth.design.uncertain.polish import (balanced_realization, controller_theta, polish_fixed_order,
                                           polynomial_bound)
from synth.errors import DimensionError, InvalidValueError
from synth.verify import tolerable_bound, tolerable_supremum

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX22 = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
EX23 = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                      dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])
THESIS21 = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])


def _random(plant, order, rng):
    for _ in range(500):
        F = -place_poles(plant.A, plant.B, -rng.uniform(0.5, 4.0, plant.n)).gain_matrix
        Ac = -np.diag(rng.uniform(0.5, 3.0, order)) + 0.3 * rng.standard_normal((order, order))
        c = DynamicController(Ac=Ac, Bc=rng.standard_normal((order, plant.n)),
                              Cc=0.5 * rng.standard_normal((1, order)), Dc=F)
        if np.max(np.linalg.eigvals(uncertain_closed_loop(plant, c)[0]).real) < -1e-3:
            return c
    raise RuntimeError("no stabilizing controller drawn")


def _tf(c, s):
    return c.Cc @ np.linalg.solve(s * np.eye(c.order) - c.Ac, c.Bc) + c.Dc


def _lemma(plant, c):
    lo, hi = tolerable_bound(*uncertain_closed_loop(plant, c))
    return min(-lo, hi)


@pytest.mark.parametrize("plant", [EX21, EX22, EX23], ids=["ex2_1", "ex2_2", "ex2_3"])
@pytest.mark.parametrize("order", [1, 2, 3])
def test_polynomial_bound_equals_lemma21(plant, order):
    rng = np.random.default_rng(order)
    for _ in range(3):
        c = _random(plant, order, rng)
        np.testing.assert_allclose(polynomial_bound(plant, order, controller_theta(plant, c)), _lemma(plant, c),
                                   rtol=1e-7)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_realizations_keep_the_transfer_function(order):
    c = _random(EX23, order, np.random.default_rng(10 + order))
    th = controller_theta(EX23, c)
    for real in (canonical_controller(EX23, order, th), balanced_realization(EX23, order, th)):
        for s in (0.3j, 1.0 + 2.0j, -0.7):
            np.testing.assert_allclose(_tf(real, s), _tf(c, s), rtol=1e-8, atol=1e-10)


def test_polish_improves_within_the_gain_bound_and_stays_below_the_supremum():
    res = polish_fixed_order(EX21, THESIS21, p_max=300.0, maxfev=300, max_rounds=2)
    assert res.start_bound == pytest.approx(_lemma(EX21, THESIS21), rel=1e-12)
    assert res.symmetric_bound > res.start_bound + 0.1
    assert res.symmetric_bound == pytest.approx(_lemma(EX21, res.controller), rel=1e-12)
    assert res.max_abs_entry <= 300.0 and np.max(np.abs(res.controller.parameters)) <= 300.0
    assert res.symmetric_bound < tolerable_supremum(EX21).value


def test_polish_never_returns_worse_than_the_start():
    c = _random(EX22, 2, np.random.default_rng(4))
    res = polish_fixed_order(EX22, c, p_max=float(np.max(np.abs(c.parameters))) * 1.01, maxfev=50, max_rounds=1)
    assert res.symmetric_bound >= res.start_bound


def test_bad_input_raises():
    p2 = UncertainPlant(A=np.eye(2), B=np.eye(2), dB=[[1.0, 0.0], [0.0, 0.0]])
    with pytest.raises(DimensionError, match="single-input"):
        polish_fixed_order(p2, THESIS21)
    with pytest.raises(InvalidValueError, match="DynamicController"):
        polish_fixed_order(EX21, StaticGain([[1.0, 2.0]]))
    with pytest.raises(InvalidValueError, match="p_max"):
        polish_fixed_order(EX21, THESIS21, p_max=-1.0)
