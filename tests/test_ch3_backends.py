"""The hybrid (default-candidate) back-end, BFGS's stall stop, the cached Jacobian, the tdcpy mapping.

Oracles: the Lambert-W optimum ``a - 1/tau`` of the static scalar loop
``x' = a x + k x(t - tau)`` (double root), and its decoupled 2x2 version;
tdcpy's own abscissa of the mapped start point (when tdcpy is installed).
No timed assertion: the benchmarks measure.
"""

from __future__ import annotations

import numpy as np
import pytest

from synth import DelayedFeedbackPlant, StaticGain
from synth.controllers import ArtificialDelayController, DynamicController, delay_closed_loop, delay_closed_loop_jacobian
from synth.design.delay.methods import PENDING, BFGSOptions, HybridOptions, stabilize
from synth.design.delay.methods.base import Parameterization
from synth.design.delay.methods.bfgs import run_bfgs
from synth.design.delay.methods.evaluate import free_derivatives
from synth.errors import InvalidValueError
from synth.spectrum import rightmost_roots


def test_hybrid_is_registered_and_the_default():
    from synth.design.delay.methods import DEFAULT_METHOD, METHODS

    assert METHODS["hybrid"].options is HybridOptions and DEFAULT_METHOD == "hybrid" and not PENDING


def test_hybrid_one_parameter_uses_nelder_mead_and_reaches_lambert_optimum():
    # x' = x + 2 k x(t - 0.5): min over k of the abscissa is a - 1/tau = -1 (double real root)
    r = stabilize(DelayedFeedbackPlant.scalar(1.0, 2.0, 0.3, 0.2), StaticGain([[-0.1]]), method="hybrid",
                  target="minimize")
    assert r.detail.startswith("nelder-mead")
    assert r.certified and abs(r.abscissa - (-1.0)) < 1e-3


def test_hybrid_bfgs_branch_reaches_decoupled_optimum():
    # A = diag(0.5, 1), B = I, tau = 0.5, 4 free gains (BFGS branch): a diagonal gain already
    # reaches max_i(a_i - 1/tau) = -1.0, so the optimum is at most -1.0 (start: abscissa ~ +0.9)
    plant = DelayedFeedbackPlant(A=np.diag([0.5, 1.0]), B=np.eye(2), tau_a=0.5)
    c0 = StaticGain(-0.1 * np.eye(2))
    assert rightmost_roots(delay_closed_loop(plant, c0), count=1, certify=False).abscissa > 0.5
    r = stabilize(plant, c0, method="hybrid", target="minimize")
    assert r.detail.startswith("bfgs")
    assert r.certified and r.abscissa < -1.0 + 2e-3


def test_hybrid_stabilize_mode_stops_at_target():
    plant = DelayedFeedbackPlant(A=np.diag([0.5, 1.0]), B=np.eye(2), tau_a=0.5)
    r = stabilize(plant, StaticGain(-0.1 * np.eye(2)), method="hybrid", target=-0.2)
    assert r.success and r.status.name == "target_reached" and r.abscissa < -0.2
    assert r.abscissa > -1.0 + 2e-3  # stopped early, not minimized to the end


def test_hybrid_options_are_validated():
    with pytest.raises(InvalidValueError, match="nm_max_params"):
        HybridOptions(nm_max_params=-1)
    with pytest.raises(InvalidValueError, match="bfgs"):
        HybridOptions(bfgs={"degree": 12})


def test_bfgs_stall_window_stops_the_slow_tail():
    plant = DelayedFeedbackPlant(A=np.diag([0.5, 1.0]), B=np.eye(2), tau_a=0.5)
    par = Parameterization.build(StaticGain(-0.1 * np.eye(2)), None)
    rng = np.random.default_rng(0)
    stalled = run_bfgs(plant, par, target="minimize", rng=rng,
                       options=BFGSOptions(degree=12, sampling=False, stall_window=2, stall_tol=1e6))
    full = run_bfgs(plant, par, target="minimize", rng=rng,
                    options=BFGSOptions(degree=12, sampling=False, maxiter=30))
    assert stalled.status.name == "stagnated" and stalled.iterations == 2  # not claimed as converged
    assert full.iterations > 2 and full.history.abscissa[-1] < stalled.history.abscissa[-1]
    with pytest.raises(InvalidValueError, match="stall_window"):
        BFGSOptions(stall_window=-1)


