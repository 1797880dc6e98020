"""The lean certified pass of spectral_abscissa (synth/spectrum/fast.py, issue 12)."""

import math

import numpy as np
import pytest

from synth.bench.spectrum import peer_loops, random_system
from synth.spectrum import fast, rightmost_roots, spectral_abscissa, two
from synth.spectrum.certificate import _inner_poles, count_zeros
from synth.spectrum.degree import root_bounds
from synth.spectrum.newton import char_matrices, spectral_norm_bounds
from synth.spectrum.search import _error_radius
from synth.systems import DelaySystem


def _lean(s):
    nb = spectral_norm_bounds(s)
    return fast.lean_abscissa(s, root_bounds(s, nb), nb, 160)


@pytest.mark.parametrize("n", [1, 2])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_det_terms_match_the_matrix_determinant(n, k):
    s = random_system(n, k, seed=3)
    z = np.linspace(-1.0, 2.0, 25) + 1j * np.linspace(0.0, 9.0, 25)
    f, df = fast.det_terms(fast.det_coefficients(s), z)
    D, dD = char_matrices(s, z)
    f_ref = np.linalg.det(D)
    df_ref = f_ref * np.trace(np.linalg.solve(D, dD), axis1=1, axis2=2)
    assert np.max(np.abs(f - f_ref) / np.abs(f_ref)) < 1e-12
    assert np.max(np.abs(df - df_ref) / np.abs(df_ref)) < 1e-12


def _systems():
    out = list(peer_loops().values())
    out += [random_system(n, k, seed=s) for n in (1, 2, 3, 4) for k in (1, 2) for s in (1, 7)]
    return out


def test_lean_pass_certifies_the_value_of_the_general_path():
    for s in _systems():
        v = _lean(s)
        r = rightmost_roots(s, count=1)
        assert v is not None and r.certified
        assert abs(v - r.abscissa) <= 1e-12 * max(1.0, abs(v))


def test_fast_count_equals_count_zeros():
    s = peer_loops()["Ex 3.4 (1 delay)"]
    coef = fast.det_coefficients(s)
    r = rightmost_roots(s, count=4)
    poles = r.roots[r.root_converged]
    for sig, hi, rho in [(-0.1, 5.0, 16.6), (-2.0, 3.0, 30.0), (0.01, 2.0, 10.0), (-0.5, 1.0, 4.0)]:
        ref = count_zeros(s, sig, hi, rho).count
        inner = _inner_poles([p for p in poles.tolist() if p.imag >= 0], sig, hi, rho)
        assert ref is not None
        assert fast._count(s, coef, sig, hi, rho, inner) == ref
        assert fast._count(s, coef, sig, hi, rho, np.zeros(0, complex)) == ref


def test_fast_count_refuses_a_sample_on_a_root():
    # det Delta = lam (A0 = A1 = 0): the corner sigma = 0 of the contour is a root
    s = DelaySystem([[0.0]], [([[0.0]], 1.0)])
    assert fast._count(s, fast.det_coefficients(s), 0.0, 1.0, 1.0, np.zeros(0, complex)) is None


def test_a_disagreeing_count_is_not_certified_and_falls_back(monkeypatch):
    s = peer_loops()["Ex 3.4 (1 delay)"]
    good = _lean(s)
    calls = []
    real = rightmost_roots

    def spy(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(fast, "_count", lambda *a, **k: 5)  # one root more than the four found
    monkeypatch.setattr(two, "count_two", lambda *a, **k: 5)  # (the proven count of the 2 x 2 pass)
    assert _lean(s) is None and two.two_abscissa(s, 160, 1e5) is None
    monkeypatch.setattr("synth.spectrum.roots.rightmost_roots", spy)
    fallback = spectral_abscissa(s)
    assert calls
    # two Newton paths on a root of modulus ~9e-3 (abscissa ~ -3.8e-4): agreement is judged against the
    # first-order error radius of the root (backward error max(residual, 4 eps) over the rate of
    # sigma_min, ~1e-11 here), not a relative tolerance on a small real part (they differed by 6e-16)
    r = rightmost_roots(s, count=1)
    radius = _error_radius(s, complex(r.roots[0]), float(r.residuals[0]), spectral_norm_bounds(s))
    assert r.certified and radius < 1e-7 * abs(good)  # still a sharp comparison (3e-8 relative here)
    assert abs(fallback - good) <= radius


def test_lean_pass_needs_the_returned_root_converged(monkeypatch):
    s = random_system(2, 1, seed=7)
    orig = fast.refine_lists

    def unconverged(*a, **k):  # the rightmost root unconverged, the others as they were
        lam, res, ok = orig(*a, **k)
        ok = list(ok)
        ok[int(np.argmax([z.real for z in lam]))] = False
        return lam, res, ok

    monkeypatch.setattr(fast, "refine_lists", unconverged)
    # a count that agrees with the good roots found: only the returned root's flag can refuse
    monkeypatch.setattr(fast, "_count", lambda *a, **k: 0)
    cand, real, tol, maxiter, nb = _starts(s)
    assert len(orig(s, cand.tolist(), real.tolist(), tol, maxiter, nb)[0]) == 1 and _lean(s) is None


def _starts(s):
    nb = spectral_norm_bounds(s)
    wr, wi, sig, rho = fast._eigen(s, root_bounds(s, nb), 160)
    lo, r2 = sig - 0.05 * (1.0 + abs(sig)), (1.1 * rho + 1.0) ** 2
    cand = np.array([complex(x, y) for x, y in zip(wr, wi) if y >= 0 and x >= lo and x * x + y * y <= r2])
    return cand, cand.imag == 0, 1e-13, 30, nb
