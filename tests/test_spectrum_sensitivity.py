"""Root and abscissa sensitivities of synth.spectrum against finite differences and thesis eq. (3.20)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import (
    ArtificialDelayController,
    DelayedFeedbackPlant,
    DelaySystem,
    delay_closed_loop,
    delay_closed_loop_jacobian,
)
from synth.errors import DimensionError, InvalidValueError
from synth.spectrum import (
    AbscissaGradient,
    abscissa_gradient,
    delay_sensitivity,
    rightmost_roots,
    root_sensitivity,
    spectral_abscissa,
)

TAU = 0.3565
PLANT = DelayedFeedbackPlant.scalar(2.0, 1.0, TAU, TAU)
EX34 = ArtificialDelayController.scalar(a_c=-13.9439, b_c=-6.9719, tau_c=TAU)  # thesis Example 3.4


def nearest_root(system, z):
    r = rightmost_roots(system, count=8, certify=False)
    return r.roots[np.argmin(np.abs(r.roots - z))]


def fd_root(controller, lam, j, h=1e-6):
    p = controller.parameters
    out = []
    for sgn in (+1, -1):
        q = p.copy()
        q[j] += sgn * h
        out.append(nearest_root(delay_closed_loop(PLANT, controller.with_parameters(q)), lam))
    return (out[0] - out[1]) / (2 * h)


@pytest.mark.parametrize("which", [0, 1, 2])
def test_root_sensitivity_matches_finite_differences(which):
    s = delay_closed_loop(PLANT, EX34)
    r = rightmost_roots(s, count=6)
    lam = r.roots[r.roots.imag >= 0][which]
    J = delay_closed_loop_jacobian(PLANT, EX34)
    g = root_sensitivity(s, lam, J)
    fd = np.array([fd_root(EX34, lam, j) for j in range(2)])
    assert_allclose(g, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("k1, k2", [(-6.9719, -13.9439), (-13.9439, -6.9719)], ids=["as-printed", "swapped"])
def test_thesis_eq_3_20_bordered_system_gives_the_same_sensitivity(k1, k2):
    # eq. (3.20): [[Delta, Delta' v], [dn/dv^T, 0]] [dv/dk_j; dlam/dk_j] = [B v^T e_j e^{-lam tau}; 0]
    # with Delta(lam) = lam I - A - BK e^{-lam tau}, A = [[2,0],[0,0]], BK = [[0, 1], [k1, k2]],
    # K = [k1, k2] = [b_c, a_c] (Appendix C.1), B = [0; 1].
    A = np.array([[2.0, 0.0], [0.0, 0.0]])
    BK = np.array([[0.0, 1.0], [k1, k2]])
    B = np.array([[0.0], [1.0]])
    ctrl = ArtificialDelayController.scalar(a_c=k2, b_c=k1, tau_c=TAU)
    s = delay_closed_loop(PLANT, ctrl)
    assert_allclose(s.A0, A)
    assert_allclose(s.matrices[0], BK)  # all delays equal: a single delayed term, eq. (3.14)
    lam = rightmost_roots(s, count=2).roots[0]
    E = np.exp(-lam * TAU)
    Delta = lam * np.eye(2) - A - BK * E
    dDelta = np.eye(2) + BK * TAU * E
    _, _, Vh = np.linalg.svd(Delta)
    v = Vh[-1].conj()
    # normalisation n(v) = c^T v - 1 with a fixed c (Appendix C.1 takes c from the previous
    # iterate's eigenvector); any c with c^T v != 0 gives the same d lam/dk
    n_v = np.array([1.0, 0.5])
    bordered = np.zeros((3, 3), complex)
    bordered[:2, :2] = Delta
    bordered[:2, 2] = dDelta @ v
    bordered[2, :2] = n_v
    thesis = []
    for j in range(2):
        rhs = np.zeros(3, complex)
        rhs[:2] = (B @ (v[j : j + 1])) * E  # B v^T e_j e^{-lam tau}
        thesis.append(np.linalg.solve(bordered, rhs)[2])
    ours = root_sensitivity(s, lam, delay_closed_loop_jacobian(PLANT, ctrl))  # d/d[a_c, b_c]
    assert_allclose([ours[1], ours[0]], thesis, rtol=1e-10)  # k1 = b_c, k2 = a_c


def test_delay_sensitivity_matches_finite_differences():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25)
    s = delay_closed_loop(p, ArtificialDelayController.scalar(-5.2229, -10.4469, 0.34))
    lam = rightmost_roots(s, count=3).roots[1]  # the complex pair's upper root
    g = delay_sensitivity(s, lam)
    h = 1e-6
    for k in range(len(s.delays)):
        def shifted(d):
            taus = list(s.delays)
            taus[k] += d
            return DelaySystem(s.A0, list(zip(s.matrices, taus)))
        fd = (nearest_root(shifted(h), lam) - nearest_root(shifted(-h), lam)) / (2 * h)
        assert_allclose(g[k], fd, rtol=1e-6, atol=1e-8)


def test_scalar_delay_sensitivity_analytic():
    # x' = b x(t - tau): lam = W(b tau)/tau, d lam/d tau = -lam^2 / (1 + lam tau)
    s = DelaySystem([[0.0]], [([[-2.0]], 0.7)])
    for lam in rightmost_roots(s, count=4).roots:
        assert_allclose(delay_sensitivity(s, lam)[0], -lam**2 / (1 + 0.7 * lam), rtol=1e-11)


def test_abscissa_gradient_matches_finite_differences():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25)
    c = ArtificialDelayController.scalar(-5.0, -9.0, 0.34)
    s = delay_closed_loop(p, c)
    J = delay_closed_loop_jacobian(p, c)
    g = abscissa_gradient(s, J)
    assert isinstance(g, AbscissaGradient) and g.success and g.smooth, g.message
    h = 1e-6
    fd = []
    for j in range(2):
        q1, q2 = c.parameters.copy(), c.parameters.copy()
        q1[j] += h
        q2[j] -= h
        fd.append((spectral_abscissa(delay_closed_loop(p, c.with_parameters(q1)))
                   - spectral_abscissa(delay_closed_loop(p, c.with_parameters(q2)))) / (2 * h))
    assert_allclose(g.gradient, fd, rtol=1e-6, atol=1e-9)
    assert_allclose(g.abscissa, spectral_abscissa(s), rtol=1e-12)


def test_nonsmooth_when_a_pair_and_a_real_root_are_active():
    lam = rightmost_roots(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), count=1).roots[0]
    # decoupled: x1' = -x1(t-1) (pair at lam), x2' = Re(lam) x2 (real root at Re(lam))
    s = DelaySystem(np.diag([0.0, lam.real]), [(np.diag([-1.0, 0.0]), 1.0)])
    J = [DelaySystem(np.diag([0.0, 1.0]), [(np.zeros((2, 2)), 1.0)])]
    g = abscissa_gradient(s, J)
    assert g.active_roots.size == 3 and not g.smooth
    # the real root has d lam/dp = 1 (it is p itself); the pair does not move
    i_real = np.flatnonzero(g.active_roots.imag == 0)[0]
    assert_allclose(g.sensitivities[i_real], [1.0], rtol=1e-9)


def test_non_simple_root_gives_nan():
    # x' = x - x(t-1) has a double root at 0
    s = DelaySystem([[1.0]], [([[-1.0]], 1.0)])
    g = root_sensitivity(s, 0.0, [DelaySystem([[1.0]])])
    assert np.all(np.isnan(g))


def test_bad_input_raises():
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    d = [DelaySystem([[0.0]], [([[1.0]], 1.0)])]
    with pytest.raises(InvalidValueError, match="is not a characteristic root"):
        root_sensitivity(s, 1.0 + 1.0j, d)
    with pytest.raises(InvalidValueError, match="system must be a DelaySystem"):
        root_sensitivity(np.eye(1), 0.0, d)
    with pytest.raises(InvalidValueError, match=r"derivatives\[0\] must be a DelaySystem"):
        root_sensitivity(s, rightmost_roots(s, count=1).roots[0], [np.eye(1)])
    with pytest.raises(DimensionError, match=r"derivatives\[0\] has n=2; expected n=1"):
        root_sensitivity(s, rightmost_roots(s, count=1).roots[0], [DelaySystem(np.eye(2))])
    with pytest.raises(InvalidValueError, match="lam must be finite"):
        delay_sensitivity(s, complex("nan"))
    with pytest.raises(InvalidValueError, match="active_tol must be a finite number >= 0"):
        abscissa_gradient(s, d, active_tol=-1.0)
