"""The general plant: output feedback y = C x(t - tau_s), state delays, affine uncertainty, zero delays.

Oracles: characteristic matrices written out from the equations (not from the builders),
python-control's delay-free feedback interconnection, finite differences for the Jacobian.
"""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

import synth
from synth import ArtificialDelayController, DelayedFeedbackPlant, DynamicController, StaticGain
from synth.controllers import delay_closed_loop, delay_closed_loop_jacobian
from synth.errors import DimensionError, InvalidValueError

RNG = np.random.default_rng(17)
N, M, P, NC = 3, 2, 1, 2
A = RNG.standard_normal((N, N))
B = RNG.standard_normal((N, M))
C = RNG.standard_normal((P, N))
A1 = RNG.standard_normal((N, N))
PLANT = DelayedFeedbackPlant(A, B, 0.3, 0.1, C=C, state_delays=((A1, 0.7),))
LAMS = (0.3 + 1.1j, -0.7 + 2.0j, 1.5 + 0.0j)


def _hand_delta(lam, ctrl, plant=PLANT):
    """Delta(lam) of the loop written out from x' = A x + A1 x(t-h) + B u(t-ta), y = C x(t-ts)."""
    ta, ts = plant.tau_a, plant.tau_s
    Ap = plant.A + sum((Ak * np.exp(-lam * h) for Ak, h in plant.state_delays), np.zeros((plant.n, plant.n)))
    Bd = plant.B * np.exp(-lam * ta)
    Cd = plant.C * np.exp(-lam * ts)
    n = plant.n
    if isinstance(ctrl, StaticGain):
        return lam * np.eye(n) - Ap - Bd @ ctrl.K @ Cd
    nc = ctrl.order
    if isinstance(ctrl, DynamicController):
        top = np.hstack([lam * np.eye(n) - Ap - Bd @ ctrl.Dc @ Cd, -Bd @ ctrl.Cc])
        bot = np.hstack([-ctrl.Bc @ Cd, lam * np.eye(nc) - ctrl.Ac])
    else:
        top = np.hstack([lam * np.eye(n) - Ap, -Bd @ ctrl.Cc])
        bot = np.hstack([-ctrl.Bc @ Cd, lam * np.eye(nc) - ctrl.Ac * np.exp(-lam * ctrl.tau_c)])
    return np.vstack([top, bot])


CONTROLLERS = [
    StaticGain(RNG.standard_normal((M, P))),
    DynamicController(RNG.standard_normal((NC, NC)), RNG.standard_normal((NC, P)),
                      RNG.standard_normal((M, NC)), RNG.standard_normal((M, P))),
    ArtificialDelayController(Ac=RNG.standard_normal((M, M)), Bc=RNG.standard_normal((M, P)), tau_c=0.45),
]


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=["static", "dynamic", "artificial-delay"])
def test_output_feedback_loop_matches_the_equations(ctrl):
    loop = delay_closed_loop(PLANT, ctrl)
    for lam in LAMS:
        assert_allclose(loop.char_matrix(lam), _hand_delta(lam, ctrl), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=["static", "dynamic", "artificial-delay"])
def test_jacobian_is_the_derivative_with_output_and_state_delays(ctrl):
    loop = delay_closed_loop(PLANT, ctrl)
    J = delay_closed_loop_jacobian(PLANT, ctrl)
    p0 = ctrl.parameters
    assert len(J) == p0.size
    lam, h = 0.2 + 0.9j, 1e-6
    for j, Dj in enumerate(J):
        assert Dj.delays == loop.delays  # the same delay structure as the loop
        e = np.zeros(p0.size)
        e[j] = h
        fd = (_hand_delta(lam, ctrl.with_parameters(p0 + e)) - _hand_delta(lam, ctrl.with_parameters(p0 - e))) / (2 * h)
        assert_allclose(Dj.char_matrix(lam) - lam * np.eye(loop.n), fd, atol=1e-7)


def _old_static(plant, K):
    # the state-feedback loop as built before C existed: x' = A x + B K x(t - ta - ts)
    return synth.DelaySystem(plant.A, [(plant.B @ K, plant.tau_a + plant.tau_s)])


def test_identity_C_gives_the_state_feedback_loops_unchanged():
    p = DelayedFeedbackPlant(A, B, 0.2, 0.15)
    q = DelayedFeedbackPlant(A, B, 0.2, 0.15, C=np.eye(N))
    assert p.p == N and p.state_feedback and q.state_feedback
    K = RNG.standard_normal((M, N))
    assert delay_closed_loop(p, StaticGain(K)) == _old_static(p, K)
    assert delay_closed_loop(q, StaticGain(K)) == _old_static(p, K)
    c = DynamicController(-np.eye(2), RNG.standard_normal((2, N)), RNG.standard_normal((M, 2)),
                          RNG.standard_normal((M, N)))
    assert delay_closed_loop(p, c) == delay_closed_loop(q, c)
    # the thesis's Example 3.4 loop, eq. (3.14) literally
    s = delay_closed_loop(DelayedFeedbackPlant.scalar(2, 1, 0.3565, 0.3565),
                          ArtificialDelayController.scalar(-13.9439, -6.9719, 0.3565))
    assert s.delays == (0.3565,)
    assert s.A0.tolist() == [[2.0, 0.0], [0.0, 0.0]]
    assert s.matrices[0].tolist() == [[0.0, 1.0], [-6.9719, -13.9439]]


