"""Rightmost roots, degree choice and certificate of synth.spectrum, against outside oracles."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import lambertw

from synth import ArtificialDelayController, DelayedFeedbackPlant, DelaySystem, delay_closed_loop
from synth.errors import InvalidValueError
from synth.spectrum import RootsResult, rightmost_roots, spectral_abscissa
from synth.spectrum.certificate import count_zeros
from synth.spectrum.collocation import generator_matrix, generator_sparse
from synth.spectrum.degree import degree_for_modulus, modulus_bound
from synth.spectrum.eigs import collocation_eigenvalues
from synth.spectrum.search import LEAN_MIN


def lambert_roots(a: float, b: float, tau: float, branches: int = 30) -> np.ndarray:
    """Roots ``a + W_k(b tau e^{-a tau}) / tau`` of ``x' = a x + b x(t - tau)``, rightmost first."""
    z = b * tau * np.exp(-a * tau)
    r = np.array([a + complex(lambertw(z, k)) / tau for k in range(-branches, branches + 1)])
    r = np.where(np.abs(r.imag) < 1e-13, r.real + 0j, r)
    up = []  # z real: W_{-k} = conj(W_k); keep the upper half once and mirror it exactly
    for x in r[r.imag >= 0]:
        if all(abs(x - y) > 1e-9 * max(1, abs(x)) for y in up):
            up.append(x)
    up = np.array(up)
    out = np.concatenate([up, up[up.imag > 0].conj()])
    return out[np.lexsort((-out.imag, -out.real))]


def thesis_loop(a_c=-5.2229, b_c=-10.4469, tau_a=0.3, tau_s=0.25, tau_c=0.34):
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, tau_a, tau_s)
    return delay_closed_loop(p, ArtificialDelayController.scalar(a_c, b_c, tau_c))


SCALAR_CASES = [
    (2.0, -2.1, 0.4839),  # near critical: abscissa ~ +1.7e-5
    (0.0, -1.0, 1.0),
    (-1.0, -5.0, 0.5),
    (1.0, 3.0, 0.2),  # unstable real root
    (2.0, -3.0, 0.3),
    (-0.5, 0.2, 2.0),
]


@pytest.mark.parametrize("a, b, tau", SCALAR_CASES)
def test_scalar_roots_match_lambert_w(a, b, tau):
    exact = lambert_roots(a, b, tau)[:8]
    r = rightmost_roots(DelaySystem([[a]], [([[b]], tau)]), count=8)
    assert r.converged and r.certified, r.message
    assert r.roots.size == 8
    assert_allclose(r.roots, exact, rtol=1e-10, atol=1e-12 * np.abs(exact).max())
    assert np.all(r.residuals < 1e-13)


def test_near_critical_sign_of_abscissa():
    a, b, tau = 2.0, -2.1, 0.4839
    exact = lambert_roots(a, b, tau)[0].real
    alpha = spectral_abscissa(DelaySystem([[a]], [([[b]], tau)]))
    assert 0 < exact < 1e-4  # the oracle says: barely unstable
    assert_allclose(alpha, exact, rtol=1e-8, atol=1e-13)


def test_ode_case_equals_eigvals():
    rng = np.random.default_rng(1)
    A = rng.standard_normal((5, 5))
    r = rightmost_roots(DelaySystem(A), count=5)
    ev = np.linalg.eigvals(A)
    ev = ev[np.lexsort((-ev.imag, -ev.real))]
    assert r.method == "ode" and r.certified and r.converged
    assert_allclose(r.roots, ev, rtol=1e-12, atol=1e-12)
    assert_allclose(spectral_abscissa(DelaySystem(A)), ev.real.max(), rtol=1e-12)


