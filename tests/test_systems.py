"""Data model: validation of plants and delay systems."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import synth
from synth.errors import DimensionError, InvalidValueError
from synth.systems import DelayedFeedbackPlant, DelaySystem, UncertainPlant, as_state_space


def test_delay_system_folds_zero_delay_and_merges_equal_delays():
    s = DelaySystem([[1.0, 0.0], [0.0, 2.0]], [
        (np.eye(2), 0.0), ([[0, 1], [0, 0]], 0.5), ([[0, 0], [1, 0]], 0.5), (np.eye(2), 0.2),
    ])
    assert s.delays == (0.2, 0.5)
    assert_allclose(s.A0, [[2.0, 0.0], [0.0, 3.0]], rtol=0, atol=0)
    assert_allclose(s.matrices[1], [[0, 1], [1, 0]], rtol=0, atol=0)
    assert_allclose(s.at_zero_delay(), [[3.0, 1.0], [1.0, 4.0]], rtol=0, atol=0)


def test_delay_system_is_immutable():
    s = DelaySystem([[1.0]], [([[2.0]], 1.0)])
    with pytest.raises(ValueError):
        s.A0[0, 0] = 3.0
    with pytest.raises(AttributeError):
        s.delays = (2.0,)


def test_char_matrix_matches_definition():
    s = DelaySystem([[1.0, 2.0], [0.0, -1.0]], [([[0.5, 0], [0, 0.25]], 0.7)])
    lam = 0.3 + 1.1j
    expected = lam * np.eye(2) - s.A0 - s.matrices[0] * np.exp(-lam * 0.7)
    assert_allclose(s.char_matrix(lam), expected, rtol=1e-15, atol=0)
    h = 1e-6
    fd = (s.char_matrix(lam + h) - s.char_matrix(lam - h)) / (2 * h)
    assert_allclose(s.char_matrix_derivative(lam), fd, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize(
    "A0, terms, exc, match",
    [
        ([[1.0, 2.0]], [], DimensionError, "A0 must be square"),
        ([[1.0]], [([[1.0, 2.0]], 1.0)], DimensionError, "A1 has the wrong number of columns"),
        ([[np.nan]], [], InvalidValueError, "A0 contains NaN"),
        ([[1.0]], [([[np.inf]], 1.0)], InvalidValueError, "A1 contains NaN or infinite"),
        ([[1.0]], [([[1.0]], -0.1)], InvalidValueError, "delay tau1 must be finite and non-negative"),
        ([[1.0]], [([[1.0]], np.inf)], InvalidValueError, "delay tau1 must be finite"),
        ([[1.0]], [([[1.0]], "x")], InvalidValueError, "delay tau1"),
        ([[1.0]], [[[1.0]]], DimensionError, "delay term 1 must be a pair"),
        ([[1.0], [2.0, 3.0]], [], DimensionError, "matrix A0 must be a rectangular array"),
    ],
)
def test_delay_system_rejects_bad_input(A0, terms, exc, match):
    with pytest.raises(exc, match=match):
        DelaySystem(A0, terms)


def test_uncertain_plant_validation():
    p = UncertainPlant(A=[[1, -1], [1, 2]], B=[-1, -2], dB=[1, 0])
    assert p.B.shape == (2, 1) and p.dB.shape == (2, 1)
    A, B = p.at(0.5)
    assert_allclose(B, [[-0.5], [-2.0]], rtol=0, atol=1e-15)
    with pytest.raises(DimensionError, match="matrix B has the wrong number of rows; expected 2 instead of 3"):
        UncertainPlant(A=np.eye(2), B=[[1], [2], [3]], dB=[[1], [0]])
    with pytest.raises(DimensionError, match="matrix dB has the wrong number of rows"):
        UncertainPlant(A=np.eye(2), B=[[1], [2]], dB=[[1], [0], [0]])
    with pytest.raises(InvalidValueError, match="non-zero dA or dB"):
        UncertainPlant(A=np.eye(2), B=[[1], [2]])
    with pytest.raises(InvalidValueError, match="matrix dA contains NaN"):
        UncertainPlant(A=np.eye(2), B=[[1], [2]], dA=[[np.nan, 0], [0, 0]])


def test_delayed_feedback_plant_validation():
    p = DelayedFeedbackPlant.scalar(2, 1, tau_a=0.3, tau_s=0.25)
    assert (p.n, p.m) == (1, 1)
    assert p.with_delays(tau_a=0.1).tau_a == 0.1
    with pytest.raises(InvalidValueError, match="delay tau_s must be finite and non-negative"):
        DelayedFeedbackPlant.scalar(2, 1, tau_s=-1)
    with pytest.raises(InvalidValueError, match="delay tau_a"):
        DelayedFeedbackPlant.scalar(2, 1, tau_a=float("nan"))
    with pytest.raises(DimensionError, match="matrix B has the wrong number of rows"):
        DelayedFeedbackPlant(A=np.eye(2), B=[[1.0]])


def test_as_state_space_accepts_python_control():
    control = pytest.importorskip("control")
    sys = control.ss([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], [[0]])
    A, B = as_state_space(sys)
    assert A.shape == (2, 2) and B.shape == (2, 1)
    with pytest.raises(InvalidValueError, match="continuous-time"):
        as_state_space(control.ss(0.5, 1, 1, 0, 0.1))
    with pytest.raises(DimensionError, match="pair"):
        as_state_space(42)


def test_public_names_resolve():
    for name in synth.__all__:
        assert getattr(synth, name) is not None


@pytest.mark.parametrize(
    "A0, terms, exc, match",
    [
        (np.zeros((0, 0)), [], DimensionError, "A0 must have at least one row"),
        ([["1.5"]], [], InvalidValueError, "A0 must hold real numbers; got a string"),
        ("1.5", [], InvalidValueError, "A0 must hold real numbers; got a string"),
        ([[True]], [], InvalidValueError, "A0 must hold real numbers; got a boolean"),
        (None, [], InvalidValueError, "A0 must hold real numbers; got None"),
        ([[1.0]], [([[None]], 1.0)], InvalidValueError, "A1 must hold real numbers; got None"),
        ([[1.0]], [([[1.0]], "1.5")], InvalidValueError, "delay tau1 must be a finite non-negative number; got a str"),
        ([[1.0]], [([[1.0]], True)], InvalidValueError, "delay tau1 must be a finite non-negative number; got a bool"),
        ([[1.0]], [([[1.0]], None)], InvalidValueError, "delay tau1 .* got None"),
        ([[1e300]], [], InvalidValueError, "A0 has entries of magnitude 1e\\+300"),
        ([[1.0]], [([[-1e300]], 1.0)], InvalidValueError, "A1 has entries of magnitude"),
    ],
)
def test_delay_system_rejects_non_numbers_and_extremes(A0, terms, exc, match):
    with pytest.raises(exc, match=match):
        DelaySystem(A0, terms)


def test_plants_reject_empty_and_strings():
    with pytest.raises(DimensionError, match="matrix A must have at least one row"):
        DelayedFeedbackPlant(A=np.zeros((0, 0)), B=np.zeros((0, 1)))
    with pytest.raises(InvalidValueError, match="delay tau_a .* got a string"):
        DelayedFeedbackPlant.scalar(2, 1, tau_a="0.3")
    with pytest.raises(InvalidValueError, match="matrix A must hold real numbers; got a boolean"):
        UncertainPlant(A=[[True]], B=[[1.0]], dB=[[1.0]])
