"""Regression battery: random retarded systems against an independent winding count.

The oracle is written here and shares no code with :mod:`synth.spectrum`: it
samples ``det Delta`` (``numpy.linalg.det``) on the *full* boundary of a
rectangle that holds every root right of ``x`` (exact 2-norm bound), on a
uniform grid refined by plain bisection until no phase step exceeds pi/8.
Checked for each system:

* the default ``spectral_abscissa`` (certified, escalating) either warns or
  returns ``alpha`` with no root in ``Re > alpha + eps`` and one in
  ``Re > alpha - eps``;
* ``rightmost_roots(count=6)`` with ``certified=True`` lists only roots
  (independent relative residual) and skips none right of the last one.

A fast slice runs by default; the full battery (>= 500 systems, n = 1..12,
1..3 delays, including the sparse regime n = 8..12 with entries ~ 3) is
``-m slow``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from synth import DelaySystem
from synth.errors import UncertifiedWarning
from synth.spectrum import rightmost_roots, spectral_abscissa


def random_system(seed: int) -> DelaySystem:
    """Seeded families: mild (scaled normal), wild (entries U(-3, 3), delays 0.05..3), marginal."""
    rng = np.random.default_rng(seed)
    n = 1 + seed % 12
    K = 1 + (seed // 12) % 3
    family = (seed // 36) % 3
    if family == 0:
        A0 = rng.standard_normal((n, n)) / np.sqrt(n) - rng.uniform(0, 2) * np.eye(n)
        terms = [(rng.standard_normal((n, n)) / np.sqrt(n * K), float(rng.uniform(0.1, 1.5))) for _ in range(K)]
    elif family == 1:
        A0 = rng.uniform(-3, 3, (n, n))
        terms = [(rng.uniform(-3, 3, (n, n)), float(np.exp(rng.uniform(np.log(0.05), np.log(3.0)))))
                 for _ in range(K)]
    else:  # x' = A0 x + A1 x(t - tau) shifted so that the abscissa is near 0
        A0 = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
        terms = [(rng.standard_normal((n, n)) * 1.5 / np.sqrt(K), float(rng.uniform(0.2, 1.0))) for _ in range(K)]
    return DelaySystem(A0, terms)


def _det(system: DelaySystem, z: np.ndarray) -> np.ndarray:
    n = system.n
    D = z[:, None, None] * np.eye(n) - system.A0
    for A, t in zip(system.matrices, system.delays):
        D = D - np.exp(-z * t)[:, None, None] * A
    return np.linalg.det(D)


def roots_right_of(system: DelaySystem, x: float, budget: int = 400_000) -> int:
    """Number of roots with ``Re > x`` by a fine-sampled argument principle (independent oracle)."""
    R = float(np.linalg.norm(system.A0, 2)) + sum(
        float(np.linalg.norm(A, 2)) * math.exp(-x * t) for A, t in zip(system.matrices, system.delays))
    X, Y = max(x, R) + 1.0, R + 1.0
    corners = [x - 1j * Y, X - 1j * Y, X + 1j * Y, x + 1j * Y, x - 1j * Y]
    h = min(0.05, 0.1 / max(system.delays, default=1.0))
    pts = [np.linspace(a, b, max(16, int(abs(b - a) / h)), endpoint=False) for a, b in zip(corners, corners[1:])]
    z = np.concatenate(pts + [np.array([corners[0]])])
    f = _det(system, z)
    while True:
        step = np.angle(f[1:] / f[:-1])
        bad = np.flatnonzero(np.abs(step) > np.pi / 8)
        if bad.size == 0:
            break
        assert z.size + bad.size < budget, "oracle could not resolve the phase"
        assert np.min(np.abs(z[bad + 1] - z[bad])) > 1e-12 * (1 + abs(x)), "root on the oracle contour"
        mid = 0.5 * (z[bad] + z[bad + 1])
        z = np.insert(z, bad + 1, mid)
        f = np.insert(f, bad + 1, _det(system, mid))
    return int(round(np.sum(np.angle(f[1:] / f[:-1])) / (2 * np.pi)))


def rel_residual(system: DelaySystem, lam: complex) -> float:
    D = lam * np.eye(system.n) - system.A0
    scale = abs(lam) + np.linalg.norm(system.A0, 2)
    for A, t in zip(system.matrices, system.delays):
        D = D - np.exp(-lam * t) * A
        scale += np.linalg.norm(A, 2) * abs(np.exp(-lam * t))
    return float(np.linalg.svd(D, compute_uv=False)[-1] / scale)


def check_abscissa(system: DelaySystem) -> str:
    """'ok', 'warned', or raises AssertionError when a default call is silently wrong."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", UncertifiedWarning)
        alpha = spectral_abscissa(system)
    if any(issubclass(x.category, UncertifiedWarning) for x in w):
        return "warned"
    eps = 1e-6 * (1.0 + abs(alpha))
    above = roots_right_of(system, alpha + eps)
    assert above == 0, f"{above} root(s) right of the returned abscissa {alpha!r}"
    assert roots_right_of(system, alpha - eps) >= 1, f"no root near the returned abscissa {alpha!r}"
    return "ok"


