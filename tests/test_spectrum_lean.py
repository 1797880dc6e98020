"""The issue-12 cost cuts of the certified default, each against an independent reference.

Divided-out roots in the count, the scalar (pure Python) Newton for ``n <= 2``
with its bordered finish, the unrolled 3x3 solve, determinant Newton for
``n >= 3``, the list version of the root folding, capped far starts, the
low lean degree for one root, and the closed-form norms.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import lambertw

from synth import (
    ArtificialDelayController,
    DelayedFeedbackPlant,
    DelaySystem,
    delay_closed_loop,
)
from synth.spectrum import rightmost_roots, spectral_abscissa
from synth.spectrum.certificate import count_zeros
from synth.spectrum.degree import MIN_DEGREE, root_bounds
from synth.spectrum.newton import (
    refine_roots,
    refine_roots_det,
    refine_roots_small,
    spectral_norm_bounds,
)


def _loops() -> list[DelaySystem]:
    """Ex. 3.4 (one delay), Ex. 3.6 (three), Fig. 3.11's optimum (two; a near-double pair)."""
    return [
        delay_closed_loop(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3565, 0.3565),
                          ArtificialDelayController.scalar(a_c=-6.9719, b_c=-13.9439, tau_c=0.3565)),
        delay_closed_loop(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25),
                          ArtificialDelayController.scalar(a_c=-5.2229, b_c=-10.4469, tau_c=0.34)),
        delay_closed_loop(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.348, 0.724),
                          ArtificialDelayController.scalar(a_c=-6.590395097443169, b_c=-13.180798841694848,
                                                           tau_c=0.724)),
    ]


def _random(n: int, k: int, seed: int) -> DelaySystem:
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) / np.sqrt(n) - 1.2 * np.eye(n)
    taus = rng.uniform(0.2, 1.5, k)
    return DelaySystem(A0, [(rng.standard_normal((n, n)) / np.sqrt(n * k), float(t)) for t in taus])


def _lambert_roots(k_max: int = 20) -> np.ndarray:
    return np.array([complex(lambertw(-1.0, k)) for k in range(-k_max, k_max + 1)])


def test_count_with_divided_roots_matches_lambert_w():
    # x' = -x(t - 1); poles: the exact roots in the box, a stray point, and roots 1e-3 from the edges
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    exact = _lambert_roots()
    for sigma, rho in ((-0.3191, 1.3382), (-2.0613, 7.5896), (-4.0, 40.0), (-1.0, 5.0)):
        inside = exact[(exact.real > sigma) & (np.abs(exact.imag) < rho)]
        for poles in (inside, inside[:1], np.array([0.5 + 0.5j]), np.array([-0.3 + 1.0j, 2.0 + 0j])):
            zc = count_zeros(s, sigma, 3.0, rho, poles=poles)
            assert zc.count == inside.size, (sigma, rho, poles, zc.message)


def test_count_with_poles_needs_fewer_samples_near_a_root():
    # Ex. 3.4's rightmost pair lies 0.1 right of the left edge: dividing it out saves refinement
    s = _loops()[0]
    r = rightmost_roots(s, count=1)
    b = root_bounds(s)
    hi, h = b.real_max(r.sigma) + 1.0, b.modulus(r.sigma) + 1.0
    plain = count_zeros(s, r.sigma, hi, h)
    found = rightmost_roots(s, count=8, sigma=r.sigma).roots
    divided = count_zeros(s, r.sigma, hi, h, poles=found)
    assert plain.count == divided.count == r.zero_count
    assert divided.points < plain.points and "divided out" in divided.message


