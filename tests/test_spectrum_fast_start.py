"""The lean pass of synth.spectrum.fast on the one-delay systems of the bench (issue 21 speed outliers).

Oracle: tdscontrol's roots (its own spectral discretization and Newton, C++), where installed.
"""

from __future__ import annotations

import numpy as np
import pytest

from synth.bench.spectrum_one_delay import one_delay_system
from synth.spectrum import fast, spectral_abscissa
from synth.spectrum.degree import root_bounds
from synth.spectrum.newton import spectral_norm_bounds


def _tds_abscissa(s, alpha):
    tdscontrol = pytest.importorskip("tdscontrol")
    sigma = alpha - 0.1 * (1.0 + abs(alpha))
    T = tdscontrol.tds([np.asfortranarray(s.A0), np.asfortranarray(s.matrices[0])], [0.0, s.delays[0]])
    z = np.asarray(tdscontrol.roots(T, sigma))
    return float(np.max(z.real))


def _lean(s):
    nb = spectral_norm_bounds(s)
    return fast.lean_abscissa(s, root_bounds(s, nb, quad=False), nb, 160)


@pytest.mark.parametrize("n,seed,family", [(1, 3, 1), (2, 3, 0), (2, 0, 1), (3, 1, 1), (4, 1, 2), (4, 3, 0),
                                           (5, 0, 2), (7, 1, 2)])
def test_abscissa_agrees_with_tdscontrol(n, seed, family):
    s = one_delay_system(n, seed, family)
    alpha = spectral_abscissa(s)
    assert abs(alpha - _tds_abscissa(s, alpha)) <= 1e-8 * (1.0 + abs(alpha))


def test_the_first_look_starts_at_the_degree_every_region_asks(monkeypatch):
    # n = 7, tau = 2.95, unstable: rho(sig) >= hypot(mu, nu) = 9.8 for every sig asks N = 10; a first look at
    # N = 8 (63 x 63) could never be accepted: one dense eig (77 x 77), not two
    s = one_delay_system(7, 1, 2)
    sizes = []
    real = fast._dgeev
    monkeypatch.setattr(fast, "_dgeev", lambda M, *a: (sizes.append(M.shape[0]), real(M, *a))[1])
    alpha = _lean(s)
    assert sizes == [77] and alpha is not None
    assert abs(alpha - _tds_abscissa(s, alpha)) <= 1e-8 * (1.0 + abs(alpha))


def test_an_estimate_close_left_of_the_region_is_divided_out(monkeypatch):
    # n = 4, tau = 0.075: an estimate 0.24 (1 + |sig|) / 1.65 left of the edge made the sampled rule fail
    # (rate ~ 1 / 0.24) and the count fall back to count_zeros; divided out, the sampled pass resolves it
    s = one_delay_system(4, 1, 2)
    calls = []
    real = fast.count_zeros
    monkeypatch.setattr(fast, "count_zeros", lambda *a, **k: (calls.append(1), real(*a, **k))[1])
    alpha = _lean(s)
    assert alpha is not None and not calls
    assert abs(alpha - _tds_abscissa(s, alpha)) <= 1e-8 * (1.0 + abs(alpha))
