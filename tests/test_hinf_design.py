"""min-hinf: the generalized plant's closed loop, the norm gradient, and the design on the problem files.

Oracles: python-control's ``lft`` + ``linfnorm`` (SLICOT) for delay-free loops,
finite differences of the inner norm for the gradient, and the brute-force
sweep of the closed loop's frequency response (evaluated in this file).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import synth
from synth import DynamicController, GeneralizedPlant, StaticGain
from synth.design.hinf import HinfDesignStatus, NonsmoothOptions, minimize_hinf
from synth.design.hinf.objective import peak_and_gradient
from synth.errors import DimensionError, InvalidValueError, ProblemFileError
from synth.generalized import closed_loop_parts, hinf_closed_loop, hinf_closed_loop_parts
from synth.problems import load_problem, problem_from_dict, with_options

control = pytest.importorskip("control")
ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "problems" / "hinf").glob("*.toml"))


def _plant(rng, n=3, nw=2, m=2, nz=2, p=2):
    r = rng.standard_normal
    return GeneralizedPlant(A=r((n, n)), B1=r((n, nw)), B2=r((n, m)), C1=r((nz, n)), C2=r((p, n)),
                            D11=r((nz, nw)), D12=r((nz, m)), D21=r((p, nw)))


def _lft(P: GeneralizedPlant, ctrl):
    """Closed loop by python-control (lower LFT of the partitioned plant)."""
    B = np.hstack([P.B1, P.B2])
    C = np.vstack([P.C1, P.C2])
    D = np.block([[P.D11, P.D12], [P.D21, np.zeros((P.p, P.m))]])
    sysP = control.ss(P.A, B, C, D)
    if isinstance(ctrl, StaticGain):
        K = control.ss(np.zeros((0, 0)), np.zeros((0, P.p)), np.zeros((P.m, 0)), ctrl.K)
    else:
        K = control.ss(ctrl.Ac, ctrl.Bc, ctrl.Cc, ctrl.Dc)
    return sysP.lft(K, nu=P.m, ny=P.p)


@pytest.mark.parametrize("order", [0, 2])
def test_delay_free_closed_loop_matches_python_control_lft(order):
    rng = np.random.default_rng(order)
    P = _plant(rng)
    if order == 0:
        ctrl = StaticGain(0.3 * rng.standard_normal((P.m, P.p)))
    else:
        ctrl = DynamicController(-np.eye(2) + 0.2 * rng.standard_normal((2, 2)), rng.standard_normal((2, P.p)),
                                 rng.standard_normal((P.m, 2)), 0.3 * rng.standard_normal((P.m, P.p)))
    cl = hinf_closed_loop(P, ctrl)
    ref = _lft(P, ctrl)
    for w in (0.0, 0.7, 3.0):
        G_ref = np.asarray(ref(1j * w), dtype=complex)
        np.testing.assert_allclose(cl.transfer(1j * w), G_ref.reshape(cl.D.shape), rtol=1e-10, atol=1e-12)


def test_closed_loop_with_delays_matches_the_delay_equations():
    """x' = A x + B1 w + B2 u(t - tu), y = C2 x(t - ty) + D21 w, u = K y: G by hand (static K)."""
    P = GeneralizedPlant(A=[[0.5, 1.0], [0.0, -1.0]], B1=[[1.0], [0.5]], B2=[[0.0], [1.0]], C1=[[1.0, 0.0]],
                         C2=[[1.0, 1.0]], D11=[[0.2]], D12=[[0.3]], D21=[[0.4]], tau_u=0.3, tau_y=0.2)
    K = np.array([[-1.5]])
    cl = hinf_closed_loop(P, StaticGain(K))
    for w in (0.0, 0.9, 2.5):
        s = 1j * w
        eu, ey = np.exp(-s * 0.3), np.exp(-s * 0.2)
        # u = K (C2 ey x + D21 w): x = (sI - A - B2 K C2 eu ey)^-1 (B1 + B2 K D21 eu) w, z = C1 x + D11 w + D12 u
        M = s * np.eye(2) - P.A - P.B2 @ K @ P.C2 * eu * ey
        X = np.linalg.solve(M, P.B1 + P.B2 @ K @ P.D21 * eu)
        G = P.C1 @ X + P.D11 + P.D12 @ K @ (P.C2 @ X * ey + P.D21)
        np.testing.assert_allclose(cl.transfer(s), G, rtol=1e-12, atol=1e-14)


