"""Batched p + r q evaluation and the basin-hopping fixed-order search (issue 18).

Oracles: the eigenvalues of ``p + r q`` (``numpy.roots``) on a grid of r,
which share nothing with the crossing code; the scalar realization that the
certificate uses (:func:`realize`); the Pick-matrix supremum over all LTI
controllers; Lemma 2.1 on the realized controller.
"""

import numpy as np
import pytest

from synth import UncertainPlant
from synth.design.uncertain.common import symmetric, verified_bound
from synth.design.uncertain.fixed_order import design_fixed_order
from synth.design.uncertain.pq_batch import batch_bound, batch_entry, batch_pq, batch_theta
from synth.design.uncertain.pq_hop import Merit, _simplices, basin_hop, lockstep_nelder_mead, random_starts
from synth.design.uncertain.pq_space import hurwitz_poly, pq_maps, realize

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX23 = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                      dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])


def _grid_bound(p, q, r_hi=5.0, n=4001):
    """Smallest grid |r| at which p + r q has a root with Re >= 0 (eigenvalues on a grid; inf if none)."""
    for r in np.linspace(0.0, r_hi, n)[1:]:
        for sgn in (1.0, -1.0):
            if np.max(np.roots(np.asarray(p) + sgn * r * np.asarray(q)).real) >= 0:
                return r
    return np.inf


@pytest.mark.parametrize("order", [1, 2])
def test_batch_bound_matches_an_eigenvalue_scan(order):
    m = pq_maps(EX21, order)
    X = random_starts(m, np.random.default_rng(3), 6, scale=2.0, p_max=100.0)
    X[:, m.degree:] *= 1e-3            # small couplings: bounds of order one
    P, Q = batch_pq(m, batch_theta(m, X))
    R = batch_bound(P, Q)
    step = 5.0 / 4000
    for k in range(len(X)):
        g = _grid_bound(P[k], Q[k])
        if np.isfinite(g) and g < 4.9:
            # the first unstable grid point lies within one grid step above the exact bound
            assert R[k] <= g + 1e-9 and R[k] > g - step - 1e-9, (k, R[k], g)
        else:
            assert R[k] >= 4.9


def test_batch_bound_of_closed_forms():
    # (s + 1)^2 + r s: Hurwitz iff r > -2; (s + 1)^3 + r: iff -1 < r < 8; s^2 + s + 1 + r (s + 1): iff r > -1
    np.testing.assert_allclose(batch_bound([[1, 2, 1]], [[0, 1, 0]]), [2.0], rtol=1e-12)
    np.testing.assert_allclose(batch_bound([[1, 3, 3, 1], [1, 3, 3, 1]], [[0, 0, 0, 1], [0, 0, 0, -1]]),
                               [1.0, 1.0], rtol=1e-12)
    # s^2 + 0.1 s + 4 + r s = s^2 + (0.1 + r) s + 4 loses stability at r = -0.1 (a crossing at w = 2)
    np.testing.assert_allclose(batch_bound([[1, 0.1, 4]], [[0, 1, 0]]), [0.1], rtol=1e-12)


def test_batch_bound_is_an_exact_bound_by_eigenvalues():
    """Random Hurwitz p and random q: p + r q is Hurwitz on a grid of (-R, R), and at r = R or -R a root lies on
    the imaginary axis (numpy.roots; nothing of the crossing code)."""
    rng = np.random.default_rng(7)
    checked = 0
    for deg in (2, 3, 4, 5):
        P = np.array([np.real(np.poly(_stable_roots(rng, deg))) for _ in range(10)])
        Q = np.c_[np.zeros(10), rng.standard_normal((10, deg))]
        for p, q, R in zip(P, Q, batch_bound(P, Q)):
            if R >= 1e5:
                continue
            for r in np.linspace(-R, R, 201)[1:-1]:
                assert np.max(np.roots(p + r * q).real) < 0
            axis = min(np.min(np.abs(np.roots(p + R * q).real)), np.min(np.abs(np.roots(p - R * q).real)))
            assert axis <= 1e-6 * (1 + R), (p, q, R)
            checked += 1
    assert checked >= 30


