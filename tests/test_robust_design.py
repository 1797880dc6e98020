"""maximize_robust_region / robust_tradeoff: certified, and checked against the closed form."""

from __future__ import annotations

import numpy as np
import pytest

import synth
from synth.design.robust_region import maximize_robust_region, robust_tradeoff
from synth.errors import InvalidValueError


def closed_form_R(k, tau_bar, a=1.0):
    """Largest R with x' = a x + k (1 + r) x(t - tau) stable on [-R, R] x [0, tau_bar] (no decay)."""
    g = lambda R: -k * (1 + R)  # noqa: E731
    R_lo = 1 - a / -k            # g(-R) > a
    Rs = np.linspace(0, 3, 30001)
    ok = [R for R in Rs if R < R_lo and np.arccos(a / g(R)) / np.sqrt(g(R) ** 2 - a * a) > tau_bar]
    return max(ok) if ok else 0.0


@pytest.mark.slow
def test_scalar_design_is_certified_and_below_the_best_closed_form():
    p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    d = maximize_robust_region(p, synth.StaticGain([[-2.0]]), tau_bar=0.2, decay=0.05, tol=0.05, size_max=1.0)
    assert d.certified and d.certificate.kind == "robust-region"
    k = float(d.controller.K[0, 0])
    # the certified R is feasible for the closed form of the returned gain (no decay is looser) ...
    assert d.R <= closed_form_R(k, 0.2) + 1e-9
    # ... and no static gain does better than the best closed-form R (scan of k)
    best = max(closed_form_R(kk, 0.2) for kk in np.linspace(-8, -1.1, 70))
    assert d.R <= best + 1e-9
    assert d.R >= 0.6 * best  # the search gets most of the way
    # re-certify independently at the reported box
    c = synth.certify_robust_region(p, d.controller, d.R, d.tau_bar, decay=0.05)
    assert c.certified


@pytest.mark.slow
def test_tradeoff_curve_decreases_and_inputs_checked():
    p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    curve = robust_tradeoff(p, synth.StaticGain([[-2.0]]), [0.1, 0.4], tol=0.1, size_max=1.0)
    assert all(d.certified for d in curve)
    assert curve[0].R >= curve[1].R
    with pytest.raises(InvalidValueError, match="exactly one"):
        maximize_robust_region(p, synth.StaticGain([[-2.0]]))
    d = maximize_robust_region(p, synth.StaticGain([[-2.0]]), R=0.3, tol=0.1, size_max=1.0)
    assert d.certified and d.R == 0.3 and d.tau_bar > 0