def test_collocation_error_falls_with_degree():
    a, b, tau = 0.0, -1.0, 1.0
    exact = lambert_roots(a, b, tau)[:6]
    s = DelaySystem([[a]], [([[b]], tau)])
    errs = []
    for N in (3, 4, 6, 8, 10, 12, 16):
        ev, _, _ = collocation_eigenvalues(s, N)
        errs.append(max(np.min(np.abs(ev - z)) for z in exact[:2]))
    # spectral convergence down to roundoff
    assert all(e2 < 0.2 * e1 for e1, e2 in zip(errs[:-1], errs[1:-1])), errs
    assert errs[0] > 1e-3 and errs[-1] < 1e-12, errs
    # the six rightmost need more points, and get them from the a priori degree
    ev, _, _ = collocation_eigenvalues(s, degree_for_modulus(np.abs(exact).max(), tau))
    assert max(np.min(np.abs(ev - z)) / abs(z) for z in exact) < 1e-3


def test_degree_rule_resolves_lambert_roots():
    # calibration check on a case not used to fit the rule: 1e-3 relative at the chosen degree
    a, b, tau = 0.5, -4.0, 0.7
    exact = lambert_roots(a, b, tau, branches=12)
    s = DelaySystem([[a]], [([[b]], tau)])
    for z in exact[::4]:
        ev, _, _ = collocation_eigenvalues(s, degree_for_modulus(abs(z), tau))
        assert np.min(np.abs(ev - z)) / abs(z) < 1e-3


def test_modulus_bound_contains_all_roots_right_of_sigma():
    a, b, tau = -1.0, -5.0, 0.5
    exact = lambert_roots(a, b, tau, branches=40)
    for sigma in (-8.0, -3.0, 0.0):
        inside = exact[exact.real >= sigma]
        assert np.all(np.abs(inside) <= modulus_bound(DelaySystem([[a]], [([[b]], tau)]), sigma))


def test_conjugates_exact_and_sorted():
    r = rightmost_roots(thesis_loop(), count=9)
    z = r.roots
    assert np.all(np.diff(z.real) <= 0)
    for x in z[:-1][z[:-1].imag > 0]:  # count=9 may cut the last pair
        assert np.any(z == np.conj(x))  # exactly, not approximately
    pos = np.flatnonzero(z.imag > 0)
    assert all(z[i + 1] == np.conj(z[i]) for i in pos if i + 1 < z.size)


@pytest.mark.parametrize(
    "system",
    [
        thesis_loop(tau_a=0.3565, tau_s=0.3565, tau_c=0.3565, a_c=-13.9439, b_c=-6.9719),  # Ex. 3.4: one delay
        thesis_loop(tau_a=0.3, tau_s=0.25, tau_c=0.25),  # two delays
        thesis_loop(),  # three delays
    ],
    ids=["1delay", "2delays", "3delays"],
)
def test_thesis_loops_agree_with_high_degree(system):
    r = rightmost_roots(system, count=6)
    assert r.certified and r.converged, r.message
    ref, _, _ = collocation_eigenvalues(system, 90)
    for z in r.roots:  # every refined root is (close to) an eigenvalue of a much finer collocation
        assert np.min(np.abs(ref - z)) < 1e-8 * (1 + abs(z))
    fixed = rightmost_roots(system, count=6, degree=60)
    assert_allclose(fixed.roots, r.roots, rtol=1e-11, atol=1e-12)
    assert_allclose(spectral_abscissa(system), r.abscissa, rtol=1e-10, atol=1e-13)


def test_certificate_counts_lambert_roots():
    a, b, tau = -1.0, -5.0, 0.5
    s = DelaySystem([[a]], [([[b]], tau)])
    exact = lambert_roots(a, b, tau, branches=40)
    for sigma, rho in ((-3.0, 30.0), (-6.1, 60.0)):
        zc = count_zeros(s, sigma, 20.0, rho)
        expected = int(np.sum((exact.real > sigma) & (np.abs(exact.imag) < rho)))
        assert zc.success and zc.count == expected, zc.message


def test_certificate_catches_too_low_degree():
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    good = rightmost_roots(s, count=6, sigma=-3.0)
    bad = rightmost_roots(s, count=6, sigma=-3.0, degree=4)
    assert good.certified and good.zero_count == good.found_in_region == 6
    assert not bad.certified
    assert bad.zero_count == 6 and bad.found_in_region < 6
    assert "argument principle counts 6" in bad.message
    assert bad.root_converged.shape == bad.roots.shape and bad.root_converged.dtype == bool