def test_zero_delay_output_feedback_matches_python_control():
    # two-mass-spring 1/(s^2 (s^2 + 2)) in companion form, measuring only the output: p = 1 < n = 4
    G = control.tf([1.0], [1.0, 0.0, 2.0, 0.0, 0.0])
    ss = control.ss(G)
    plant = synth.delayed_plant(ss)  # C taken from the StateSpace
    assert (plant.n, plant.m, plant.p, plant.tau_a, plant.tau_s) == (4, 1, 1, 0.0, 0.0)
    c = DynamicController(RNG.standard_normal((2, 2)), RNG.standard_normal((2, 1)),
                          RNG.standard_normal((1, 2)), RNG.standard_normal((1, 1)))
    loop = delay_closed_loop(plant, c)
    assert loop.delays == ()  # every delay folded into A0
    K = control.ss(c.Ac, c.Bc, c.Cc, c.Dc)
    ref = np.sort_complex(control.poles(control.feedback(ss, K, sign=1)))
    got = np.sort_complex(np.linalg.eigvals(loop.A0))
    assert_allclose(got, ref, atol=1e-8)
    # and the certified abscissa of the ODE is the largest real part
    assert_allclose(synth.spectral_abscissa(loop), ref.real.max(), atol=1e-8)


def test_static_output_feedback_of_a_double_integrator():
    # y = position, u = -k y: x'' = -k x, roots +- j sqrt(k)
    plant = DelayedFeedbackPlant([[0, 1], [0, 0]], [[0], [1]], C=[[1, 0]])
    loop = delay_closed_loop(plant, StaticGain([[-4.0]]))
    assert_allclose(np.sort(np.linalg.eigvals(loop.A0).imag), [-2.0, 2.0], atol=1e-12)
    with pytest.raises(DimensionError, match=r"expected \(1, 1\).*p=1 measurements"):
        delay_closed_loop(plant, StaticGain([[-4.0, -1.0]]))


def test_at_r_is_the_nominal_plant_at_that_parameter():
    dA, dB = RNG.standard_normal((N, N)), RNG.standard_normal((N, M))
    p = DelayedFeedbackPlant(A, B, 0.1, 0.0, C=C, dA=dA, dB=dB)
    assert p.uncertain and not PLANT.uncertain
    q = p.at(0.37)
    assert_allclose(q.A, A + 0.37 * dA, rtol=0, atol=0)
    assert_allclose(q.B, B + 0.37 * dB, rtol=0, atol=0)
    assert not q.uncertain and np.array_equal(q.C, C) and q.tau_a == 0.1
    assert p.at(0.0) == DelayedFeedbackPlant(A, B, 0.1, 0.0, C=C)
    assert np.array_equal(p.with_delays(tau_s=0.2).dA, p.dA)  # with_delays keeps everything else


def test_plant_validation_names_the_field():
    with pytest.raises(DimensionError, match="matrix C has the wrong number of columns; expected 3 instead of 2"):
        DelayedFeedbackPlant(A, B, C=[[1.0, 0.0]])
    with pytest.raises(DimensionError, match="matrix dB has the wrong number of columns"):
        DelayedFeedbackPlant(A, B, dB=np.zeros((N, 3)))
    with pytest.raises(DimensionError, match="matrix dA has the wrong number of rows"):
        DelayedFeedbackPlant(A, B, dA=np.zeros((2, N)))
    with pytest.raises(DimensionError, match=r"matrix state_delays\[1\].A"):
        DelayedFeedbackPlant(A, B, state_delays=((np.eye(2), 0.5),))
    with pytest.raises(InvalidValueError, match=r"delay state_delays\[1\].h must be finite and non-negative"):
        DelayedFeedbackPlant(A, B, state_delays=((np.eye(N), -0.5),))
    with pytest.raises(InvalidValueError, match="matrix C contains NaN"):
        DelayedFeedbackPlant(A, B, C=[[np.nan, 0, 0]])


def test_problem_file_plant_with_C_dA_dB_and_state_delays():
    from synth.problems import problem_from_dict

    data = {"name": "x", "kind": "delay",
            "plant": {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "dB": np.ones((N, M)).tolist(),
                      "state_delays": [{"h": 0.7, "A": A1.tolist()}]},
            "delays": {"tau_a": 0.3, "tau_s": 0.1}, "synthesis": {"family": "static"}}
    pr = problem_from_dict(data)
    assert pr.plant == DelayedFeedbackPlant(A, B, 0.3, 0.1, C=C, dB=np.ones((N, M)), state_delays=((A1, 0.7),))
    bad = {**data, "plant": {**data["plant"], "C": [[1.0, 2.0]]}}
    with pytest.raises(synth.errors.ProblemFileError, match="C has the wrong number of columns; expected 3"):
        problem_from_dict(bad)