def test_scalar_newton_equals_stacked_newton():
    # the scalar loop (<= SCALAR_MAX starts) against the stacked det-Newton of refine_roots_small
    import synth.spectrum.newton as nw

    def stacked(*args, **kw):
        old, nw.SCALAR_MAX = nw.SCALAR_MAX, 0
        try:
            return refine_roots_small(*args, **kw)
        finally:
            nw.SCALAR_MAX = old

    rng = np.random.default_rng(1)
    for trial in range(60):
        n, K = 1 + trial % 2, 1 + trial % 3
        s = DelaySystem(rng.standard_normal((n, n)), [(rng.standard_normal((n, n)), float(rng.uniform(0.1, 2)))
                                                      for _ in range(K)])
        # starts near roots (as from collocation): the same roots, the same residuals
        near = rightmost_roots(s, count=6, degree=60, certify=False).roots * (1 + 1e-4)
        a, b = refine_roots_small(s, near), stacked(s, near)
        assert a[2].all() and b[2].all()
        assert np.allclose(a[0], b[0], rtol=1e-9, atol=1e-12) and np.allclose(a[1], b[1], rtol=1e-3, atol=1e-14)
        # wild starts: Newton may end on other roots (the scalar loop turns bordered when steps stop halving),
        # but whatever it calls converged is a root, and a failure keeps the better of start and last iterate
        z = rng.standard_normal(8) * 3 + 1j * rng.standard_normal(8) * 10
        _, res, ok = refine_roots_small(s, z)
        assert np.all(res[ok] < 1e-12)
        assert np.all(res[~ok] <= stacked(s, z, maxiter=0)[1][~ok])


def test_bordered_finish_converges_on_fig311_near_double_pair():
    # -0.004977 +- 5.07e-5j: det-Newton's steps stall at roundoff; the scalar bordered Newton finishes
    s = _loops()[2]
    start = np.array([-0.00497681 + 5.07079071e-05j, -0.00497701 + 1.70118510e+00j])
    lam, res, ok = refine_roots_small(s, start)
    ref, _, _, ok_ref = refine_roots(s, start)
    assert ok.all() and ok_ref.all() and np.all(res < 1e-15)
    assert np.allclose(lam, ref, rtol=0, atol=1e-8)


