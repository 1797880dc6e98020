"""synth.hinf_norm against outside oracles: python-control (SLICOT AB13DD) and brute-force sweeps.

The brute-force oracle evaluates ``G(jw)`` from the matrices in the test
itself (not through synth), on a dense grid refined by
``scipy.optimize.minimize_scalar``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import synth
from synth import DelaySystem
from synth.errors import DimensionError, InvalidValueError
from synth.verify import Status
from synth.verify.hinf import _bound, _bounds, _Evaluator

control = pytest.importorskip("control")


def _G(w, A0, terms, B, C, D, Bd=(), Cd=()):
    """G(jw) straight from the formula (the oracle's own code)."""
    s = 1j * w
    M = s * np.eye(len(A0)) - np.asarray(A0, float)
    for Ak, tk in terms:
        M = M - np.asarray(Ak, float) * np.exp(-s * tk)
    Bw = np.asarray(B, complex) + sum((np.asarray(Bi) * np.exp(-s * h) for Bi, h in Bd), 0)
    Cw = np.asarray(C, complex) + sum((np.asarray(Ci) * np.exp(-s * g) for Ci, g in Cd), 0)
    return Cw @ np.linalg.solve(M, Bw) + np.asarray(D, float)


def _sv_many(ws, A0, terms, B, C, D, Bd=(), Cd=()):
    """sigma_max(G(jw)) on an array of frequencies, vectorized (the oracle's own code)."""
    s = 1j * np.asarray(ws, float)[:, None, None]
    M = s * np.eye(len(A0)) - np.asarray(A0, float)
    for Ak, tk in terms:
        M = M - np.asarray(Ak, float) * np.exp(-s * tk)
    Bw = np.asarray(B, complex) + sum((np.asarray(Bi) * np.exp(-s * h) for Bi, h in Bd), 0 * s)
    Cw = np.asarray(C, complex) + sum((np.asarray(Ci) * np.exp(-s * g) for Ci, g in Cd), 0 * s)
    return np.linalg.svd(Cw @ np.linalg.solve(M, Bw) + np.asarray(D, float), compute_uv=False)[:, 0]


def _brute_peak(f, wmax, n=60_000):
    ws = np.linspace(0.0, wmax, n)
    vals = np.array(f(ws))
    best = float(vals.max())
    dw = ws[1] - ws[0]
    for i in np.argsort(vals)[::-1][:8]:
        res = minimize_scalar(lambda w: -float(f(w)), bounds=(max(ws[i] - dw, 0.0), ws[i] + dw), method="bounded",
                              options={"xatol": 1e-13})
        best = max(best, -float(res.fun))
    return best


def _random_stable(rng, n, m, p, with_d):
    A = rng.standard_normal((n, n))
    A = A - (np.max(np.linalg.eigvals(A).real) + 0.2 + rng.random()) * np.eye(n)
    B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if with_d else np.zeros((p, m))
    return A, B, C, D


@pytest.mark.parametrize("seed,n,m,p,with_d", [(0, 2, 1, 1, False), (1, 3, 2, 2, True), (2, 4, 1, 3, False),
                                               (3, 5, 3, 2, True), (4, 6, 2, 2, False), (5, 3, 1, 1, True)])
def test_delay_free_matches_python_control(seed, n, m, p, with_d):
    A, B, C, D = _random_stable(np.random.default_rng(seed), n, m, p, with_d)
    ref = float(control.linfnorm(control.ss(A, B, C, D))[0])
    r = synth.hinf_norm(DelaySystem(A, B=B, C=C, D=D))
    assert r.status is Status.CERTIFIED
    assert r.lower <= r.upper <= r.lower * (1 + 1e-3)
    np.testing.assert_allclose(r.value, ref, rtol=1e-7)
    assert r.upper >= ref * (1 - 1e-9)
    if math.isfinite(r.frequency):
        np.testing.assert_allclose(np.linalg.svd(_G(r.frequency, A, [], B, C, D), compute_uv=False)[0], r.value,
                                   rtol=1e-12)


def test_sup_at_infinity_is_sigma_max_of_d():
    # G = (s + 1)/(s + 2) = 1 - 1/(s + 2): |G(jw)| < 1, -> 1 as w -> inf
    r = synth.hinf_norm(DelaySystem([[-2.0]], B=[[1.0]], C=[[-1.0]], D=[[1.0]]))
    ref = float(control.linfnorm(control.ss([[-2.0]], [[1.0]], [[-1.0]], [[1.0]]))[0])
    assert r.certified and r.frequency == math.inf
    np.testing.assert_allclose(r.value, ref, rtol=1e-9)
    assert r.upper >= 1.0
    f = r.certificate.figures  # the tail bound holds beyond W, where |G| -> ||D|| = 1 (brute force)
    tail = [abs(_G(w, [[-2.0]], [], [[1.0]], [[-1.0]], [[1.0]])[0, 0]) for w in np.geomspace(f["W"], 1e4 * f["W"], 500)]
    assert max(tail) <= f["tail_bound"] <= r.upper


@pytest.mark.parametrize("a,b,tau", [(2.0, 1.0, 1.0), (1.0, -0.5, 2.0), (0.5, 1.0, 0.5), (3.0, 2.5, 0.8),
                                     (0.2, 0.3, 3.0)])
def test_scalar_delay_system_against_brute_force_sweep(a, b, tau):
    r = synth.hinf_norm(DelaySystem([[-a]], [([[-b]], tau)], B=[[1.0]], C=[[1.0]]))
    assert r.certified
    peak = _brute_peak(lambda w: 1.0 / np.abs(1j * w + a + b * np.exp(-1j * w * tau)), 4.0 * (a + abs(b)) + 20.0,
                       n=400_000)
    assert r.upper >= peak * (1 - 1e-12)  # the worst defect: a certified value below the true peak
    np.testing.assert_allclose(r.value, peak, rtol=1e-7)


def test_sharp_peak_with_delayed_damping_and_io_delays():
    # x'' + 0.004 x'(t - 0.3) + x = u(t - 0.5) (+ a second, delayed input); z = x(t - 0.2) + 0.1 x' + D w
    A0 = [[0.0, 1.0], [-1.0, 0.0]]
    terms = [([[0.0, 0.0], [0.0, -0.004]], 0.3)]
    B = [[0.0, 0.0], [0.0, 1.0]]
    Bd = [([[0.0, 0.0], [1.0, 0.0]], 0.5)]
    C = [[0.0, 0.1]]
    Cd = [([[1.0, 0.0]], 0.2)]
    D = [[0.0, 0.3]]
    s = DelaySystem(A0, terms, B=B, C=C, D=D, B_delayed=Bd, C_delayed=Cd)
    r = synth.hinf_norm(s)
    assert r.certified, r.certificate.message
    f = lambda w: float(np.linalg.svd(_G(w, A0, terms, B, C, D, Bd, Cd), compute_uv=False)[0])  # noqa: E731
    ws = np.linspace(0.98, 1.02, 40_001)
    vals = _sv_many(ws, A0, terms, B, C, D, Bd, Cd)
    i = int(np.argmax(vals))
    peak = -minimize_scalar(lambda w: -f(w), bounds=(ws[i - 1], ws[i + 1]), method="bounded",
                            options={"xatol": 1e-14}).fun
    assert peak > 100  # really sharp
    assert r.upper >= peak * (1 - 1e-12)
    np.testing.assert_allclose(r.value, peak, rtol=1e-7)


def test_lightly_damped_ode_against_python_control():
    for zeta in (1e-2, 1e-4):
        A, B, C = [[0.0, 1.0], [-4.0, -4.0 * zeta]], [[0.0], [1.0]], [[1.0, 0.0]]
        ref = float(control.linfnorm(control.ss(A, B, C, 0))[0])
        r = synth.hinf_norm(DelaySystem(A, B=B, C=C))
        assert r.certified and r.upper >= ref * (1 - 1e-9)
        np.testing.assert_allclose(r.value, ref, rtol=1e-7)


def test_unstable_system_has_no_number():
    r = synth.hinf_norm(DelaySystem([[0.5]], [([[-0.1]], 1.0)], B=[[1.0]], C=[[1.0]]))
    assert r.status is Status.FAILED and r.value is None and r.upper is None and r.lower is None
    assert "unstable" in r.certificate.message and "infinite" in r.certificate.message


def test_too_small_budget_is_not_certified_but_upper_still_bounds_the_peak():
    A, B, C = [[0.0, 1.0], [-1.0, -2e-3]], [[0.0], [1.0]], [[1.0, 0.0]]
    ref = float(control.linfnorm(control.ss(A, B, C, 0))[0])
    r = synth.hinf_norm(DelaySystem(A, B=B, C=C), grid=8, max_evaluations=100)
    assert r.status is Status.INACCURATE
    assert r.upper >= ref and r.lower <= ref * (1 + 1e-12)


def test_certificate_figures_are_the_constants_of_the_bound():
    A1 = np.array([[0.3, -0.2], [0.1, 0.4]])
    B1 = np.array([[1.0], [0.5]])
    s = DelaySystem([[-3.0, 1.0], [0.0, -2.0]], [(A1, 0.7)], B=[[0.0], [1.0]], C=[[1.0, 1.0]],
                    B_delayed=[(B1, 0.4)], D=[[0.2]])
    r = synth.hinf_norm(s)
    f = r.certificate.figures
    assert r.certified
    np.testing.assert_allclose(f["L"], 1 + 0.7 * np.linalg.norm(A1, 2), rtol=1e-14)
    np.testing.assert_allclose(f["LB"], 0.4 * np.linalg.norm(B1, 2), rtol=1e-14)
    # the tail bound holds beyond W (brute force) and enters the upper bound
    W = f["W"]
    tail_samples = _sv_many(np.geomspace(W, 1e3 * W, 20_000), s.A0, s.terms, s.B, s.C, s.D, s.B_delayed)
    assert tail_samples.max() <= f["tail_bound"] <= r.lower * (1 + 1e-3)
    assert r.upper >= f["tail_bound"]
    assert f["intervals"] > 0 and f["evaluations"] >= f["intervals"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_interval_bound_encloses_sigma_max_between_samples(seed):
    """_bound over [w, w +- h] must exceed sigma_max(G) everywhere there (dense check, oracle formula)."""
    rng = np.random.default_rng(seed)
    A, B, C, _ = _random_stable(rng, 2, 1, 1, False)
    A1 = 0.5 * rng.standard_normal((2, 2))
    Bd = [(rng.standard_normal((2, 1)), 0.7)]
    Cd = [(rng.standard_normal((1, 2)), 0.4)]
    s = DelaySystem(A - 0.6 * np.eye(2), [(A1, 1.5)], B=B, C=C, B_delayed=Bd, C_delayed=Cd)
    if synth.spectral_abscissa(s.state_system()) >= 0:
        pytest.skip("random draw unstable")
    f = synth.hinf_norm(s).certificate.figures
    consts = {k: f[k] for k in ("L", "L2", "LB", "LB2", "LC", "LC2")}
    centers = np.linspace(0.0, 5.0, 26)
    d = _Evaluator(s)(centers)
    for h in (0.05, 0.3):
        hh = np.full(centers.size, h)
        for sign in (1.0, -1.0):
            bound = _bound(hh, d, consts, sign)
            for k, w in enumerate(centers):
                near = _sv_many(np.linspace(w, w + sign * h, 201), s.A0, s.terms, s.B, s.C, s.D, Bd, Cd)
                assert near.max() <= bound[k]


@pytest.mark.parametrize("case", ["ode", "delay", "damped"])
def test_each_interval_bound_encloses_on_near_tight_cases(case):
    """The first-order and the second-order bound each hold alone, where they are nearly tight."""
    if case == "ode":  # |G'| = |G|^2 |w| / |jw + a|: the Lipschitz bound is tight up to ~1.7
        s = DelaySystem([[-1.0]], B=[[1.0]], C=[[1.0]])
    elif case == "delay":  # tau b = 1: M'(0) = 0, G'' is M''/M^2 = tau^2 b / M^2 (the L2 term)
        s = DelaySystem([[-4.0]], [([[-1.0 / 3.0]], 3.0)], B=[[1.0]], C=[[1.0]])
    else:
        s = DelaySystem([[0.0, 1.0], [-1.0, -0.1]], B=[[0.0], [1.0]], C=[[1.0, 0.0]])
    f = synth.hinf_norm(s).certificate.figures
    consts = {k: f[k] for k in ("L", "L2", "LB", "LB2", "LC", "LC2")}
    centers = np.linspace(0.0, 3.0, 61)
    d = _Evaluator(s)(centers)
    for h in (0.02, 0.1, 0.3):
        hh = np.full(centers.size, h)
        for sign in (1.0, -1.0):
            first, second = _bounds(hh, d, consts, sign)
            for k, w in enumerate(centers):
                if w + sign * h < 0:
                    continue
                near = _sv_many(np.linspace(w, w + sign * h, 101), s.A0, s.terms, s.B, s.C, s.D)
                assert near.max() <= first[k] and near.max() <= second[k], (case, w, h, sign)


def test_bad_input_raises():
    with pytest.raises(InvalidValueError, match="inputs and outputs"):
        synth.hinf_norm(DelaySystem([[-1.0]]))
    with pytest.raises(InvalidValueError, match="rtol"):
        synth.hinf_norm(DelaySystem([[-1.0]], B=[[1.0]], C=[[1.0]]), rtol=0.0)
    with pytest.raises(DimensionError, match="matrix C has the wrong number of columns"):
        DelaySystem([[-1.0, 0.0], [0.0, -1.0]], B=[[1.0], [0.0]], C=[[1.0]])
    with pytest.raises(DimensionError, match="needs an output matrix"):
        DelaySystem([[-1.0]], B=[[1.0]])
    with pytest.raises(DimensionError, match="matrix C has the wrong number of rows"):
        DelaySystem([[-1.0]], B=[[1.0]], C=[[1.0], [2.0]], D=[[0.0]])


def test_io_system_equality_and_repr():
    a = DelaySystem([[-1.0]], B=[[1.0]], C=[[1.0]])
    assert a == DelaySystem([[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    assert a != DelaySystem([[-1.0]], B=[[1.0]], C=[[2.0]])
    assert a != DelaySystem([[-1.0]])
    assert repr(DelaySystem([[-1.0]])) == "DelaySystem(n=1, delays=())"
    assert a.state_system() == DelaySystem([[-1.0]])
    assert a.with_delays_scaled(2.0) == a
