"""Root-free stability certificate: argument-principle count of roots in Re >= 0."""

import numpy as np
import pytest
from scipy.special import lambertw

from synth import DelaySystem, unstable_root_count
from synth.errors import InvalidValueError


@pytest.mark.parametrize("tau", [0.1, 0.3, 0.45, 0.52, 0.8, 1.5])
def test_count_matches_lambert_w(tau):
    a, b = 2.0, -2.1
    s = DelaySystem([[a]], [([[b]], tau)])
    # roots a + W_k(b tau e^{-a tau}) / tau over enough branches
    roots = np.array([a + lambertw(b * tau * np.exp(-a * tau), k) / tau for k in range(-30, 31)])
    expected = int(np.sum(roots.real > 0))
    assert unstable_root_count(s).count == expected


def test_shifted_region_counts_roots_right_of_sigma():
    s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])  # rightmost pair -0.318 +- 1.337j
    assert unstable_root_count(s, sigma=-0.5).count == 2
    assert unstable_root_count(s).count == 0


def test_rejects_non_finite_sigma():
    with pytest.raises(InvalidValueError, match="sigma must be finite"):
        unstable_root_count(DelaySystem([[0.0]]), sigma=np.inf)
