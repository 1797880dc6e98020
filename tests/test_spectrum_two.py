"""The 2 x 2 one-delay lean pass (synth.spectrum.two): oracles outside the code.

* Lambert W: for ``A0 = T diag(a) T^-1``, ``A1 = T diag(b) T^-1`` the characteristic roots are those of
  the scalar equations ``s = a_i + b_i e^{-tau s}``, i.e. ``a_i + W_k(b_i tau e^{-a_i tau}) / tau`` over
  every branch ``k`` (scipy.special.lambertw): the abscissa, and the exact number of roots in a box;
* a numpy-determinant argument principle (``synth.bench.spectrum_battery.roots_right_of``, no code
  shared with synth.spectrum) on random non-normal systems.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import lambertw

from synth.bench.spectrum_battery import roots_right_of
from synth.spectrum import spectral_abscissa, two
from synth.systems import DelaySystem


def _lambert_roots(a: float, b: float, tau: float, branches: int = 60) -> np.ndarray:
    x = b * tau * math.exp(-a * tau)
    return np.array([a + complex(lambertw(x, k)) / tau for k in range(-branches, branches + 1)])


def _similar(rng, a, b, tau):
    T = rng.standard_normal((2, 2)) + 2.0 * np.eye(2)
    Ti = np.linalg.inv(T)
    return DelaySystem(T @ np.diag(a) @ Ti, [(T @ np.diag(b) @ Ti, tau)])


def _lambert_cases(count: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a, b = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        tau = float(np.exp(rng.uniform(np.log(0.1), np.log(3.0))))
        yield a, b, tau, _similar(rng, a, b, tau)


def test_abscissa_matches_lambert_w_on_coupled_systems():
    n_checked = 0
    for a, b, tau, s in _lambert_cases(40, 3):
        roots = np.concatenate([_lambert_roots(a[i], b[i], tau) for i in range(2)])
        ref = float(np.max(roots.real))
        got = two.two_abscissa(s, 160, 1e5)
        assert got is not None  # a certified pass on these well-separated spectra
        assert abs(got - ref) <= 1e-9 * (1.0 + abs(ref))
        assert spectral_abscissa(s) == got
        n_checked += 1
    assert n_checked == 40


def test_count_two_equals_the_lambert_w_count_in_random_boxes():
    rng = np.random.default_rng(11)
    hits = 0
    for a, b, tau, s in _lambert_cases(60, 5):
        roots = np.concatenate([_lambert_roots(a[i], b[i], tau) for i in range(2)])
        sig = float(rng.uniform(-3, 2))
        hi, rho = sig + float(rng.uniform(0.3, 6)), float(rng.uniform(0.3, 12))
        inside = int(np.sum((roots.real > sig) & (roots.real < hi) & (np.abs(roots.imag) < rho)))
        near = np.min(np.abs(np.concatenate([roots.real - sig, roots.real - hi, np.abs(roots.imag) - rho])))
        got = two.count_two(s.A0.ravel().tolist(), s.matrices[0].ravel().tolist(), tau, sig, hi, rho)
        if near > 1e-6:  # (a root within 1e-6 of the contour may leave it unresolved: None, never wrong)
            assert got == inside
            hits += inside > 0
        else:
            assert got in (None, inside)
    assert hits >= 20  # boxes that do hold roots


def test_count_two_is_not_fooled_by_a_root_next_to_the_edge():
    # x' = -x(t - 1) in the second coordinate: a pair at -0.3181 +- 1.3372j; edges 1e-3 on either side
    a, m = [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, -1.0]
    r = complex(lambertw(-1.0, 0)).real
    assert two.count_two(a, m, 1.0, r - 1e-3, 2.0, 4.0) == 2
    assert two.count_two(a, m, 1.0, r + 1e-3, 2.0, 4.0) == 0
    assert two.count_two(a, m, 1.0, r - 1e-3, 2.0, 1.3372) == 0  # the pair just above the top edge
    assert two.count_two(a, m, 1.0, r - 1e-3, 2.0, 1.3373) == 2


def test_abscissa_agrees_with_a_numpy_determinant_count():
    rng = np.random.default_rng(8)
    for _ in range(12):
        s = DelaySystem(rng.uniform(-3, 3, (2, 2)), [(rng.uniform(-3, 3, (2, 2)), float(rng.uniform(0.1, 2.0)))])
        alpha = two.two_abscissa(s, 160, 1e5)
        assert alpha is not None
        eps = 1e-6 * (1.0 + abs(alpha))
        assert roots_right_of(s, alpha + eps) == 0 and roots_right_of(s, alpha - eps) >= 1


def test_a_disagreeing_count_is_refused_and_the_general_path_answers(monkeypatch):
    a, b, tau, s = next(_lambert_cases(1, 3))
    good = two.two_abscissa(s, 160, 1e5)
    orig = two.count_two
    monkeypatch.setattr(two, "count_two", lambda *x, **k: orig(*x, **k) + 1)  # one root more than found
    assert two.two_abscissa(s, 160, 1e5) is None
    assert abs(spectral_abscissa(s) - good) <= 1e-9 * (1.0 + abs(good))  # (.fast / rightmost_roots)
    monkeypatch.setattr(two, "count_two", lambda *x, **k: None)  # unresolved
    assert two.two_abscissa(s, 160, 1e5) is None


def test_the_returned_root_must_have_converged(monkeypatch):
    a, b, tau, s = next(_lambert_cases(1, 4))
    orig = two.refine_lists

    def unconverged(*x, **k):
        lam, res, ok = orig(*x, **k)
        ok = list(ok)
        ok[int(np.argmax([z.real for z in lam]))] = False
        return lam, res, ok

    monkeypatch.setattr(two, "refine_lists", unconverged)
    assert two.two_abscissa(s, 160, 1e5) is None


@pytest.mark.parametrize("bad", [dict(sigma=1.0, hi=1.0), dict(sigma=0.0, hi=1.0, rho=0.0)])
def test_count_two_rejects_an_empty_box(bad):
    box = dict(sigma=0.0, hi=1.0, rho=1.0) | bad
    assert two.count_two([0.0] * 4, [0.0, 0.0, 0.0, -1.0], 1.0, **box) is None


def test_too_large_a_scale_is_left_to_the_general_path():
    s = DelaySystem([[0.0, 1.0], [-1.0, 0.0]], [([[0.0, 0.0], [0.0, -1e3]], 1e3)])
    assert two.two_abscissa(s, 160, 1e5) is None


def test_count_scalar_equals_the_lambert_w_count_in_random_boxes():
    # the same rule in synth.spectrum.scalar (n = 1): the exact Lambert-W roots counted in random boxes
    from synth.spectrum.scalar import count_scalar

    rng = np.random.default_rng(12)
    hits = 0
    for _ in range(80):
        a, b = float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))
        tau = float(np.exp(rng.uniform(np.log(0.1), np.log(3.0))))
        roots = _lambert_roots(a, b, tau)
        sig = float(rng.uniform(-3, 2))
        hi, rho = sig + float(rng.uniform(0.3, 6)), float(rng.uniform(0.3, 12))
        inside = int(np.sum((roots.real > sig) & (roots.real < hi) & (np.abs(roots.imag) < rho)))
        near = np.min(np.abs(np.concatenate([roots.real - sig, roots.real - hi, np.abs(roots.imag) - rho])))
        got = count_scalar(a, b, tau, sig, hi, rho)
        if near > 1e-6:
            assert got == inside
            hits += inside > 0
        else:
            assert got in (None, inside)
    assert hits >= 25
