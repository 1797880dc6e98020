"""Lemma 2.1 on ill-conditioned synthesized loops: both forms agree with a brute-force scan.

These controllers are synth's own chapter-2 designs (orders 1 and 2, entries
up to 1e3).  Before the crossing refinement, the Kronecker form put the
first real crossing of the order-1 loop 1.5e-5 early -- where the loop is
still Hurwitz -- and the end was then taken from the next candidate (1.844
instead of 1.7908); the bialternate form reported an infinite end for the
order-2 loops.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import DynamicController, UncertainPlant, tolerable_bound, uncertain_closed_loop

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX22 = UncertainPlant(A=[[1, -1], [1, 3]], B=[[1], [2]], dB=[[1], [0]])

CASES = [
    (EX21, DynamicController(Ac=[[-293.7024680393177]], Bc=[[-243.51296658176753, 315.0966848354061]],
                             Cc=[[-929.9163450678827]], Dc=[[-779.4829161210333, 999.9999793437921]])),
    (EX21, DynamicController(
        Ac=[[-216.25735085906967, 249.66790679570366], [113.83710971327352, -136.91604172460012]],
        Bc=[[1.499432661559289, 172.01640936584565], [-1.49940489308605, -162.69289832630056]],
        Cc=[[178.811060783901, -184.1788436176299]], Dc=[[-250.7713334840694, 183.43387451537575]])),
    (EX22, DynamicController(
        Ac=[[-199.85846546257366, 339.862779776709], [98.47083137338984, -207.539886667329]],
        Bc=[[-41.92274145914632, 329.0034610862452], [60.22171285822509, -242.45027108921158]],
        Cc=[[-234.50481022496447, 87.37602765268002]], Dc=[[339.87467651398106, -245.78576553544494]])),
]


def _abscissa(M):
    return float(np.max(np.linalg.eigvals(M).real))


def _first_loss(M0, M1, sign, r_hi=5.0, n=20001):
    """Brute force: first grid point (away from 0) where the loop is not Hurwitz, then bisection."""
    grid = sign * np.linspace(0.0, r_hi, n)
    for a, b in zip(grid[:-1], grid[1:]):
        if _abscissa(M0 + b * M1) >= 0:
            for _ in range(100):
                m = 0.5 * (a + b)
                a, b = (m, b) if _abscissa(M0 + m * M1) < 0 else (a, m)
            return b
    return sign * np.inf


@pytest.mark.parametrize("plant, controller", CASES)
def test_both_forms_match_brute_force(plant, controller):
    M0, M1 = uncertain_closed_loop(plant, controller)
    expected = (_first_loss(M0, M1, -1.0), _first_loss(M0, M1, +1.0))
    assert all(np.isfinite(expected))
    for method in ("kronecker", "bialternate"):
        assert_allclose(tolerable_bound(M0, M1, method=method), expected, rtol=1e-7, atol=0)