def test_unrolled_solve_is_backward_stable():
    from synth.spectrum.small import _solve3

    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(3000):
        M = rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3))
        if k % 3 == 0:
            M[k % 3, (k // 3) % 3] = 0.0
        if k % 5 == 0:
            M[:, 0] *= 1e-8
        r = rng.standard_normal(3) + 0j
        x = np.array(_solve3(M.tolist(), r.tolist()))
        worst = max(worst, np.linalg.norm(M @ x - r) / (np.linalg.norm(M) * np.linalg.norm(x)))
    assert worst < 1e-14
    assert _solve3([[0j, 0j, 1], [0j, 0j, 2], [1, 1, 1]], [1, 2, 3]) is None  # singular


@pytest.mark.parametrize("n,k", [(3, 1), (4, 2), (6, 3)])
def test_determinant_newton_equals_bordered_newton(n, k):
    s = _random(n, k, 5 * n + k)
    r = rightmost_roots(s, count=6, degree=40, certify=False)
    start = r.roots * (1 + 1e-4) + 1e-4j
    lam, res, ok = refine_roots_det(s, start)
    ref, _, res_ref, ok_ref = refine_roots(s, start)
    assert ok.all() and ok_ref.all()
    assert np.allclose(lam, ref, rtol=1e-10, atol=1e-12) and np.allclose(res, res_ref, rtol=1e-6, atol=1e-15)


def test_capped_start_stays_at_its_start():
    # two steps from 50 + 40j (far) or from -0.2 + 1.2j (they improve the residual but do not converge):
    # reported where they started, not at the last iterate
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    z = np.array([-0.3 + 1.3j, 50.0 + 40.0j, -0.2 + 1.2j])
    cap = np.array([30, 2, 2])
    for fn in (lambda **kw: refine_roots_small(s, z, **kw), lambda **kw: refine_roots_det(s, z, **kw),
               lambda **kw: [refine_roots(s, z, **kw)[i] for i in (0, 2, 3)]):
        lam, _, ok = fn(cap=cap)
        assert ok[0] and not ok[1:].any() and np.array_equal(lam[1:], z[1:])
        assert fn(maxiter=2)[0][2] != z[2]  # (uncapped, two steps do move it: the better of start and last)


def test_list_folding_equals_array_folding():
    import synth.spectrum.search as S

    class _Sys:
        n = 3

    rng = np.random.default_rng(0)
    for t in range(400):
        m = int(rng.integers(1, 12))
        lam = rng.standard_normal(m) + 3j * rng.standard_normal(m)
        lam[int(rng.integers(0, m))] = lam[0].conj() if t % 2 else lam[0] * (1 + 1e-10)
        if m > 2:
            lam[1] = lam[1].real + 1j * (0.0, 1e-15, 3e-9, -3e-9)[t % 4]
        if m > 3:
            lam[3] = lam[2] * (1 + (1e-5, 1e-10)[t % 2])  # two roots, or one seen twice
        res, ok = rng.choice([1e-16, 1e-3], m), rng.random(m) < 0.8
        notes_list, notes_arr = [], []
        a = S._fold_lists(lam.copy(), res.copy(), ok & (res <= 1e-9), notes_list)
        old, S.SCALAR_MAX = S.SCALAR_MAX, -1
        old_ref, S.refine_roots = S.refine_roots, lambda system, cand, r=res, g=ok, **kw: (cand, None, r.copy(), g.copy())
        try:
            b = S.distinct_roots(_Sys(), lam.copy(), tol=1e-13, residual_tol=1e-9, norms=None, notes=notes_arr)
        finally:
            S.SCALAR_MAX, S.refine_roots = old, old_ref
        assert all(np.array_equal(x, y) for x, y in zip(a, b)) and notes_list == notes_arr


@pytest.mark.parametrize("idx", range(3))
def test_one_root_lean_degree_below_calibration_still_certified(idx):
    # count = 1: the first pass collocates below MIN_DEGREE (Newton needs a basin, the count checks)
    s = _loops()[idx]
    r = rightmost_roots(s, count=1)
    ref = rightmost_roots(s, count=1, degree=120, certify=False).abscissa
    assert r.certified and r.attempts == 1 and r.degree < MIN_DEGREE, r.message
    assert abs(spectral_abscissa(s) - ref) <= 1e-10 * abs(ref)
    assert rightmost_roots(s, count=3).degree >= MIN_DEGREE  # more roots: the calibrated offset


def test_closed_form_norms_match_array_formulas():
    rng = np.random.default_rng(3)
    for t in range(300):
        n = 1 + t % 2
        s = DelaySystem(rng.standard_normal((n, n)) * 10 ** rng.uniform(-3, 3),
                        [(rng.standard_normal((n, n)), 0.5), (rng.standard_normal((n, n)), 1.0)][: 1 + t % 2])
        a0, ak = spectral_norm_bounds(s)
        allm = np.concatenate([s.A0[None], np.asarray(s.matrices)])
        ab = np.abs(allm)
        ref = np.minimum(np.sqrt((ab ** 2).sum(axis=(1, 2))),
                         np.sqrt(ab.sum(axis=1).max(axis=1) * ab.sum(axis=2).max(axis=1)))
        assert np.allclose(np.r_[a0, ak], ref, rtol=1e-14, atol=0)
        b = root_bounds(s)
        skew = 0.5 * (s.A0 - s.A0.T)
        assert b.nu >= np.linalg.norm(skew, 2) * (1 - 1e-14)
        mu = np.linalg.eigvalsh(0.5 * (s.A0 + s.A0.T))[-1]
        assert mu <= b.mu <= mu + 1e-11 * (1 + abs(mu))


def test_far_left_start_has_no_small_residual():
    """A start whose exp(-lam tau) overflows proves nothing: residual inf, not sigma/inf = 0."""
    import warnings

    from synth.spectrum.newton import relative_residuals
    from synth.systems import DelaySystem

    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        res = relative_residuals(s, np.array([-800.0 + 1.0j, -0.318132 + 1.337236j]))
    assert np.isinf(res[0]) and res[1] < 1e-5