def test_free_derivatives_are_the_jacobian_and_not_shared_between_plants():
    c = ArtificialDelayController.scalar(-1.0, -1.0, 0.3)
    par = Parameterization.build(c, None)
    p1 = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.2)
    p2 = DelayedFeedbackPlant.scalar(2.0, 3.0, 0.3, 0.2)
    for plant in (p1, p2, p1):
        got = free_derivatives(plant, par)
        ref = delay_closed_loop_jacobian(plant, c)
        assert len(got) == len(ref)
        for g, e in zip(got, ref):
            assert g == e
    ps = Parameterization.build(StaticGain([[-1.0]]), None)  # d/dk = b: depends on the plant
    assert free_derivatives(p1, ps)[0].matrices[0][0, 0] == 1.0
    assert free_derivatives(p2, ps)[0].matrices[0][0, 0] == 3.0


def _mapping_cases():
    rng = np.random.default_rng(3)
    p = DelayedFeedbackPlant(A=rng.standard_normal((3, 3)), B=rng.standard_normal((3, 2)), tau_a=0.2, tau_s=0.1)
    dyn = DynamicController(Ac=[[-1.0]], Bc=0.1 * rng.standard_normal((1, 3)), Cc=[[0.3], [-0.2]],
                            Dc=0.05 * rng.standard_normal((2, 3)))
    return [
        (DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3565, 0.3565), ArtificialDelayController.scalar(-1.0, -1.0, 0.3565)),
        (DelayedFeedbackPlant.scalar(2.0, 1.0, 0.30, 0.25), ArtificialDelayController.scalar(-2.0, -3.0, 0.34)),
        (p, StaticGain(0.1 * rng.standard_normal((2, 3)))),
        (p, dyn),
    ]


@pytest.mark.parametrize("case", range(4))
def test_tdcpy_mapping_round_trip_and_same_start_abscissa(case):
    from synth.bench.ch3_peers import _ddae, _tdcpy_start_abscissa, from_tdcpy, to_tdcpy

    plant, c = _mapping_cases()[case]
    order, K0, hK, mask = to_tdcpy(plant, c, None)
    back = from_tdcpy(c, K0)
    assert np.array_equal(back.parameters, c.parameters)
    assert int(mask.sum()) == c.parameters.size
    pytest.importorskip("tdcpy")
    ours = rightmost_roots(delay_closed_loop(plant, c), count=1, certify=False).abscissa
    theirs = _tdcpy_start_abscissa(_ddae(plant), order, K0, hK, mask)
    assert abs(ours - theirs) < 1e-6 * max(1.0, abs(ours))


def test_iterate_beyond_the_root_scale_is_infeasible_not_an_error():
    # x' = x + 1000 k x(t - 0.5) from k = -1e-4: BFGS's first trial step lands at gains with
    # tau * ||A|| > 1e5, which rightmost_roots rejects; that point must count as infeasible
    from synth.design.delay.methods.evaluate import abscissa_and_gradient, beyond_scale

    plant = DelayedFeedbackPlant.scalar(1.0, 1e3, 0.5)
    par = Parameterization.build(StaticGain([[-1e-4]]), None)
    ev = abscissa_and_gradient(plant, par, np.array([-1e3]))
    assert not ev.ok and ev.abscissa == np.inf
    assert beyond_scale(delay_closed_loop(plant, StaticGain([[-1e3]])))
    assert not beyond_scale(delay_closed_loop(plant, StaticGain([[-1e-4]])))
    r = stabilize(plant, StaticGain([[-1e-4]]), method="bfgs", target="minimize")
    # optimum a - 1/tau = -1 at b k = -exp(a tau - 1) / tau (double real root)
    assert r.certified and abs(r.abscissa - (-1.0)) < 1e-3
    k_opt = -np.exp(0.5 - 1.0) / 0.5 / 1e3
    assert abs(r.parameters[0] - k_opt) < 1e-2 * abs(k_opt)


