"""The quasi-polynomial root box of 2 x 2 systems (:class:`synth.spectrum.degree.QuadBox`).

Oracles outside the code: Lambert W (a scalar delay equation times a delay-free factor, hidden
by a random similarity so the matrices are full), Newton on ``det Delta`` from a dense grid of
starts (no collocation), and the certificate of the high-gain thesis loops of Ex. 3.2, whose
norm box needs half a million samples.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import lambertw

from synth import DelaySystem
from synth.spectrum.certificate import unstable_root_count
from synth.spectrum.degree import quad_box, root_bounds
from synth.verify.certify import certify_delay_loop


def _lambert_case(rng):
    """``(lam - a - b e^{-lam tau}) (lam - p) = det Delta`` of ``T diag(a, p) T^-1``, ``T diag(b, 0) T^-1``."""
    a, b, p = rng.uniform(-3, 3), rng.uniform(-4, 4), rng.uniform(-50, 5) * rng.choice([1.0, 1e3])
    tau = rng.uniform(0.1, 2.0)
    T = rng.normal(size=(2, 2)) + 2 * np.eye(2)
    Ti = np.linalg.inv(T)
    s = DelaySystem(T @ np.diag([a, p]) @ Ti, [(T @ np.diag([b, 0.0]) @ Ti, tau)])
    ks = np.arange(-60, 61)
    roots = a + np.array([lambertw(b * tau * np.exp(-a * tau), k) for k in ks]) / tau
    return s, np.concatenate([roots, [p]])


@pytest.mark.parametrize("seed", range(40))
def test_every_lambert_root_right_of_sigma_is_in_the_box(seed):
    rng = np.random.default_rng(seed)
    s, roots = _lambert_case(rng)
    q = quad_box(s)
    for sigma in (-3.0, -1.0, roots.real.max() - 0.5, roots.real.max() - 1e-3):
        hi, height, mod = q.box(sigma)
        inside = roots[roots.real >= sigma]
        assert inside.size >= 1 or sigma > roots.real.max()
        tol = 1e-9 * (1 + np.abs(inside))
        assert np.all(inside.real <= hi + tol), (sigma, inside, hi)
        assert np.all(np.abs(inside.imag) <= height + tol), (sigma, inside, height)
        assert np.all(np.abs(inside) <= mod + tol), (sigma, inside, mod)


def _det(s: DelaySystem, z: np.ndarray) -> np.ndarray:
    """``det Delta(z)`` of a 2 x 2 system, vectorized from its matrices (not from the box's coefficients)."""
    M = z[:, None, None] * np.eye(2) - s.A0 - sum(A * np.exp(-z * t)[:, None, None] for A, t in zip(s.matrices, s.delays))
    return M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]


def _newton_roots(s: DelaySystem, box: float, grid: int = 80) -> np.ndarray:
    """Roots of ``det Delta`` by Newton (finite-difference derivative) from a grid of starts."""
    xs = np.linspace(-box, box, grid)
    z = (xs[:, None] + 1j * xs[None, :]).ravel()
    with np.errstate(all="ignore"):
        for _ in range(80):
            h = 1e-7 * (1 + np.abs(z))
            fz = _det(s, z)
            z = z - fz * h / (_det(s, z + h) - fz)
            z = np.where(np.isfinite(z), z, 0.0)
        ok = np.abs(_det(s, z)) <= 1e-8 * (1 + np.abs(z)) ** 2
    return z[ok]


def test_complex_pole_pair_far_up_the_axis_is_in_the_box():
    # p(lam) has roots -3 +- 20j and the delay term is weak: the roots in Re >= -4 sit near them
    rng = np.random.default_rng(3)
    s = DelaySystem([[-3.0, 20.0], [-20.0, -3.0]], [(0.05 * rng.normal(size=(2, 2)), 0.2)])
    roots = _newton_roots(s, 25.0)
    right = roots[roots.real >= -4.0]
    assert right.size >= 2 and np.abs(right.imag).max() > 19.0
    hi, height, mod = quad_box(s).box(-4.0)
    assert np.all(right.real <= hi) and np.all(np.abs(right.imag) <= height) and np.all(np.abs(right) <= mod)
    assert height < 21.0  # the disks about the poles, not the norm box


def test_high_gain_box_is_tight_and_holds_the_roots():
    # Ex. 3.2's loop as the thesis prints it at tau = 0.5: gains near 5e4 and 1e5
    s = DelaySystem([[2.0, 0.0], [-24262.0, -48525.0]], [([[0.0, 1.0], [0.0, 0.0]], 0.5)])
    b = root_bounds(s)
    norm_height = b.nu + b.strength(-1.0)
    hi, height, _ = quad_box(s).box(-1.0)
    assert norm_height > 1e4 and height < 5.0 and hi < 5.0
    roots = _newton_roots(s, 12.0)
    right = roots[roots.real >= -1.0]
    assert right.size >= 1
    assert np.all(right.real <= hi) and np.all(np.abs(right.imag) <= height)


def test_high_gain_loops_of_ex_3_2_are_certified():
    for ac, bc, tau, stable in ((-48525.0, -24262.0, 0.5, False), (-24262.0, -48525.0, 0.5, False),
                                (-49999.46196638369, -99999.99999999907, 0.499650221765927, True)):
        s = DelaySystem([[2.0, 0.0], [bc, ac]], [([[0.0, 1.0], [0.0, 0.0]], tau)])
        c = certify_delay_loop(s)
        assert c.status.value == "certified", c.message
        assert c.figures["stable"] is stable
        # the sign of det Delta on the real axis: a real root right of 1 exists iff the first loop is unstable
    s = DelaySystem([[2.0, 0.0], [-24262.0, -48525.0]], [([[0.0, 1.0], [0.0, 0.0]], 0.5)])
    x = np.linspace(1.0, 3.0, 2001)
    det = np.array([np.linalg.det(s.char_matrix(v)).real for v in x])
    assert np.sum(np.sign(det[1:]) != np.sign(det[:-1])) == unstable_root_count(s, sigma=1.0).count == 1


def test_no_root_right_of_sigma_gives_an_empty_box():
    # x1' = -5 x1 + 0.1 x1(t - 1), x2' = -7 x2: no root in Re >= -1
    s = DelaySystem([[-5.0, 0.0], [0.0, -7.0]], [([[0.1, 0.0], [0.0, 0.0]], 1.0)])
    assert quad_box(s).box(-1.0) == (-1.0, 0.0, 0.0)
    assert unstable_root_count(s, sigma=-1.0).count == 0
    assert quad_box(DelaySystem([[1.0]], [([[0.5]], 1.0)])) is None