def _stable_roots(rng, deg):
    pairs = rng.integers(0, deg // 2 + 1)
    z = [-10 ** rng.uniform(-1.5, 1) + 1j * 10 ** rng.uniform(-1, 1) for _ in range(pairs)]
    roots = z + [np.conj(w) for w in z] + list(-10 ** rng.uniform(-1, 1, deg - 2 * pairs))
    return np.array(roots)


def test_batch_entry_of_a_lightly_damped_controller_uses_the_modal_form():
    # a = s^2 + 2 s + 1e4 (poles -1 +- 100j): the canonical form has the entry 1e4, the balanced modal form ~100
    th = np.array([[2.0, 1e4, 0.5, 0.2, 3e4, -2e4, 1e6, 2e6]])     # modal entries ~173 (the B C product)
    E = batch_entry(2, 2, th)[0]
    np.testing.assert_allclose(E, np.max(np.abs(realize(EX21, 2, th[0]).parameters)), rtol=1e-9)
    assert E < 1e3


def test_batch_theta_and_entry_match_the_scalar_realization():
    for plant, order in ((EX21, 1), (EX21, 2), (EX23, 2), (EX23, 3)):
        m = pq_maps(plant, order)
        X = random_starts(m, np.random.default_rng(order), 8, scale=2.0, p_max=1000.0)
        Th = batch_theta(m, X)
        np.testing.assert_allclose(Th, [m.theta(x) for x in X], rtol=1e-12, atol=1e-9)
        E = batch_entry(order, plant.n, Th)
        # the entry the certificate sees: the largest entry of the realized controller
        got = [np.max(np.abs(realize(plant, order, th).parameters)) for th in Th]
        np.testing.assert_allclose(E, got, rtol=1e-9)


def test_random_starts_are_nominally_stable():
    m = pq_maps(EX23, 3)
    for x in random_starts(m, np.random.default_rng(0), 20, scale=2.0, p_max=1000.0):
        assert np.max(np.roots(hurwitz_poly(x[:m.degree])).real) < 0


def test_lockstep_nelder_mead_finds_the_minimum_of_each_row():
    rng = np.random.default_rng(1)
    centres = rng.standard_normal((5, 3))
    seen = []

    def fun(X):
        seen.append(len(X))
        # row k of a simplex is identified by its point: use the nearest centre's quadratic (well separated)
        d = np.linalg.norm(X[:, None, :] - centres[None], axis=2)
        return np.min(d, axis=1) ** 2

    S, F = lockstep_nelder_mead(fun, _simplices(centres + 0.05, np.full((5, 3), 0.02), rng), 300)
    np.testing.assert_allclose(S[:, 0], centres, atol=1e-5)
    assert max(seen) >= 5 * 4            # the four trial points of every simplex in one call


def test_merit_keeps_only_points_within_p_max():
    m = pq_maps(EX21, 2)
    X = random_starts(m, np.random.default_rng(2), 32, scale=2.0, p_max=1000.0)
    f = Merit(m, p_max=50.0, r_cap=100.0)
    f(X)
    if f.best_theta is not None:
        assert batch_entry(2, 2, f.best_theta[None])[0] <= 50.0


def test_basin_hop_is_deterministic_and_certified_below_the_supremum():
    m = pq_maps(EX23, 1)
    X = random_starts(m, np.random.default_rng([0, 1]), 8, scale=2.0, p_max=1000.0)
    a = basin_hop(m, X, p_max=1000.0, seed=5, hops=1, population=8, iterations=80, polish=1)
    b = basin_hop(m, X, p_max=1000.0, seed=5, hops=1, population=8, iterations=80, polish=1)
    assert a.value == b.value and np.array_equal(a.theta, b.theta)
    ctrl = realize(EX23, 1, a.theta)
    assert np.max(np.abs(ctrl.parameters)) <= 1000.0
    R = symmetric(verified_bound(EX23, ctrl))      # Lemma 2.1 on the realized controller
    np.testing.assert_allclose(R, a.value, rtol=1e-6)
    assert 1.0 < R < 1.82843 * (1 + 1e-9)          # above static (1), below the Pick supremum (ex2_3.md)


def test_design_fixed_order_with_hops_certifies_its_best_start():
    res = design_fixed_order(EX21, 1, p_max=100.0, starts=8, maxfev=200, max_restarts=3, hops=1, population=8,
                             iterations=60)
    hop = [s for s in res.starts if s.origin == "basin-hopping"]
    assert res.success and len(hop) == 1
    # the reported bound is Lemma 2.1's on the realized controller, and agrees with the search's value
    np.testing.assert_allclose(res.symmetric_bound, symmetric(verified_bound(EX21, res.controller)), rtol=1e-12)
    np.testing.assert_allclose(res.symmetric_bound, max(s.value for s in res.starts), rtol=1e-6)
    assert np.max(np.abs(res.controller.parameters)) <= 100.0


def test_design_fixed_order_rejects_bad_hop_options():
    from synth.errors import InvalidValueError

    with pytest.raises(InvalidValueError, match="hops"):
        design_fixed_order(EX21, 1, hops=-1)
    with pytest.raises(InvalidValueError, match="population"):
        design_fixed_order(EX21, 1, hops=1, population=0)


def test_pq_order_hops_only_from_pq_hops_from():
    from synth.controllers import DynamicController
    from synth.design.uncertain.pq_stage import pq_order

    c1 = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])
    o = dict(p_max=1000.0, pq_starts=0, pq_keep=1, pq_maxfev=60, pq_restarts=2, seed=0, r_cap=100.0, sim_delta=0.02,
             pq_hops=1, pq_population=4, pq_iterations=10)
    origins = {}
    for start in (2, 3):
        rec, art, _, ctrl = pq_order(EX21, 2, {**o, "pq_hops_from": start}, c1)
        origins[start] = {s["origin"] for s in art["starts"]}
        assert rec.verified and rec.values["symmetric_bound"] >= 1.17093 * (1 - 1e-6)   # never below (2.25)
    assert "basin-hopping" in origins[2] and "basin-hopping" not in origins[3]