def test_lean_evaluation_matches_the_full_one_on_mimo_loops():
    # oracle: abscissa_and_gradient (rightmost_roots + root_sensitivity) at the same fixed degree
    from synth.design.delay.methods.evaluate import (
        abscissa_and_gradient,
        lean_abscissa_and_gradient,
    )

    rng = np.random.default_rng(3)
    A = rng.standard_normal((3, 3)) / np.sqrt(3) + 0.3 * np.eye(3)
    plant = DelayedFeedbackPlant(A=A, B=rng.standard_normal((3, 2)), tau_a=0.2, tau_s=0.1)
    c0 = DynamicController(Ac=-np.eye(1), Bc=0.1 * rng.standard_normal((1, 3)), Cc=0.1 * rng.standard_normal((2, 1)),
                           Dc=0.01 * np.ones((2, 3)))
    for ctrl in (StaticGain(0.01 * np.ones((2, 3))), c0):
        par = Parameterization.build(ctrl, tuple(ctrl.parameter_names))
        compared = 0
        for _ in range(12):
            q = par.q0 + 0.5 * rng.standard_normal(par.q0.size)
            a = abscissa_and_gradient(plant, par, q, count=4, degree=12)
            b = lean_abscissa_and_gradient(plant, par, q, count=4, degree=12)
            assert a.ok == b.ok
            assert abs(a.abscissa - b.abscissa) <= 1e-10 * (1 + abs(a.abscissa))
            if np.all(np.isfinite(a.gradient)):
                assert np.allclose(b.gradient, a.gradient, rtol=1e-7, atol=1e-9)
                compared += 1
        assert compared >= 6


def _decoupled():
    plant = DelayedFeedbackPlant(A=np.diag([0.5, 1.0]), B=np.eye(2), tau_a=0.5)
    return plant, Parameterization.build(StaticGain(-0.1 * np.eye(2)), None)


def test_stagnation_window_spans_the_sampling_restart():
    # stall_tol huge: BFGS stops after the window (2 iterations); one sampling step follows; the BFGS
    # restart sees the same window (no progress over it) and stops at once, then the polish did not pay
    plant, par = _decoupled()
    opts = BFGSOptions(degree=12, lean=True, stall_window=2, stall_tol=1e6, gs_iter=5)
    out = run_bfgs(plant, par, target="minimize", rng=np.random.default_rng(0), options=opts)
    assert out.status.name == "stagnated"
    assert out.iterations == 3, out.detail
    free = run_bfgs(plant, par, target="minimize", rng=np.random.default_rng(0),
                    options=BFGSOptions(degree=12, lean=True, maxiter=40, gs_iter=3))
    assert free.status.name in ("converged", "max_iterations", "stalled")  # no stagnation rule: never "stagnated"


def test_keep_hessian_restarts_with_the_last_inverse_hessian(monkeypatch):
    import synth.design.delay.methods.bfgs as bfgs_mod

    plant, par = _decoupled()
    seen_H = []
    real = bfgs_mod._bfgs_iterations

    def spy(f, x, ev, H, fresh, *a):
        seen_H.append((fresh, H.copy()))
        return real(f, x, ev, H, fresh, *a)

    monkeypatch.setattr(bfgs_mod, "_bfgs_iterations", spy)
    for keep in (True, False):
        seen_H.clear()
        run_bfgs(plant, par, target="minimize", rng=np.random.default_rng(0),
                 options=BFGSOptions(degree=12, lean=True, stall_window=2, stall_tol=1e6, keep_hessian=keep))
        assert len(seen_H) >= 2 and seen_H[0][0]
        restarts = seen_H[1:]
        if keep:
            assert all(not fresh and not np.allclose(H, np.eye(4)) for fresh, H in restarts)
        else:
            assert all(fresh and np.allclose(H, np.eye(4)) for fresh, H in restarts)


def test_default_back_end_reports_stagnation_not_convergence_on_a_mimo_plant():
    # the hybrid's BFGS branch ends by its stagnation rule: the stop reason and the final status say so
    rng = np.random.default_rng(4)
    A = rng.standard_normal((4, 4)) / 2.0 + 0.3 * np.eye(4)
    plant = DelayedFeedbackPlant(A=A, B=rng.standard_normal((4, 2)), tau_a=0.2, tau_s=0.1)
    r = stabilize(plant, StaticGain(0.01 * np.ones((2, 4))), target="minimize")
    assert r.method == "hybrid" and r.certified and r.abscissa < 0
    assert r.stop.name == "stagnated" and r.status.name == "stagnated" and not r.success
    assert "stagnation" in r.status.message