def check_certified_roots(system: DelaySystem, count: int = 6) -> bool:
    """Whether certified; raises AssertionError when certified=True is wrong."""
    r = rightmost_roots(system, count=count)
    if not r.certified:
        return False
    z = r.roots
    for lam in z:
        assert rel_residual(system, lam) < 1e-8, f"listed {lam} is not a root"
    for i in range(z.size):  # distinct, conjugates exact
        for j in range(i):
            assert abs(z[i] - z[j]) > 1e-8 * (1 + abs(z[i])), f"{z[i]} listed twice"
    last = z[-1].real
    x = last + 1e-6 * (1 + abs(last))
    listed = int(np.sum(z.real > x))
    assert roots_right_of(system, x) == listed, "a root right of the last returned one was skipped"
    return True


FAST = list(range(0, 108, 3)) + [24 + 36 * 1 + k for k in (7, 8, 9, 10, 11)]  # includes wild n = 8..12, 3 delays


@pytest.mark.parametrize("seed", FAST)
def test_battery_fast_slice(seed):
    s = random_system(seed)
    outcome = check_abscissa(s)
    certified = check_certified_roots(s)
    assert outcome == "ok" or not certified  # a warning is only allowed when nothing could be certified


def test_oracle_against_lambert_w():
    from scipy.special import lambertw

    a, b, tau = 0.5, -4.0, 0.7
    s = DelaySystem([[a]], [([[b]], tau)])
    ex = np.array([a + lambertw(b * tau * np.exp(-a * tau), k) / tau for k in range(-40, 41)])
    for x in (-3.0, -1.0, 0.0):
        assert roots_right_of(s, x) == int(np.sum(ex.real > x))


def test_constructed_sparse_miss_is_found():
    # 11 slow states with a long delay crowd the origin; one fast unstable state sits at 3.34 + 17.6j.
    # A single shift at 0 (the former sparse path) covered |lam| < 4.9 and returned -0.072.
    n = 12
    A0 = np.diag([-0.2] * 11 + [0.0])
    A1 = np.zeros((n, n))
    A1[-1, -1] = -25.0
    A2 = np.zeros((n, n))
    A2[:11, :11] = -0.3 * np.eye(11) + 0.05 * np.random.default_rng(0).standard_normal((11, 11))
    s = DelaySystem(A0, [(A1, 0.1), (A2, 3.0)])
    r = rightmost_roots(s, count=2, method="sparse")
    assert r.certified, r.message
    assert abs(r.roots[0] - (3.34081424 + 17.58536083j)) < 1e-6
    assert check_abscissa(s) == "ok"


@pytest.mark.slow
@pytest.mark.parametrize("block", range(10))
def test_battery_full(block):
    seeds = range(1000 + 54 * block, 1000 + 54 * (block + 1))  # 540 systems in all
    warned = 0
    for seed in seeds:
        s = random_system(seed)
        warned += check_abscissa(s) == "warned"
        check_certified_roots(s)
    assert warned <= 2, f"{warned} of 54 default calls could not be certified"


def test_sparse_tiling_alone_finds_the_far_root():
    # the eigenvalue stage by itself (no count, no escalation): the tiles must reach 3.34 + 17.6j
    from synth.spectrum.eigs import collocation_eigenvalues

    n = 12
    A0 = np.diag([-0.2] * 11 + [0.0])
    A1 = np.zeros((n, n))
    A1[-1, -1] = -25.0
    A2 = np.zeros((n, n))
    A2[:11, :11] = -0.3 * np.eye(11) + 0.05 * np.random.default_rng(0).standard_normal((11, 11))
    s = DelaySystem(A0, [(A1, 0.1), (A2, 3.0)])
    ev, covered, how = collocation_eigenvalues(s, 52, sparse=True, radius=27.0, sigma=-0.18)
    assert how == "sparse" and covered == 27.0
    assert np.min(np.abs(ev - (3.34081424 + 17.58536083j))) < 1e-3


def test_escalation_certifies_what_the_first_pass_could_not():
    # lean first pass (dense N = 20) finds 11 of the 13 roots the count sees; the next degree all
    # (seed 72, the earlier example, now escalates on the region instead: capped far starts)
    s = random_system(12)
    r = rightmost_roots(s, count=6)
    assert r.attempts > 1 and r.certified, r.message
    assert "argument principle counts 13" in r.message and "found 11" in r.message
    assert check_certified_roots(s)
    assert rightmost_roots(random_system(72), count=6).certified
    # formerly the escalating case (the full-degree pass refined two estimates onto one root)
    assert check_certified_roots(random_system(1))
