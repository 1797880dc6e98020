"""first_crossing's shared guardian pencils: both ends of one loop reuse them (bit-for-bit the same
interval), and the interval agrees with a brute-force eigenvalue scan."""

from __future__ import annotations

import numpy as np

from synth.design.uncertain.common import quick_bound
from synth.verify.lemma21 import _guardian_pairs, crossing_candidates, first_crossing


def _loops(k=12, n=3, seed=3):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < k:
        M0 = rng.standard_normal((n, n)) - 2.5 * np.eye(n)
        if np.max(np.linalg.eigvals(M0).real) < 0:
            out.append((M0, rng.standard_normal((n, n))))
    return out


def _key(end):
    r, mu = end
    return r, repr(mu)  # nan == nan as text


def test_shared_pencils_give_the_same_ends_and_are_used():
    loops = _loops()
    for M0, M1 in loops:
        cands = crossing_candidates(M0, M1, method="kronecker")
        pencils = _guardian_pairs(M0, M1)
        for sel, sign in ((cands < 0, -1.0), (cands > 0, 1.0)):
            assert _key(first_crossing(M0, M1, cands[sel], 1e-6, sign, pencils=pencils)) == \
                _key(first_crossing(M0, M1, cands[sel], 1e-6, sign))
    # the pencils are what Newton polishes on: another loop's pencils lose the crossings
    (M0, M1), (N0, N1) = loops[0], loops[1]
    cands = crossing_candidates(M0, M1, method="kronecker")
    sel = cands > 0
    assert _key(first_crossing(M0, M1, cands[sel], 1e-6, 1.0, pencils=_guardian_pairs(N0, N1))) != \
        _key(first_crossing(M0, M1, cands[sel], 1e-6, 1.0))


def test_quick_bound_is_the_scanned_interval():
    from synth import StaticGain, UncertainPlant

    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(6):
        A, B, dB = rng.standard_normal((3, 3)), rng.standard_normal((3, 1)), rng.standard_normal((3, 1))
        plant = UncertainPlant(A=A, B=B, dB=dB)
        K = -np.linalg.lstsq(B, A + 3.0 * np.eye(3), rcond=None)[0][:1]  # some gain; skip if not stabilizing
        b = quick_bound(plant, StaticGain(K))
        if b is None:
            continue
        M0, M1 = A + B @ K, dB @ K
        for end, sign in ((b[0], -1.0), (b[1], 1.0)):
            if not np.isfinite(end):
                continue
            inside, outside = 0.999 * end, 1.001 * end
            assert np.max(np.linalg.eigvals(M0 + inside * M1).real) < 0
            assert np.max(np.linalg.eigvals(M0 + outside * M1).real) > -1e-9
            grid = np.linspace(0.0, inside, 400)
            assert all(np.max(np.linalg.eigvals(M0 + r * M1).real) < 0 for r in grid)
            checked += 1
    assert checked >= 2


def _bialternate_by_definition(M):
    """M (.) M from its definition: X -> M X + X M^T on antisymmetric X = e_p e_q^T - e_q e_p^T, p < q."""
    n = M.shape[0]
    pairs = [(p, q) for p in range(n) for q in range(p + 1, n)]
    L = np.zeros((len(pairs), len(pairs)))
    for c, (i, j) in enumerate(pairs):
        X = np.zeros((n, n))
        X[i, j], X[j, i] = 1.0, -1.0
        Y = M @ X + X @ M.T
        L[:, c] = [Y[p, q] for p, q in pairs]
    return L


def test_bialternate_sum_is_its_definition_at_every_size():
    from synth.verify.lemma21 import bialternate_sum

    rng = np.random.default_rng(11)
    for n in range(0, 7):
        for _ in range(3):  # the second call of a size reuses its index plan
            M = rng.standard_normal((n, n))
            np.testing.assert_allclose(bialternate_sum(M), _bialternate_by_definition(M), rtol=1e-14, atol=1e-14)


def test_kronecker_sum_is_kron_m_i_plus_kron_i_m_bit_for_bit():
    from synth.verify.lemma21 import kronecker_sum

    rng = np.random.default_rng(12)
    for n in range(0, 6):
        M = rng.standard_normal((n, n))
        M[rng.random((n, n)) < 0.3] = -0.0
        want = np.kron(M, np.eye(n)) + np.kron(np.eye(n), M)
        got = kronecker_sum(M)
        assert got.shape == want.shape and np.array_equal(got, want)
        assert np.array_equal(np.signbit(got), np.signbit(want))  # signed zeros too
