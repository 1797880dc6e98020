"""The fast paths of synth.spectrum (issue 12) against outside oracles.

Lean first degree (the count as safety net), closed-form Newton and residual
for ``n <= 2``, and the count's complex-point sampling: each checked against
Lambert W, an SVD, an independent winding count, or a high fixed degree.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import lambertw

from synth import ArtificialDelayController, DelayedFeedbackPlant, DelaySystem, delay_closed_loop
from synth.spectrum import rightmost_roots, spectral_abscissa
from synth.spectrum.certificate import count_zeros
from synth.spectrum.newton import refine_roots, refine_roots_small, relative_residuals


def _loops() -> list[DelaySystem]:
    ex34 = delay_closed_loop(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3565, 0.3565),
                             ArtificialDelayController.scalar(a_c=-6.9719, b_c=-13.9439, tau_c=0.3565))
    ex36 = delay_closed_loop(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25),
                             ArtificialDelayController.scalar(a_c=-5.2229, b_c=-10.4469, tau_c=0.34))
    fig311 = delay_closed_loop(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.348, 0.724),
                               ArtificialDelayController.scalar(a_c=-6.590395097443169, b_c=-13.180798841694848,
                                                                tau_c=0.724))
    return [ex34, ex36, fig311]


def _random(n: int, k: int, seed: int) -> DelaySystem:
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) / np.sqrt(n) - 1.2 * np.eye(n)
    taus = rng.uniform(0.2, 1.5, k)
    return DelaySystem(A0, [(rng.standard_normal((n, n)) / np.sqrt(n * k), float(t)) for t in taus])


def test_small_newton_hits_lambert_w():
    # x' = a x + b x(t - tau): roots a + W_k(b tau e^{-a tau}) / tau; starts 2% off
    for a, b, tau in ((0.0, -1.0, 1.0), (2.0, -2.1, 0.45), (-1.0, -5.0, 0.5)):
        s = DelaySystem([[a]], [([[b]], tau)])
        exact = np.array([a + complex(lambertw(b * tau * np.exp(-a * tau), k)) / tau for k in range(0, 6)])
        lam, res, ok = refine_roots_small(s, exact * (1.02 + 0.01j))
        assert ok.all() and np.all(res < 1e-13)
        assert np.max(np.abs(lam - exact) / np.abs(exact)) < 1e-12


def test_small_newton_agrees_with_bordered_newton_and_svd():
    for s in _loops() + [_random(2, k, seed) for k in (1, 2, 3) for seed in range(3)]:
        r = rightmost_roots(s, count=4, degree=60, certify=False)
        start = r.roots * (1 + 1e-4)
        l1, _, _, ok1 = refine_roots(s, start)
        l2, res2, ok2 = refine_roots_small(s, start)
        # Fig 3.11's optimum has a near-double pair (-0.004977 +- 5e-5j): det-Newton may stall there
        # (reported, and the search retries those starts with the bordered Newton); where both
        # converge they agree to 1e-9 (that pair is conditioned ~ 1/sqrt(eps))
        assert ok1.all() and ok2.sum() >= ok2.size - 2
        assert np.max(np.abs(l1 - l2)[ok2] / np.maximum(1.0, np.abs(l1[ok2]))) < 1e-9
        assert np.all(res2[~ok2] > 0) and rightmost_roots(s, count=4).certified
        z = start + 0.3 + 0.7j  # away from roots: the closed-form sigma_min is the SVD's
        _, res_far, _ = refine_roots_small(s, z, maxiter=0)
        assert np.allclose(res_far, relative_residuals(s, z), rtol=1e-10, atol=0)


def test_small_newton_reports_failure():
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    lam, res, ok = refine_roots_small(s, np.array([-0.3 + 1.3j, 50.0 + 0j]), maxiter=2)
    assert not ok[1] and res[1] > 1e-3  # two steps from 50: not a root, and not called one


@pytest.mark.parametrize("idx", range(3))
def test_thesis_loops_lean_certified_and_accurate(idx):
    s = _loops()[idx]
    r = rightmost_roots(s, count=1)
    ref = rightmost_roots(s, count=1, degree=120, certify=False).abscissa
    assert r.certified, r.message
    assert abs(r.abscissa - ref) <= 1e-10 * abs(ref)
    # the certified region's roots, counted independently on a fine fixed grid (numpy det, no refinement)
    lo, hi, h = r.sigma, 25.0, 30.0
    edge = np.concatenate([np.linspace(hi, hi + 1j * h, 40000), np.linspace(hi + 1j * h, lo + 1j * h, 40000),
                           np.linspace(lo + 1j * h, lo, 40000)])
    f = np.linalg.det(np.stack([s.char_matrix(z) for z in edge[::20]]))
    f = np.concatenate([f, np.linalg.det(s.char_matrix(edge[-1]))[None]])
    turns = np.sum(np.angle(f[1:] / f[:-1])) / np.pi
    assert round(turns) == r.zero_count == r.found_in_region


@pytest.mark.parametrize("n,k", [(3, 1), (5, 2), (8, 3), (10, 1)])
def test_random_lean_matches_high_degree(n, k):
    s = _random(n, k, 10 * n + k)
    a = spectral_abscissa(s)
    ref = rightmost_roots(s, count=1, degree=100, certify=False).abscissa
    assert abs(a - ref) <= 1e-10 * max(abs(ref), 1e-3)


def test_count_matches_lambert_w_with_roots_near_edges():
    # x' = -x(t - 1): pairs at -0.3181 +- 1.3372j, -2.0623 +- 7.5886j, ...; edges 1e-3 from a root
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    exact = np.array([complex(lambertw(-1.0, k)) for k in range(-20, 21)])
    for sigma, rho in ((-0.3191, 1.3382), (-2.0613, 7.5896), (-2.0633, 7.5876), (-4.0, 40.0)):
        expected = int(np.sum((exact.real > sigma) & (np.abs(exact.imag) < rho)))
        zc = count_zeros(s, sigma, 3.0, rho)
        assert zc.count == expected, (sigma, rho, zc.message)


def test_phase_rate_is_log_derivative_of_det():
    # the count's safety margin |f'/f| for n <= 2 (closed forms) and n = 3 (slogdet/solve), by central differences
    from synth.spectrum.certificate import _phase

    z = np.array([0.3 + 2.0j, -1.0 + 7.5j, 2.0 + 0.1j])
    for s in _loops() + [_random(1, 2, 1), _random(3, 2, 2)]:
        _, rate, ok = _phase(s, z)
        h = 1e-6
        logdet = [np.log([np.linalg.det(s.char_matrix(x)) for x in w]) for w in (z - h, z + h)]
        assert ok and np.allclose(rate, np.abs((logdet[1] - logdet[0]) / (2 * h)), rtol=1e-6)


def test_fast_path_keeps_the_full_degree():
    # certify=False has no count behind it: its degree must resolve the whole disk |lam| <= rho(sigma)
    from synth.spectrum.degree import degree_for_modulus

    for s in _loops() + [_random(4, 2, 3)]:
        fast = rightmost_roots(s, count=1, certify=False)
        assert fast.degree >= degree_for_modulus(fast.radius, s.tau_max)
        lean = rightmost_roots(s, count=1)
        assert lean.certified and lean.degree <= fast.degree


def test_real_part_bound_holds_and_is_tight():
    # x' = a x + b x(t - tau), b > 0: the real root x = a + b e^{-x tau} (Lambert W_0) attains the bound
    from synth.spectrum.degree import root_bounds

    for a, b, tau in ((2.0, 1.0, 0.5), (-1.0, 3.0, 0.2), (0.0, 0.5, 2.0)):
        s = DelaySystem([[a]], [([[b]], tau)])
        x = (a + complex(lambertw(b * tau * np.exp(-a * tau), 0)) / tau).real
        bound = root_bounds(s).real_max(x - 1.0)
        assert x <= bound <= x + 1e-6 * (1 + abs(x))
    for s in _loops():  # every root right of sigma lies left of the bound
        r = rightmost_roots(s, count=8, sigma=-3.0)
        assert r.certified and np.all(r.roots.real <= root_bounds(s).real_max(-3.0))


def _battery_like(n: int, k: int, seed: int) -> DelaySystem:
    rng = np.random.default_rng(500 + seed)
    A0 = rng.uniform(-3, 3, (n, n))
    return DelaySystem(A0, [(rng.uniform(-3, 3, (n, n)), float(rng.uniform(0.05, 2.0))) for _ in range(k)])


def test_lean_collocation_matrix_is_the_generator():
    # the one-delay template ([A0, 0, .., 0, A1] boundary row) and the general boundary row
    from synth.spectrum.collocation import generator_matrix
    from synth.spectrum.fast import _matrix

    for n, k in ((1, 1), (2, 1), (3, 1), (2, 2), (4, 3)):
        s = _battery_like(n, k, 10 * n + k)
        for N in (4, 7):
            M = _matrix(s, N)
            assert M.shape == (n * (N + 1),) * 2 and np.array_equal(M, generator_matrix(s, N))


def test_lean_closed_form_det_matches_numpy_det():
    from synth.spectrum.fast import _terms1

    z = np.array([0.3 + 2.0j, -1.0 + 7.5j, 2.0 + 0.1j, -0.4 + 0.0j])
    h = 1e-6
    for s in [_loops()[0], _random(1, 1, 3), _random(2, 1, 4), _battery_like(2, 1, 5)]:
        f, df = _terms1(s, z)
        def det(w, s=s):
            return np.array([np.linalg.det(s.char_matrix(x)) for x in w])

        assert np.allclose(f, det(z), rtol=1e-12, atol=0)
        assert np.allclose(df, (det(z + h) - det(z - h)) / (2 * h), rtol=1e-6, atol=0)


def test_lean_sampling_obeys_the_resolution_rule_and_counts_right():
    # _sampled may answer only if the rule of count_zeros holds on its samples (here re-evaluated with
    # numpy's det and per-segment steps); its count is then the independent winding, and count_zeros'
    from synth.spectrum.fast import _path, _sampled, _terms1

    answered = declined = 0
    for seed in range(12):
        s = _battery_like(2, 1, seed) if seed % 2 else _random(2, 1, seed)
        roots = rightmost_roots(s, count=6).roots
        for sigma, W, rho, c in ((roots[0].real - 0.3, 4.0, 6.0, 4), (roots[0].real - 0.3, 4.0, 6.0, 12),
                                 (roots[-1].real - 0.05, 3.0, 9.0, 8), (roots[-1].real - 0.05, 3.0, 9.0, 30)):
            up = [p for p in roots if sigma + 1e-3 < p.real < sigma + W - 1e-3 and 0 <= p.imag < rho - 1e-3]
            poles = np.array(up + [p.conjugate() for p in up if p.imag > 0], dtype=complex)  # conjugate-closed
            got = _sampled(s, None, sigma, W, rho, poles, c, c)
            R, J = _path(c, c)
            z = sigma + W * R + rho * J
            assert z[0] == sigma + W and z[-1] == sigma and z[c] == complex(sigma + W, rho)
            f = np.array([np.linalg.det(s.char_matrix(x)) for x in z])
            g = f / np.prod(z[:, None] - poles, axis=1)
            _, df = _terms1(s, z)
            rate = np.abs(df / f - np.sum(1.0 / (z[:, None] - poles), axis=1))
            dphi = np.angle(g[1:] / g[:-1])
            need = np.maximum(np.abs(dphi), np.abs(np.diff(z)) * np.maximum(rate[1:], rate[:-1]))
            if got is None:
                declined += 1
                continue
            answered += 1
            assert need.max() <= np.pi / 4
            assert got == round(dphi.sum() / np.pi) + poles.size == count_zeros(s, sigma, sigma + W, rho).count
    assert answered >= 10 and declined >= 5, (answered, declined)


def test_lean_tight_newton_is_the_general_loop():
    # n = 2, one delay: the tight loop of small.py against its general loop (forced by a cap equal to maxiter)
    from synth.spectrum.newton import spectral_norm_bounds
    from synth.spectrum.small import refine_lists

    rng = np.random.default_rng(7)
    stalled = 0
    for seed in range(10):
        s = _battery_like(2, 1, seed)
        starts = list(rng.standard_normal(6) * 3 + 1j * np.abs(rng.standard_normal(6)) * 5) + [0.3 + 0j]
        real = [z.imag == 0 for z in starts]
        nb = spectral_norm_bounds(s)
        tight = refine_lists(s, starts, real, 1e-13, 30, nb)
        general = refine_lists(s, starts, real, 1e-13, 30, nb, cap=[30] * len(starts))
        assert tight == general
        stalled += len(starts) - sum(tight[2])
    assert stalled >= 1  # the bordered and report-the-start branches are exercised


def test_lean_resolution_rule_boundaries():
    # the phase step and the rate bound of count_zeros' rule (pi/4 each), a NaN sample, a non-integral total
    from synth.spectrum.fast import _turns

    def unit(steps):
        return np.exp(1j * np.concatenate([[0.0], np.cumsum(steps)]))

    flat = np.zeros(9)
    fine = np.full(8, np.pi / 8)  # 8 steps of pi/8: one half-turn
    assert _turns(unit(fine), flat, 1.0) == 1
    assert _turns(unit(-fine), flat, 1.0) == -1
    for big in (np.pi / 4 * (1 + 1e-9), np.pi / 3):  # one step just over pi/4 (the total still a half-turn)
        steps = np.concatenate([[big], np.full(7, (np.pi - big) / 7)])
        assert _turns(unit(steps), flat, 1.0) is None
    steps = np.concatenate([[np.pi / 4 * (1 - 1e-9)], np.full(7, (np.pi - np.pi / 4 * (1 - 1e-9)) / 7)])
    assert _turns(unit(steps), flat, 1.0) == 1
    rate = np.full(9, 1.0)
    assert _turns(unit(fine), rate, np.pi / 4 * (1 - 1e-9)) == 1
    assert _turns(unit(fine), rate, np.pi / 4 * (1 + 1e-9)) is None
    nan_u, nan_rate = unit(fine), rate.copy()
    nan_u[4] = np.nan
    nan_rate[4] = np.nan
    with np.errstate(invalid="ignore"):  # (as inside the count)
        assert _turns(nan_u, flat, 1.0) is None and _turns(unit(fine), nan_rate, 0.1) is None
    assert _turns(unit(np.full(8, np.pi / 16)), flat, 1.0) is None  # half of a half-turn: not real at both ends