def test_double_root_is_not_certified():
    # x' = x - x(t - 1): lam = 1 + W(-1/e) = 0 is a double root (branch point of W)
    r = rightmost_roots(DelaySystem([[1.0]], [([[-1.0]], 1.0)]), count=3)
    assert abs(r.roots[0]) < 1e-6
    assert not r.certified
    assert "multiple root" in r.message


def test_fast_path_is_not_labelled_certified():
    r = rightmost_roots(thesis_loop(), count=1, certify=False)
    assert not r.certified and r.zero_count is None and "certify=False" in r.message


def test_root_at_origin_of_chapter3_structure():
    # det(A0 + sum A_k) = -(a a_c - b b_c) = 0 puts a root at 0 for every delay
    s = thesis_loop(a_c=-5.0, b_c=-10.0)
    assert abs(np.linalg.det(s.at_zero_delay())) < 1e-12
    r = rightmost_roots(s, count=4)
    assert np.min(np.abs(r.roots)) < 1e-12
    rs = rightmost_roots(s, count=4, method="sparse")
    assert_allclose(np.sort_complex(rs.roots), np.sort_complex(r.roots), rtol=1e-10, atol=1e-12)


def test_sparse_matches_dense_random_system():
    rng = np.random.default_rng(7)
    n = 12
    A0 = rng.standard_normal((n, n)) - 3.0 * np.eye(n)
    s = DelaySystem(A0, [(0.5 * rng.standard_normal((n, n)), 0.4), (0.3 * rng.standard_normal((n, n)), 1.0)])
    d = rightmost_roots(s, count=8, method="dense", certify=False)
    sp = rightmost_roots(s, count=8, method="sparse", certify=False)
    assert sp.method == "sparse" and d.method == "dense"
    assert_allclose(sp.roots, d.roots, rtol=1e-10, atol=1e-12)
    M = generator_matrix(s, 10)
    assert_allclose(generator_sparse(s, 10).toarray(), M, rtol=0, atol=0)


def test_result_fields():
    r = rightmost_roots(thesis_loop(), count=3)
    assert isinstance(r, RootsResult)
    assert r.roots.shape == r.residuals.shape == r.root_converged.shape == (3,)
    assert r.degree >= LEAN_MIN and r.sigma < r.abscissa and r.radius > abs(r.roots).max()
    assert r.abscissa == r.roots[0].real


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(count=0), "count must be an integer >= 1"),
        (dict(count=2.5), "count must be an integer"),
        (dict(count=True), "count must be an integer"),
        (dict(degree=1), "degree must be an integer >= 2"),
        (dict(degree=3.0), "degree must be an integer"),
        (dict(max_degree=0), "max_degree must be an integer"),
        (dict(sigma=float("nan")), "sigma must be a finite real number"),
        (dict(sigma="left"), "sigma must be a finite real number"),
        (dict(margin=-1.0), "margin must be a positive finite number"),
        (dict(method="qr"), "method must be 'auto', 'dense' or 'sparse'"),
        (dict(tol=0.0), "tol must be a positive finite number"),
    ],
)
def test_bad_options_raise(kwargs, match):
    with pytest.raises(InvalidValueError, match=match):
        rightmost_roots(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), **kwargs)


def test_non_delay_system_raises():
    with pytest.raises(InvalidValueError, match="system must be a DelaySystem; got ndarray"):
        rightmost_roots(np.eye(2))
    with pytest.raises(InvalidValueError, match="system must be a DelaySystem; got tuple"):
        spectral_abscissa(([[0.0]], []))


def test_count_zeros_rejects_bad_rectangle():
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    with pytest.raises(InvalidValueError, match="sigma_hi must exceed sigma"):
        count_zeros(s, 1.0, 0.0, 5.0)
    with pytest.raises(InvalidValueError, match="rho must be positive"):
        count_zeros(s, -1.0, 1.0, 0.0)
    with pytest.raises(InvalidValueError, match="rectangle must be finite"):
        count_zeros(s, -np.inf, 1.0, 1.0)


