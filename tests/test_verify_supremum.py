"""The supremum over all LTI controllers (synth.verify.supremum) against outside oracles.

Oracles that share no code with the Pick-matrix implementation:

* closed forms (first-order plants, gain uncertainty ``dB = c B``, a first-order
  plant with ``dA != 0``);
* the Schwarz-Pick inequality for two points (pseudo-hyperbolic distances) and
  the Schur-Caratheodory condition ``|G'(0)| <= 1 - |G(0)|^2`` for one double
  point, with ``psi`` computed from ``numpy.roots`` of ``w z^2 - 2 z + w``;
* the values of ``T = -trace((sI - M0)^-1 M1)`` for random stabilizing static and
  dynamic controllers (the invariance the derivation claims), derivatives by
  finite differences;
* a brute-force fixed-order search whose certified Lemma 2.1 intervals
  (``synth.tolerable_bound``) must never exceed the supremum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize
from scipy.signal import place_poles

import synth.verify.supremum as sup_mod
from synth import UncertainPlant
from synth.controllers import DynamicController, StaticGain, uncertain_closed_loop
from synth.errors import InvalidValueError
from synth.verify import tolerable_bound, tolerable_supremum

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX22 = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])
EX23 = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                      dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])


def _psi(w):
    """Root of ``w z^2 - 2 z + w`` inside the unit disk (``phi(z) = w``)."""
    if w == 0:
        return 0.0
    z = np.roots([w, -2.0, w])
    return z[np.argmin(np.abs(z))]


def _T(M0, M1, s):
    return -np.trace(np.linalg.solve(s * np.eye(len(M0)) - M0, M1))


def _random_controller(plant, order, rng, decay=0.0):
    n = plant.n
    for _ in range(500):
        F = -place_poles(plant.A, plant.B, -decay - rng.uniform(0.5, 4.0, n)).gain_matrix
        if order == 0:
            c = StaticGain(F + 0.1 * rng.standard_normal(F.shape))
        else:
            Ac = -np.diag(rng.uniform(0.5, 3.0, order)) + 0.3 * rng.standard_normal((order, order))
            c = DynamicController(Ac=Ac, Bc=rng.standard_normal((order, n)),
                                  Cc=0.5 * rng.standard_normal((plant.m, order)), Dc=F)
        M0, _ = uncertain_closed_loop(plant, c)
        if np.max(np.linalg.eigvals(M0).real) < -decay - 1e-3:
            return c
    raise RuntimeError("no stabilizing controller drawn")


@pytest.mark.parametrize("a,b,db", [(1.0, 2.0, 1.0), (0.3, -1.5, 0.7), (4.0, 1.0, -3.0), (-0.2, 1.0, 0.5)])
@pytest.mark.parametrize("decay", [0.0, 0.5])
def test_first_order_closed_form(a, b, db, decay):
    """``x' = a x + (b + r db) u``: ``sup R = |b / db|`` when ``a > -decay`` (``k -> -inf sign(b)``), else inf (``k = 0``)."""
    s = tolerable_supremum(UncertainPlant(A=[[a]], B=[[b]], dB=[[db]]), decay)
    if a <= -decay:
        assert s.value == math.inf and s.certificate.certified
        return
    np.testing.assert_allclose(s.value, abs(b / db), rtol=1e-9)
    assert s.certificate.certified and not s.attained
    f = s.certificate.figures
    assert f["R_lo"] <= abs(b / db) <= f["R_hi"] * (1 + 1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gain_uncertainty_dB_parallel_to_B(seed):
    """``B(r) = (1 + c r) B``: state feedback has an unbounded gain margin, so ``sup R = 1/|c|``."""
    rng = np.random.default_rng(seed)
    n = 2 + seed % 2
    A = rng.standard_normal((n, n)) + 1.5 * np.eye(n)  # several unstable poles
    B = rng.standard_normal((n, 1))
    c = rng.uniform(0.3, 2.0)
    s = tolerable_supremum(UncertainPlant(A=A, B=B, dB=c * B))
    assert s.data.points, "the unstable poles must be interpolation points"
    np.testing.assert_allclose(s.value, 1 / c, rtol=1e-8)


@pytest.mark.parametrize("a,b,e,f,g", [(1.0, 1.0, 1.0, 0.5, 1.0), (2.0, 1.0, 0.5, -1.0, 2.0),
                                       (0.2, 1.0, 1.0, 1.0, 1.0)])
def test_first_order_with_dA(a, b, e, f, g):
    """``x' = (a + r e f) x + (b + r e g) u``: zero ``s0 = a - b f / g``; ``sup = |b/(e g)|`` iff ``s0 > 0``.

    Cross-checked by the best static gain over a scan (static gains approach the supremum here).
    """
    p = UncertainPlant(A=[[a]], B=[[b]], dA=[[e * f]], dB=[[e * g]])
    s = tolerable_supremum(p)
    s0 = a - b * f / g
    if s0 > 0:
        np.testing.assert_allclose(s.value, abs(b / (e * g)), rtol=1e-9)
        k = -np.logspace(0, 6, 400) * np.sign(b)
        R = np.where(a + b * k < 0, -(a + b * k) / np.abs(e * (f + g * k)), 0.0)
        assert R.max() <= s.value * (1 + 1e-9) and R.max() > 0.99 * s.value
    else:
        assert s.value == math.inf


def test_unstable_pole_is_no_point_when_dA_moves_it():
    """``x' = (1 + r) x + u`` tolerates every ``R`` (gain ``k -> -inf``): no value of T is fixed."""
    s = tolerable_supremum(UncertainPlant(A=[[1.0]], B=[[1.0]], dA=[[1.0]]))
    assert s.value == math.inf and not s.data.points


def _two_point_oracle(s1, s2, t1, t2, decay):
    rho = abs((s1 - s2) / (s1 + np.conj(s2) + 2 * decay))

    def gap(R):
        g1, g2 = _psi(R * t1), _psi(R * t2)
        return rho - abs((g1 - g2) / (1 - g1 * np.conj(g2)))

    return brentq(gap, 1e-6, 50.0, xtol=1e-14)


@pytest.mark.parametrize("plant", [EX21, EX23], ids=["ex2_1", "ex2_3"])
@pytest.mark.parametrize("decay", [0.0, 1e-3, 0.3])
def test_conjugate_pair_schwarz_pick(plant, decay):
    rng = np.random.default_rng(3)
    lam = [z for z in np.linalg.eigvals(plant.A) if z.imag > 0][0]
    M0, M1 = uncertain_closed_loop(plant, _random_controller(plant, 1, rng, decay))
    t = _T(M0, M1, lam)
    R = _two_point_oracle(lam, np.conj(lam), t, np.conj(t), decay)
    np.testing.assert_allclose(tolerable_supremum(plant, decay).value, R, rtol=1e-8)


def test_ex2_1_closed_form():
    np.testing.assert_allclose(tolerable_supremum(EX21).value, 2 * math.sqrt(2) - 1, rtol=1e-9)


def test_two_real_poles_schwarz_pick():
    A = np.diag([1.0, 3.0])
    B = np.array([[1.0], [1.0]])
    p = UncertainPlant(A=A, B=B, dB=[[0.5], [-0.8]])
    t1, t2 = 0.5 / 1.0, -0.8 / 1.0  # (w^T dB) / (w^T B) with w = e1, e2
    R = _two_point_oracle(1.0, 3.0, t1, t2, 0.0)
    np.testing.assert_allclose(tolerable_supremum(p).value, R, rtol=1e-8)


@pytest.mark.parametrize("decay", [0.0, 1e-3])
def test_double_pole_schur_caratheodory(decay):
    """Ex 2.2: ``A`` has a Jordan block at 2, so ``T(2)`` and ``T'(2)`` are fixed (Hermite data)."""
    rng = np.random.default_rng(5)
    M0, M1 = uncertain_closed_loop(EX22, _random_controller(EX22, 2, rng))
    h = 1e-4
    t0 = _T(M0, M1, 2.0).real
    t1 = ((_T(M0, M1, 2.0 + h) - _T(M0, M1, 2.0 - h)) / (2 * h)).real
    a = 2.0 + decay  # s -> z = (s - 2) / (s + 2 + 2 decay) maps 2 to 0, ds/dz = 2a there

    def gap(R):
        g0 = _psi(R * t0)
        dpsi = 1.0 / (2 * (1 - g0 ** 2) / (1 + g0 ** 2) ** 2)  # 1 / phi'(g0)
        return (1 - abs(g0) ** 2) - abs(2 * a * dpsi * R * t1)

    R = brentq(gap, 1e-3, 2.9, xtol=1e-14)
    s = tolerable_supremum(EX22, decay)
    assert s.data.orders == (2,)
    np.testing.assert_allclose(s.value, R, rtol=1e-7)
    if decay == 0.0:
        np.testing.assert_allclose(s.value, math.sqrt(13) - 2, rtol=1e-9)


@pytest.mark.parametrize("plant", [EX21, EX22, EX23], ids=["ex2_1", "ex2_2", "ex2_3"])
def test_fixed_values_do_not_depend_on_the_controller(plant):
    data = sup_mod.interpolation_data(plant)
    rng = np.random.default_rng(11)
    for order in (0, 0, 1, 2, 3):
        M0, M1 = uncertain_closed_loop(plant, _random_controller(plant, order, rng))
        for s0, k, coeffs in zip(data.points, data.orders, data.taylor):
            np.testing.assert_allclose(_T(M0, M1, s0), coeffs[0], rtol=1e-7, atol=1e-10)
            if k > 1:
                h = 1e-4
                d = (_T(M0, M1, s0 + h) - _T(M0, M1, s0 - h)) / (2 * h)
                np.testing.assert_allclose(d, coeffs[1], rtol=1e-5, atol=1e-7)


def test_dA_case_fixed_values_random_plant():
    """``m = 1``, ``dA != 0``: the values at the invariant zeros are the same for every controller."""
    rng = np.random.default_rng(7)
    A = rng.standard_normal((3, 3)) + np.eye(3)
    B = rng.standard_normal((3, 1))
    e, f = rng.standard_normal(3), rng.standard_normal(3)
    p = UncertainPlant(A=A, B=B, dA=np.outer(e, f), dB=0.4 * e[:, None])
    data = sup_mod.interpolation_data(p)
    for order in (0, 1, 2):
        M0, M1 = uncertain_closed_loop(p, _random_controller(p, order, rng))
        for s0, coeffs in zip(data.points, data.taylor):
            np.testing.assert_allclose(_T(M0, M1, s0), coeffs[0], rtol=1e-7, atol=1e-10)


def test_two_inputs_generic_values_not_fixed_and_supremum_infinite():
    """``m = 2``, ``dA = 0``: ``T(lambda)`` moves with the controller; gains in ``null(g^T)`` tolerate any r."""
    rng = np.random.default_rng(2)
    A = np.array([[1.0, 1.0], [0.0, 2.0]])
    B = rng.standard_normal((2, 2))
    e, g = rng.standard_normal(2), rng.standard_normal(2)
    p = UncertainPlant(A=A, B=B, dB=np.outer(e, g))
    vals = {round(_T(*uncertain_closed_loop(p, _random_controller(p, 0, rng)), 1.0).real, 6) for _ in range(3)}
    assert len(vals) > 1
    assert tolerable_supremum(p).value == math.inf
    N = np.array([[-g[1]], [g[0]]])  # g^T N = 0
    K2 = -place_poles(A, B @ N, [-1.0, -2.0]).gain_matrix
    lo, hi = tolerable_bound(*uncertain_closed_loop(p, StaticGain(N @ K2)))
    assert min(-lo, hi) > 1e12  # M1 = dB N K2 is a rounding residue


def test_rank_two_uncertainty_not_covered():
    p = UncertainPlant(A=[[1.0, 0.0], [0.0, 2.0]], B=[[1.0], [1.0]], dA=np.eye(2))
    s = tolerable_supremum(p)
    assert math.isnan(s.value) and "rank > 1" in s.reason and s.certificate is None


def _brute_force_best(plant, order, rng, starts):
    """Best certified symmetric Lemma 2.1 bound over Nelder-Mead from random stabilizing starts."""
    n = plant.n

    def unpack(x):
        if order == 0:
            return StaticGain(x.reshape(1, n))
        i = 0
        Ac = x[i:i + order * order].reshape(order, order); i += order * order
        Bc = x[i:i + order * n].reshape(order, n); i += order * n
        Cc = x[i:i + order].reshape(1, order); i += order
        return DynamicController(Ac=Ac, Bc=Bc, Cc=Cc, Dc=x[i:].reshape(1, n))

    def quick(x):  # search objective: smallest |1/mu| over real eigenvalues of -(M0 (+) M0)^-1 (M1 (+) M1)
        if np.max(np.abs(x)) > 1e3:
            return 0.0
        M0, M1 = uncertain_closed_loop(plant, unpack(x))
        if np.max(np.linalg.eigvals(M0).real) >= 0:
            return 0.0
        eye = np.eye(len(M0))
        mu = np.linalg.eigvals(-np.linalg.solve(np.kron(M0, eye) + np.kron(eye, M0),
                                                np.kron(M1, eye) + np.kron(eye, M1)))
        real = np.abs(mu[np.abs(mu.imag) <= 1e-9 * (1 + np.abs(mu))].real)
        return float(1.0 / real.max()) if real.size and real.max() > 0 else 1e6

    def bound(x):  # the certified Lemma 2.1 interval
        M0, M1 = uncertain_closed_loop(plant, unpack(x))
        if np.max(np.linalg.eigvals(M0).real) >= 0:
            return 0.0
        lo, hi = tolerable_bound(M0, M1)
        return min(-lo, hi)

    best = 0.0
    for _ in range(starts):
        c = _random_controller(plant, order, rng)
        x0 = c.K.ravel() if order == 0 else np.r_[c.Ac.ravel(), c.Bc.ravel(), c.Cc.ravel(), c.Dc.ravel()]
        res = minimize(lambda x: -quick(x), x0, method="Nelder-Mead",
                       options={"maxfev": 300, "xatol": 1e-8, "fatol": 1e-10})
        best = max(best, bound(res.x))
    return best


@pytest.mark.parametrize("plant", [EX21, EX22], ids=["ex2_1", "ex2_2"])
def test_brute_force_fixed_order_never_exceeds(plant):
    rng = np.random.default_rng(0)
    s = tolerable_supremum(plant).value
    for order in (0, 1):
        best = _brute_force_best(plant, order, rng, starts=3)
        assert 0 < best <= s * (1 + 1e-9), (order, best, s)


def test_thesis_and_synth_designs_below_supremum():
    """The thesis's printed order-1 controller (2.25) is certified below the Ex 2.1 supremum."""
    c = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    lo, hi = tolerable_bound(*uncertain_closed_loop(EX21, c))
    assert min(-lo, hi) < tolerable_supremum(EX21).value


def test_mutation_wrong_psi_branch_is_caught(monkeypatch):
    """The other root of ``w z^2 - 2 z + w`` (``|z| > 1``) must break the closed form."""
    good = sup_mod.psi_series

    def wrong(t):
        g = good(t).copy()
        g[0] = 1.0 / g[0] if g[0] != 0 else g[0]
        return g

    monkeypatch.setattr(sup_mod, "psi_series", wrong)
    s = sup_mod.tolerable_supremum(UncertainPlant(A=[[1.0]], B=[[2.0]], dB=[[1.0]]))
    assert not np.isclose(s.value, 2.0, rtol=1e-6)


def test_mutation_missing_point_is_caught(monkeypatch):
    """Dropping one of the conjugate pair changes the Ex 2.1 value (the closed form catches it)."""
    good = sup_mod.interpolation_data

    def drop(plant, decay=0.0):
        d = good(plant, decay)
        return sup_mod.InterpolationData(d.points[:1], d.orders[:1], d.taylor[:1])

    monkeypatch.setattr(sup_mod, "interpolation_data", drop)
    assert not np.isclose(sup_mod.tolerable_supremum(EX21).value, 2 * math.sqrt(2) - 1, rtol=1e-6)


def test_bad_input_raises():
    with pytest.raises(InvalidValueError, match="decay"):
        tolerable_supremum(EX21, -1.0)
    with pytest.raises(InvalidValueError, match="plant"):
        tolerable_supremum(([[1.0]], [[1.0]]))


def test_uncontrollable_stable_mode_and_unstabilizable_plant():
    """A stable uncontrollable mode at -0.5 is no obstacle; an unstable one makes the plant not stabilizable."""
    ok = UncertainPlant(A=[[1.0, 0.0], [0.0, -0.5]], B=[[1.0], [0.0]], dB=[[0.5], [0.0]])
    np.testing.assert_allclose(tolerable_supremum(ok).value, 2.0, rtol=1e-9)   # |b / db| of the first state
    bad = UncertainPlant(A=[[1.0, 0.0], [0.0, 0.5]], B=[[1.0], [0.0]], dB=[[0.5], [0.0]])
    s = tolerable_supremum(bad)
    assert math.isnan(s.value) and "not stabilizable" in s.reason
