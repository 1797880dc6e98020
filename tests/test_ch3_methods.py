"""Chapter-3 stabilization back-ends: oracles, thesis examples, failures, bad input.

Oracles: Lambert W for the static scalar loop ``x' = a x + b k x(t - tau)``
(rightmost root ``a + W0(b k tau e^{-a tau}) / tau``; the minimal abscissa over
``k`` is the double root ``lam* = a - 1/tau`` at ``k* = -e^{a tau - 1}/(b tau)``,
where ``W0`` meets ``W-1`` at ``-1/e``), finite differences for gradients, the
exact delay margin of the static loop for the LMI, and the thesis's examples.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import lambertw

import synth
from synth import ArtificialDelayController, DelayedFeedbackPlant, DynamicController, StaticGain
from synth.design.delay.methods import (
    MINIMIZE,
    BFGSOptions,
    CasadiOptions,
    CPPOptions,
    Status,
    lmi_max_delay,
    stabilize,
)
from synth.design.delay.methods.base import Parameterization
from synth.design.delay.methods.evaluate import abscissa_and_gradient
from synth.design.delay.methods.lmi_krasovskii import lmi_feasible

METHODS = ("casadi", "cpp", "bfgs", "nelder-mead")


def lambert_abscissa(a: float, bk: float, tau: float) -> float:
    """Rightmost real part of ``lam = a + bk e^{-lam tau}`` from the principal branch of W."""
    z = bk * tau * np.exp(-a * tau)
    w = lambertw(z, 0)
    if not np.isfinite(w):  # scipy returns nan exactly at the branch point -1/e
        w = lambertw(np.nextafter(z, 0.0), 0)
    return float(a + w.real / tau)


def test_lambert_optimum_derivation():
    # the double root: lam* solves both lam = a + bk e^{-lam tau} and 1 = -bk tau e^{-lam tau}
    a, b, tau = 1.0, 2.0, 0.5
    k = -np.exp(a * tau - 1) / (b * tau)
    lam = a - 1 / tau
    assert_allclose(lam - a - b * k * np.exp(-lam * tau), 0.0, atol=1e-14)
    assert_allclose(1 + b * k * tau * np.exp(-lam * tau), 0.0, atol=1e-14)
    assert_allclose(lambert_abscissa(a, b * k, tau), lam, atol=1e-6)
    # any other gain is worse (brute-force scan)
    ks = np.linspace(3 * k, 0.2 * k, 201)
    assert min(lambert_abscissa(a, b * kk, tau) for kk in ks) >= lam - 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_static_minimum_matches_lambert_w(method):
    a, b, ta, ts = 1.0, 2.0, 0.3, 0.2
    tau = ta + ts
    r = stabilize(DelayedFeedbackPlant.scalar(a, b, ta, ts), StaticGain([[-0.1]]), method=method, target=MINIMIZE)
    assert r.success and r.status is Status.converged
    k = float(r.controller.K[0, 0])
    assert_allclose(r.abscissa, a - 1 / tau, atol=2e-4)
    # verified number = oracle; a near-double root is only sqrt(eps)-conditioned
    assert_allclose(r.abscissa, lambert_abscissa(a, b * k, tau), atol=1e-6)
    assert_allclose(k, -np.exp(a * tau - 1) / (b * tau), rtol=2e-3)
    assert r.history.abscissa[0] > r.abscissa and len(r.history) >= 2


@pytest.mark.parametrize("method", METHODS)
def test_static_stabilize_stops_at_target(method):
    p = DelayedFeedbackPlant.scalar(1.0, 1.0, 0.5, 0.0)
    r = stabilize(p, StaticGain([[-0.1]]), method=method, target=-0.5)
    assert r.success and r.status is Status.target_reached and r.abscissa < -0.5
    assert_allclose(r.abscissa, lambert_abscissa(1.0, float(r.controller.K[0, 0]), 0.5), atol=1e-8)


@pytest.mark.parametrize("method", METHODS)
def test_impossible_static_case_fails_without_exception(method):
    # a tau = 2 * 0.6 > 1: no static gain stabilizes; min abscissa a - 1/tau = 1/3 > 0
    a, tau = 2.0, 0.6
    p = DelayedFeedbackPlant.scalar(a, 1.0, 0.4, 0.2)
    r = stabilize(p, StaticGain([[-1.0]]), method=method)
    assert not r.success and r.status is Status.target_not_reached
    assert r.abscissa >= a - 1 / tau - 1e-9
    assert "target" in r.message
    m = stabilize(p, StaticGain([[-1.0]]), method=method, target=MINIMIZE)
    assert not m.stable and m.abscissa >= a - 1 / tau - 1e-9


def test_cpp_reproduces_example_3_4():
    tau = 0.3565
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, tau, tau)
    r = stabilize(p, ArtificialDelayController.scalar(-1.0, -1.0, tau), method="cpp")
    assert r.success and r.abscissa < 0
    # independent re-check with a fresh, certified root computation
    rr = synth.rightmost_roots(synth.delay_closed_loop(p, r.controller), count=4)
    assert rr.abscissa < 0
    assert 10 < r.iterations < 500
    assert r.history.abscissa.shape == (len(r.history),)
    assert r.history.rightmost.shape == (len(r.history), 3)
    assert r.history.abscissa[0] > 1.5 and r.history.abscissa[-1] < 0
    # thesis prints K = [-6.9719, -13.9439]; the stable reading is a_c = -6.9719, b_c = -13.9439
    assert_allclose(r.controller.parameters, [-6.9719, -13.9439], rtol=2e-3)


def test_example_3_4_thesis_gain_orders():
    # evidence for the convention note: only one assignment of the printed gains is stable
    tau = 0.3565
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, tau, tau)
    stable = synth.spectral_abscissa(synth.delay_closed_loop(p, ArtificialDelayController.scalar(-6.9719, -13.9439, tau)))
    swapped = synth.spectral_abscissa(synth.delay_closed_loop(p, ArtificialDelayController.scalar(-13.9439, -6.9719, tau)))
    assert stable < 0 < swapped


def test_example_3_6_casadi_and_bfgs_agree():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25)
    c0 = ArtificialDelayController.scalar(-1.0, -1.0, 0.34)
    rc = stabilize(p, c0, method="casadi", target=MINIMIZE)
    rb = stabilize(p, c0, method="bfgs", target=MINIMIZE)
    assert rc.success and rb.success
    assert rc.abscissa < -1.5
    assert_allclose(rc.abscissa, rb.abscissa, atol=1e-4)
    assert_allclose(rc.controller.parameters, rb.controller.parameters, rtol=1e-3)
    # stabilize mode stops early, well before the minimum
    rs = stabilize(p, c0, method="casadi")
    assert rs.success and rs.abscissa < 0 and rs.iterations <= rc.iterations


@pytest.mark.parametrize(
    "params",
    [[-1.0, -1.0], [-4.0, -9.0]],  # real rightmost root; complex rightmost pair
)
def test_gradient_matches_finite_differences(params):
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25)
    c = ArtificialDelayController.scalar(*params, 0.34)
    par = Parameterization.build(c, None)
    q = par.q0
    ev = abscissa_and_gradient(p, par, q)
    assert ev.smooth and ev.ok
    h = 1e-6
    fd = []
    for j in range(q.size):
        e = np.zeros(q.size)
        e[j] = h
        fp = abscissa_and_gradient(p, par, q + e, gradient=False).abscissa
        fm = abscissa_and_gradient(p, par, q - e, gradient=False).abscissa
        fd.append((fp - fm) / (2 * h))
    assert_allclose(ev.gradient, fd, rtol=1e-5, atol=1e-8)


def test_dynamic_controller_free_mask_keeps_fixed_parameters():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.1, 0.1)
    c0 = DynamicController(Ac=[[-1.0]], Bc=[[-1.0]], Cc=[[1.0]], Dc=[[0.0]])
    r = stabilize(p, c0, method="bfgs")
    assert r.success and r.abscissa < 0
    assert isinstance(r.controller, DynamicController)
    assert_allclose(r.controller.Cc, [[1.0]], atol=0)
    assert_allclose(r.controller.Dc, [[0.0]], atol=0)
    # integer indices and names select the same parameters
    r2 = stabilize(p, c0, method="bfgs", free=[0, 1])
    r3 = stabilize(p, c0, method="bfgs", free=["Ac[0,0]", "Bc[0,0]"])
    assert_allclose(r2.controller.parameters, r.controller.parameters, rtol=0, atol=0)
    assert_allclose(r3.controller.parameters, r.controller.parameters, rtol=0, atol=0)


def test_mode_keyword_dict_options_and_history_iteration():
    p = DelayedFeedbackPlant.scalar(1.0, 1.0, 0.5, 0.0)
    r1 = stabilize(p, StaticGain([[-0.1]]), method="cpp", mode="minimize", options={"maxiter": 50})
    r2 = stabilize(p, StaticGain([[-0.1]]), method="cpp", target=MINIMIZE, options=CPPOptions(maxiter=50))
    assert_allclose(r1.abscissa, r2.abscissa, rtol=0, atol=0)
    rows = list(r1.history)
    assert len(rows) == len(r1.history)
    assert_allclose([np.max(row) for row in rows], r1.history.abscissa, rtol=1e-12)


def test_casadi_multistart_is_seeded():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.2, 0.2)
    c0 = ArtificialDelayController.scalar(-1.0, -1.0, 0.2)
    o = CasadiOptions(starts=2, maxiter=10)
    a = stabilize(p, c0, method="casadi", target=MINIMIZE, options=o, seed=3)
    b = stabilize(p, c0, method="casadi", target=MINIMIZE, options=o, seed=3)
    assert_allclose(a.controller.parameters, b.controller.parameters, rtol=0, atol=0)


def test_lmi_baseline_is_sound_and_below_exact_limit():
    a, b = 2.0, 1.0
    r = lmi_max_delay(a, b, grid=6, refine=4, h_tol=1e-3)
    assert r.success and 0 < r.h < r.exact_limit == pytest.approx(1 / a)
    assert r.abscissa < 0 and min(r.min_eigs.values()) > 0
    # per gain, the LMI never certifies beyond the exact delay margin of x' = a x - c x(t - h)
    for k, h in zip(r.gains, r.heights):
        c = -b * k
        exact = np.arccos(a / c) / np.sqrt(c * c - a * a)
        assert h <= exact * (1 + 1e-3)
    # Jensen is never better than Wirtinger at the same (k, h)
    k, h = float(r.gains[2]), float(r.heights[2])
    assert lmi_feasible(a, b, k, 0.98 * h, bound="wirtinger")
    assert not lmi_feasible(a, b, k, 1.05 * h, bound="wirtinger")


def test_lmi_zero_drift_matches_analytic_jensen_bound():
    # x' = -x(t - h), exact margin pi/2.  Jensen LMI on [x, x_h]:
    # Phi = [[S - R, R - P], [R - P, (h^2 - 1) R - S]] < 0 needs (h^2 - 1) R < S < R,
    # i.e. h < sqrt(2), and P = R, S = (1 - e) R attains every h < sqrt(2).
    assert lmi_feasible(0.0, 1.0, -1.0, 1.40, bound="jensen")
    assert not lmi_feasible(0.0, 1.0, -1.0, 1.42, bound="jensen")
    assert lmi_feasible(0.0, 1.0, -1.0, 1.45, bound="wirtinger")  # Wirtinger beats Jensen
    assert not lmi_feasible(0.0, 1.0, -1.0, np.pi / 2, bound="wirtinger")  # sound: below the exact margin


# ---------------------------------------------------------------- bad input
P1 = DelayedFeedbackPlant.scalar(1.0, 1.0, 0.2, 0.1)
K1 = StaticGain([[-1.0]])


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(method="newton"), ValueError, "method must be one of"),
        (dict(method=3), ValueError, "method must be one of"),
        (dict(target="fastest"), ValueError, "target must be a float or 'minimize'"),
        (dict(target=float("nan")), ValueError, "target must be finite"),
        (dict(target=[0.0]), ValueError, "target must be a float"),
        (dict(mode="maximize"), ValueError, "mode must be 'stabilize' or 'minimize'"),
        (dict(mode="stabilize", target="minimize"), ValueError, "needs a float target"),
        (dict(method="cpp", options=BFGSOptions()), ValueError, "must be CPPOptions"),
        (dict(method="bfgs", options={"nope": 1}), ValueError, "options for method 'bfgs'"),
        (dict(free=[True, False]), ValueError, "free must be None"),
        (dict(free=["K[9,9]"]), ValueError, "are not parameters"),
        (dict(free=[False]), ValueError, "selects no parameter"),
        (dict(free=[4]), ValueError, "out of range"),
        (dict(seed=1.5), ValueError, "seed must be an integer"),
    ],
)
def test_bad_input_raises(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        stabilize(P1, K1, **kwargs)


def test_bad_plant_and_controller_raise():
    with pytest.raises(ValueError, match="plant must be a synth.DelayedFeedbackPlant"):
        stabilize(([[1.0]], [[1.0]]), K1)
    with pytest.raises(ValueError, match="controller0 must be"):
        stabilize(P1, [[-1.0]])
    with pytest.raises(ValueError, match="static gain K has shape"):
        stabilize(P1, StaticGain([[-1.0, 2.0]]))


@pytest.mark.parametrize(
    "factory, match",
    [
        (lambda: CPPOptions(variant="fast"), "variant must be"),
        (lambda: CPPOptions(how_many=0), "how_many must be a positive integer"),
        (lambda: CPPOptions(factor=2.0), "factor must lie in"),
        (lambda: BFGSOptions(c1=0.9, c2=0.1), "0 < c1 < c2 < 1"),
        (lambda: BFGSOptions(radius=1e-9), "min_radius <= radius"),
        (lambda: CasadiOptions(track=0), "track must be a positive integer"),
        (lambda: CasadiOptions(min_radius=1.0), "min_radius < radius"),
        (lambda: lmi_max_delay(1.0, 0.0), "b must be non-zero"),
        (lambda: lmi_max_delay(1.0, 1.0, bound="halanay"), "bound must be one of"),
        (lambda: lmi_max_delay(1.0, 1.0, solver="NOPE"), "installed CVXPY solver"),
        (lambda: lmi_max_delay(float("nan"), 1.0), "a must be a finite"),
        (lambda: lmi_max_delay(1.0, 1.0, grid=1), "grid must be an integer"),
    ],
)
def test_bad_options_raise(factory, match):
    with pytest.raises(ValueError, match=match):
        factory()


def _grid_best(p, ac0, bc0):
    """Smallest abscissa on a coarse grid and a fine ring around ``(ac0, bc0)`` (the centre included)."""
    offsets = [(da, db) for da in np.linspace(-1.0, 1.0, 7) for db in np.linspace(-2.0, 2.0, 7)]
    offsets += [(h * np.cos(t), 2 * h * np.sin(t)) for h in (1e-2, 1e-3) for t in np.linspace(0, 2 * np.pi, 8, False)]
    best = np.inf
    for da, db in offsets:
        c = ArtificialDelayController.scalar(ac0 + da, bc0 + db, 0.34)
        best = min(best, synth.rightmost_roots(synth.delay_closed_loop(p, c), count=2, degree=30,
                                               certify=False).abscissa)
    return best


def test_casadi_minimum_not_beaten_by_brute_force_scan():
    """Outside oracle: no point of a grid around the optimum has a smaller abscissa.

    The optimum (Ex. 3.6's loop) has a *double* real root at -1.8362903 beside a simple pair at
    -1.8362906 (det Delta grows like dz^2 there), so its abscissa is known to ~sqrt(eps): two
    evaluations of the optimizer's own controller (collocation degree 30 vs the certificate's) differ
    by 2.7e-7, and the grid's best point was that centre.  The tolerance is the certificate's own
    interval half-width eps = 1e-6 (1 + |alpha|) (certify_delay_loop proves the true abscissa within
    alpha +- eps), not a tighter number than any evaluation of that point can meet; a stop short of the
    minimum shows up on the fine ring (1e-3 away the abscissa moves by >= 1e-4).
    """
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25)
    r = stabilize(p, ArtificialDelayController.scalar(-1.0, -1.0, 0.34), method="casadi", target=MINIMIZE)
    assert r.certificate.certified and r.stop.name == "converged"
    eps = r.certificate.figures["eps"]
    assert eps == pytest.approx(1e-6 * (1 + abs(r.abscissa)))
    assert r.abscissa <= _grid_best(p, *r.controller.parameters) + eps


def test_verified_abscissa_converges_with_collocation_degree():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25)
    r = stabilize(p, ArtificialDelayController.scalar(-1.0, -1.0, 0.34), method="cpp")
    s = synth.delay_closed_loop(p, r.controller)
    for N in (20, 40, 80):
        assert_allclose(synth.rightmost_roots(s, count=3, degree=N).abscissa, r.abscissa, atol=1e-10)


def test_cpp_thesis_variant_without_safeguard_stabilizes_example_3_6():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25)
    o = CPPOptions(variant="thesis", safeguard=False)
    r = stabilize(p, ArtificialDelayController.scalar(-1.0, -1.0, 0.34), method="cpp", options=o)
    assert r.success and r.abscissa < 0 and 20 < r.iterations < 200
    # it stops at the first stable iterate: just left of the det(A0 + sum A_k) = 0 surface b_c = 2 a_c
    a_c, b_c = r.controller.parameters
    assert abs(b_c - 2 * a_c) < 1e-2 * abs(b_c)


def _euler_artificial_delay(ac, bc, ta, ts, tc, *, T=15.0, dt=1e-3):
    """Explicit Euler of x' = 2 x + xc(t - ta), xc' = ac xc(t - tc) + bc x(t - ts); history x = 1, xc = 0."""
    n = int(round(T / dt))
    da, ds, dc = (int(round(t / dt)) for t in (ta, ts, tc))
    x, xc = np.ones(n + 1), np.zeros(n + 1)
    for i in range(n):
        x[i + 1] = x[i] + dt * (2.0 * x[i] + (xc[i - da] if i >= da else 0.0))
        xc[i + 1] = xc[i] + dt * (ac * (xc[i - dc] if i >= dc else 0.0) + bc * (x[i - ds] if i >= ds else 1.0))
    return x


def test_simulation_confirms_minimized_design_and_gain_order():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25)
    r = stabilize(p, ArtificialDelayController.scalar(-1.0, -1.0, 0.34), method="casadi", target=MINIMIZE)
    a_c, b_c = r.controller.parameters
    x = _euler_artificial_delay(a_c, b_c, 0.30, 0.25, 0.34)
    assert np.abs(x[-1000:]).max() < 1e-6  # decays roughly like exp(-1.8 t)
    # the thesis's printed Example 3.6 gains read as a_c = -10.4469, b_c = -5.2229 blow up
    assert np.abs(_euler_artificial_delay(-10.4469, -5.2229, 0.30, 0.25, 0.34)[-1]) > 1e6


@pytest.mark.parametrize("method", ["casadi", "bfgs"])
def test_max_gain_box_is_respected(method):
    # with tau_c = 0 the abscissa keeps falling as the gains grow; the box stops it
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.2, 0.2)
    r = stabilize(p, ArtificialDelayController.scalar(-1.0, -1.0, 0.0), method=method, target=MINIMIZE, max_gain=50.0)
    assert r.success and r.stable
    assert np.all(np.abs(r.controller.parameters) <= 50.0 + 1e-9)
    assert np.isclose(np.abs(r.controller.parameters).max(), 50.0, atol=5e-2)  # the box is active


@pytest.mark.parametrize("bad, match", [(0.0, "max_gain must be a positive"), ("big", "max_gain must be"),
                                        (0.5, "beyond max_gain")])
def test_bad_max_gain_raises(bad, match):
    with pytest.raises(ValueError, match=match):
        stabilize(P1, K1, max_gain=bad)


def test_bfgs_recognizes_the_kkt_point_of_the_gain_box():
    # smooth oracle: f = (x0 - 100)^2 + (x1 - 1)^2 on |x_j| <= 50 has its box optimum at (50, 1), where the
    # gradient (-100, 0) is not zero; BFGS must stop there as converged (projected gradient), not stall
    from types import SimpleNamespace

    from synth.design.delay.methods import bfgs as B

    def f(x):
        if np.any(np.abs(x) > 50.0):
            return SimpleNamespace(ok=False, abscissa=np.inf, gradient=np.full(2, np.nan))
        return SimpleNamespace(ok=True, abscissa=float((x[0] - 100.0) ** 2 + (x[1] - 1.0) ** 2),
                               gradient=np.array([2.0 * (x[0] - 100.0), 2.0 * (x[1] - 1.0)]))

    x0 = np.array([0.0, -3.0])
    rec = SimpleNamespace(add=lambda *a: None)
    x, ev, it, status, _ = B._bfgs_iterations(f, x0, f(x0), np.eye(2), True, B.BFGSOptions(), lambda a: False,
                                              rec, 100, [], 50.0)
    assert status is B.Status.converged and it < 100
    assert_allclose(x, [50.0, 1.0], atol=1e-6)