def test_certificate_on_n20_system_matches_fine_collocation():
    # regression: sampling the phase alone aliased here (counted 3 roots instead of 1)
    from synth.bench.spectrum import random_system
    from synth.spectrum.newton import refine_roots

    s = random_system(20, 2)
    ev, _, _ = collocation_eigenvalues(s, 40)
    sigma = -0.295275
    lam, _, _, ok = refine_roots(s, ev[ev.real > sigma - 0.5])
    expected = len({(round(z.real, 8), round(z.imag, 8)) for z in lam[ok] if z.real > sigma})
    zc = count_zeros(s, sigma, 11.4, 11.4)
    assert zc.success and zc.count == expected == 1, zc.message
    r = rightmost_roots(s, count=1)
    assert r.certified and r.zero_count == 1, r.message


def test_converged_flag_consistent_with_per_root_flags():
    s = thesis_loop()
    for kwargs in (dict(), dict(degree=3), dict(degree=3, sigma=-2.0)):
        r = rightmost_roots(s, count=6, **kwargs)
        assert r.converged == bool(r.root_converged.all() and r.roots.size > 0)
        assert np.all(r.residuals[r.root_converged] < 1e-9)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(count=10**6), "count must be an integer >= 1 and <= 161"),
        (dict(sigma="1.5"), "sigma must be a finite real number; got '1.5'"),
        (dict(sigma=True), "sigma must be a finite real number; got True"),
        (dict(margin=None, tol=None), "tol must be a positive finite number; got None"),
        (dict(certify="yes"), "certify must be True or False"),
        (dict(max_points=True), "max_points must be an integer"),
    ],
)
def test_bad_inputs_of_issue8_raise(kwargs, match):
    with pytest.raises(InvalidValueError, match=match):
        rightmost_roots(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), **kwargs)


def test_huge_delay_and_count_keyword_raise_value_errors():
    s = DelaySystem([[-1.0]], [([[0.5]], 1e12)])
    with pytest.raises(InvalidValueError, match="tau_max .* exceeds 1e\\+05 \\(delay tau1 = 1e\\+12\\)"):
        spectral_abscissa(s)
    with pytest.raises(InvalidValueError, match="count is not an option of spectral_abscissa"):
        spectral_abscissa(thesis_loop(), count=3)
    with pytest.raises(InvalidValueError, match="unknown option"):
        spectral_abscissa(thesis_loop(), degre=3)
    assert issubclass(InvalidValueError, ValueError)


def test_default_abscissa_warns_when_it_cannot_certify():
    import warnings

    from synth.errors import UncertifiedWarning

    # x' = -x(t - 1) - 8 x(t - 0.1): roots far out need N ~ 20; a cap of 3 leaves them unresolved
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0), ([[-8.0]], 0.1)])
    with pytest.warns(UncertifiedWarning, match="not certified"):
        spectral_abscissa(s, max_degree=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spectral_abscissa(s, max_degree=3, certify=False)  # the documented fast path: no count, no warning
        spectral_abscissa(s)  # certified with the default cap


def test_upper_estimate_converging_to_lower_root_is_not_listed_twice():
    from synth.spectrum.search import distinct_roots

    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    lower = np.conj(lambert_roots(0.0, -1.0, 1.0)[0])  # -0.318 - 1.337j
    # an upper-half start that Newton carries onto the lower root, next to the upper root itself
    cand = np.array([-0.3181 + 1.3372j, lower + 0.01j])
    notes = []
    z, res, ok = distinct_roots(s, cand, tol=1e-13, residual_tol=1e-9, norms=(0.0, np.array([1.0])), notes=notes)
    assert ok.all() and z.size == 2 and z[0] == np.conj(z[1]), z


def test_region_is_moved_left_of_the_last_returned_root():
    # only one pair lies right of sigma = -1; the other four returned roots must be counted too
    exact = lambert_roots(0.0, -1.0, 1.0)[:6]
    r = rightmost_roots(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), count=6, sigma=-1.0)
    assert r.certified and r.sigma < r.roots[-1].real, r.message
    assert r.zero_count == r.found_in_region >= 6
    assert_allclose(r.roots, exact, rtol=1e-10)