def test_norm_gradient_matches_finite_differences():
    P = GeneralizedPlant(A=[[0.0, 1.0], [-2.0, -0.3]], B1=[[0.0], [1.0]], B2=[[0.0], [1.0]], C1=[[1.0, 0.0], [0.0, 0.0]],
                         C2=[[1.0, 0.0], [0.0, 1.0]], D12=[[0.0], [0.2]], tau_u=0.15)
    c = StaticGain([[-0.5, -0.4]])
    parts, ders = hinf_closed_loop_parts(P, c)
    pe = peak_and_gradient(parts, ders)
    assert pe.smooth and np.isfinite(pe.frequency)
    q = c.parameters
    for j in range(q.size):
        e = np.zeros_like(q)
        e[j] = 1e-6
        fp = peak_and_gradient(closed_loop_parts(P, c.with_parameters(q + e)), ders).value
        fm = peak_and_gradient(closed_loop_parts(P, c.with_parameters(q - e)), ders).value
        np.testing.assert_allclose(pe.gradient[j], (fp - fm) / 2e-6, rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_min_hinf_reduces_the_certified_norm_on_each_problem_file(path):
    problem = with_options(load_problem(path), maxiter=6, gs_iter=1)
    result = synth.solve(problem)
    (rec,) = result.designs
    assert rec.verified, rec.certificate.message
    start, final = rec.values["hinf_norm_start"], rec.values["hinf_norm"]
    assert start is not None and final < start * (1 - 1e-3)
    # the certified norm is at least the closed loop's response at a dense sweep (independent of hinf_norm)
    ctrl = (StaticGain(rec.controller["k"]) if rec.controller["order"] == 0 else
            DynamicController(rec.controller["Ac"], rec.controller["Bc"], rec.controller["Cc"], rec.controller["Dc"]))
    cl = hinf_closed_loop(problem.plant, ctrl)
    sweep = max(np.linalg.svd(cl.transfer(1j * w), compute_uv=False)[0] for w in np.geomspace(1e-3, 1e3, 3000))
    assert sweep <= rec.certificate.figures["upper"] * (1 + 1e-12)
    assert final >= sweep * (1 - 2e-3)
    if not (problem.plant.delays or problem.plant.tau_u or problem.plant.tau_y):  # delay-free: SLICOT's norm too
        ref = float(control.linfnorm(_lft(problem.plant, ctrl))[0])
        np.testing.assert_allclose(final, ref, rtol=1e-5)
        assert rec.certificate.figures["upper"] >= ref * (1 - 1e-9)


def test_unstabilizable_structure_gives_no_norm():
    # x' = x + u, y = 0 * x + w: the measurement carries no state, no static gain stabilizes
    P = GeneralizedPlant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[0.0]], D21=[[1.0]])
    r = minimize_hinf(P, StaticGain([[0.0]]), options=NonsmoothOptions(maxiter=5, gs_iter=1))
    assert r.status is HinfDesignStatus.not_stabilized and r.norm is None and not r.certified


def test_decay_is_required_and_certified():
    # unconstrained optimum K = -5.53 has abscissa -6.94; with decay 7.1 the constraint is active
    P = GeneralizedPlant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], C2=[[1.0]], D12=[[0.0], [0.5]],
                         tau_u=0.1)
    r = minimize_hinf(P, StaticGain([[-4.0]]), decay=7.1, options=NonsmoothOptions(maxiter=6, gs_iter=1))
    assert r.certified and r.stability.figures["stable"] is True and r.norm < r.initial_norm
    assert synth.spectral_abscissa(hinf_closed_loop(P, r.controller).state_system()) < -7.1


def test_bad_inputs_raise():
    P = GeneralizedPlant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[1.0]])
    with pytest.raises(DimensionError, match="static gain K has shape"):
        hinf_closed_loop(P, StaticGain([[1.0, 2.0]]))
    with pytest.raises(InvalidValueError, match="method must be one of"):
        minimize_hinf(P, StaticGain([[-2.0]]), method="simplex")
    with pytest.raises(DimensionError, match="matrix D12 has the wrong number of rows"):
        GeneralizedPlant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[1.0]], D12=[[0.0], [1.0]])
    base = {"name": "x", "kind": "hinf", "plant": {"A": [[1.0]], "B1": [[1.0]], "B2": [[1.0]], "C1": [[1.0]],
                                                    "C2": [[1.0]]}}
    with pytest.raises(ProblemFileError, match=r"synthesis.start_gains' must have 1 items"):
        problem_from_dict({**base, "synthesis": {"start_gains": [1.0, 2.0]}})
    with pytest.raises(ProblemFileError, match=r"delays.tau_u' must be a finite non-negative number"):
        problem_from_dict({**base, "delays": {"tau_u": -1.0}})
    with pytest.raises(ProblemFileError, match=r"unknown field\(s\) \['B'\] in \[plant\]"):
        problem_from_dict({**base, "plant": {**base["plant"], "B": [[1.0]]}})
    with pytest.raises(ProblemFileError, match="synthesis.objective"):
        problem_from_dict({**base, "synthesis": {"objective": "max-delay-margin"}})


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_problem_files_with_their_own_options(path):
    (rec,) = synth.solve(load_problem(path)).designs
    assert rec.verified and rec.values["hinf_norm"] < rec.values["hinf_norm_start"]


def test_declared_hinf_methods_match_the_back_ends():
    from synth.design.hinf import HINF_METHODS
    from synth.problems.options import HINF_METHOD_NAMES, OPTIONS

    assert tuple(HINF_METHODS) == HINF_METHOD_NAMES == OPTIONS["hinf"]["method"].choices
