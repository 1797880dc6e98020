"""Controllers and closed-loop builders (thesis eqs. 2.26, 2.30, 3.4, 3.8, 3.10, 3.13, 3.24, 3.31)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import (
    ArtificialDelayController, DelayedFeedbackPlant, DynamicController, StaticGain, UncertainPlant,
    delay_closed_loop, delay_closed_loop_jacobian, uncertain_closed_loop,
)
from synth.errors import DimensionError, InvalidValueError

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
C225 = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])


def test_eq_2_26_closed_loop():
    M0, M1 = uncertain_closed_loop(EX21, C225)
    # thesis eq. (2.26), printed to 4 decimals (its (2,2) entry reads -100.3033)
    assert_allclose(M0, [[41.8416, -52.1517, -0.8173], [82.6832, -100.3034, -1.6346],
                         [-122.5501, 12.0676, -2.3592]], rtol=0, atol=1e-4)
    assert_allclose(M1, [[-40.8416, 51.1517, 0.8173], [0, 0, 0], [0, 0, 0]], rtol=0, atol=1e-12)


def test_eq_2_30_closed_loop():
    p = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
    c = DynamicController(Ac=[[-4.5957]], Bc=[[-1.4294, 9.9279]], Cc=[[5.9040]], Dc=[[25.0799, -29.8277]])
    M0, M1 = uncertain_closed_loop(p, c)
    assert_allclose(M0, [[26.0799, -30.8277, 5.9040], [51.1598, -56.6554, 11.8080],
                         [-1.4294, 9.9279, -4.5957]], rtol=0, atol=2e-4)


def test_static_closed_loop_uncertain():
    M0, M1 = uncertain_closed_loop(EX21, StaticGain([[0.5, 1.0]]))
    A, B = EX21.at(0.3)
    assert_allclose(M0 + 0.3 * M1, A + B @ [[0.5, 1.0]], rtol=1e-14, atol=1e-14)


def test_dynamic_closed_loop_matches_direct_assembly_at_r():
    r = 0.7
    M0, M1 = uncertain_closed_loop(EX21, C225)
    A, B = EX21.at(r)
    direct = np.block([[A + B @ C225.Dc, B @ C225.Cc], [C225.Bc, C225.Ac]])
    assert_allclose(M0 + r * M1, direct, rtol=1e-14, atol=1e-12)


def test_static_delay_loop_eq_3_4():
    s = delay_closed_loop(DelayedFeedbackPlant.scalar(2, 1, 0.2, 0.3), StaticGain([[-2.1]]))
    assert s.delays == (0.5,)
    assert_allclose(s.matrices[0], [[-2.1]], rtol=0, atol=0)


def test_dynamic_delay_loops_cases_I_and_II():
    c = DynamicController(Ac=[[-48525.0]], Bc=[[-24262.0]], Cc=[[1.0]], Dc=[[0.0]])
    s1 = delay_closed_loop(DelayedFeedbackPlant.scalar(2, 1, tau_a=0.5, tau_s=0.0), c)  # eq. 3.8
    assert s1.delays == (0.5,)
    assert_allclose(s1.A0, [[2, 0], [-24262, -48525]], rtol=0, atol=0)
    assert_allclose(s1.matrices[0], [[0, 1], [0, 0]], rtol=0, atol=0)
    s2 = delay_closed_loop(DelayedFeedbackPlant.scalar(2, 1, tau_a=0.25, tau_s=0.25), c)  # eq. 3.10
    assert_allclose(s2.A0, [[2, 0], [0, -48525]], rtol=0, atol=0)
    assert_allclose(s2.matrices[0], [[0, 1], [-24262, 0]], rtol=0, atol=0)


def test_artificial_delay_loops_eqs_3_24_and_3_31():
    c = ArtificialDelayController.scalar(a_c=-10.4469, b_c=-5.2229, tau_c=0.34)
    s = delay_closed_loop(DelayedFeedbackPlant.scalar(2, 1, tau_a=0.30, tau_s=0.25), c)  # eq. 3.36
    assert s.delays == (0.25, 0.30, 0.34)
    assert_allclose(s.matrices[0], [[0, 0], [-5.2229, 0]], rtol=0, atol=0)
    assert_allclose(s.matrices[1], [[0, 1], [0, 0]], rtol=0, atol=0)
    assert_allclose(s.matrices[2], [[0, 0], [0, -10.4469]], rtol=0, atol=0)
    c2 = c.with_tau_c(0.724)
    s2 = delay_closed_loop(DelayedFeedbackPlant.scalar(2, 1, tau_a=0.348, tau_s=0.724), c2)  # eq. 3.24
    assert s2.delays == (0.348, 0.724)
    assert_allclose(s2.matrices[1], [[0, 0], [-5.2229, -10.4469]], rtol=0, atol=0)


@pytest.mark.parametrize("controller", [
    StaticGain([[-2.0]]),
    DynamicController(Ac=[[-3.0]], Bc=[[-1.0]], Cc=[[1.0]], Dc=[[0.5]]),
    ArtificialDelayController.scalar(-7.0, -14.0, tau_c=0.2),
])
def test_jacobian_is_exact_for_affine_loops(controller):
    plant = DelayedFeedbackPlant.scalar(2, 1, tau_a=0.3, tau_s=0.1)
    J = delay_closed_loop_jacobian(plant, controller)
    p = controller.parameters
    rng = np.random.default_rng(0)
    dp = rng.normal(size=p.size)
    lam = 0.2 + 0.9j
    D0 = delay_closed_loop(plant, controller).char_matrix(lam)
    D1 = delay_closed_loop(plant, controller.with_parameters(p + dp)).char_matrix(lam)
    predicted = sum(dp[j] * (J[j].char_matrix(lam) - lam * np.eye(J[j].n)) for j in range(p.size))
    assert_allclose(D1 - D0, predicted, rtol=1e-12, atol=1e-12)


def test_controller_validation():
    with pytest.raises(DimensionError, match="matrix Bc has the wrong number of rows"):
        DynamicController(Ac=[[1.0]], Bc=[[1, 2], [3, 4]], Cc=[[1.0]], Dc=[[0, 0]])
    with pytest.raises(DimensionError, match="matrix Dc has the wrong number of columns"):
        DynamicController(Ac=[[1.0]], Bc=[[1, 2]], Cc=[[1.0]], Dc=[[0]])
    with pytest.raises(InvalidValueError, match="delay tau_c"):
        ArtificialDelayController.scalar(-1, -1, tau_c=-0.1)
    with pytest.raises(InvalidValueError, match="matrix K contains NaN"):
        StaticGain([[np.nan]])
    with pytest.raises(DimensionError, match="vector parameters has the wrong length"):
        StaticGain([[1.0, 2.0]]).with_parameters([1.0])
    with pytest.raises(DimensionError, match="static gain K has shape"):
        uncertain_closed_loop(EX21, StaticGain([[1.0]]))
    with pytest.raises(DimensionError, match="dynamic controller maps 3 states"):
        uncertain_closed_loop(EX21, DynamicController(Ac=[[1.0]], Bc=[[1, 2, 3]], Cc=[[1.0]], Dc=[[0, 0, 0]]))
    with pytest.raises(TypeError, match="StaticGain or a DynamicController"):
        uncertain_closed_loop(EX21, ArtificialDelayController(Ac=[[1.0]], Bc=[[1.0, 1.0]]))
