"""The two exclusion bounds of the robust-region branch and bound hold on sampled points of each cell.

The oracle is direct evaluation of ``Delta(p)`` at random points ``p`` of random cells:
``sigma_min(Delta(p)) >= sigma_min(Delta(c)) - sum L_i h_i`` (Lipschitz test) and
``||X^{-1}(Delta(p) - X)|| <= rel`` (second-order test).  A weakened constant or a dropped
remainder term makes some sampled point violate its bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from synth.verify._region_bnb import _jacobians, cell_bounds
from synth.verify.robust_family import AffineDelayFamily


def _family(rng, n, k):
    terms = [(rng.normal(size=(n, n)), 0.5 * rng.normal(size=(n, n)), float(rng.uniform(0.2, 1.5))) for _ in range(k)]
    return AffineDelayFamily(rng.normal(size=(n, n)), 0.5 * rng.normal(size=(n, n)), terms)


@pytest.mark.parametrize("n,k,sigma", [(1, 1, 0.0), (2, 2, 0.0), (3, 3, 0.4), (2, 1, 1.0)])
def test_bounds_hold_at_sampled_points(n, k, sigma):
    rng = np.random.default_rng(100 * n + k)
    fam = _family(rng, n, k)
    nb = fam.norms(-1.0, 1.0, sigma, 3.0)
    M = 300
    c = np.stack([rng.uniform(0, 10, M), rng.uniform(-0.8, 0.8, M), rng.uniform(0.3, 2.7, M)], axis=1)
    h = np.stack([rng.uniform(0, 1.5, M), rng.uniform(0, 0.2, M), rng.uniform(0, 0.3, M)], axis=1)
    b = cell_bounds(fam, nb, c, h, sigma, every=True)
    X = _jacobians(fam, -sigma + 1j * c[:, 0], c[:, 1], c[:, 2])[0]
    Xi = np.linalg.inv(X)
    worst_l, worst_q = -np.inf, -np.inf
    for _ in range(12):
        u = rng.uniform(-1, 1, size=(M, 3))
        corner = rng.random(M) < 0.5
        u[corner] = np.where(u[corner] >= 0, 1.0, -1.0)  # corners too
        p = c + u * h
        D = _jacobians(fam, -sigma + 1j * p[:, 0], p[:, 1], p[:, 2])[0]
        smp = np.linalg.svd(D, compute_uv=False)[:, -1]
        worst_l = max(worst_l, float(np.max((b["sm"] - b["terms"].sum(axis=1)) - smp)))
        E = np.linalg.norm(Xi @ (D - X), 2, axis=(1, 2))
        ok = np.isfinite(b["rel"])
        worst_q = max(worst_q, float(np.max(E[ok] - b["rel"][ok])))
    assert worst_l <= 1e-9, worst_l
    assert worst_q <= 1e-9, worst_q


@pytest.mark.parametrize("sigma", [0.0, 3.0])
def test_bounds_tight_cells_scalar(sigma):
    """Scalar loops, cells at low frequency with wide w and t sides: the triangle inequalities are
    nearly tight there, so the remainder terms (w-t cross term, |s|^2 in d2/dt2) are needed."""
    fam = AffineDelayFamily([[-1.0]], [[0.0]], [([[0.5]], [[0.0]], 1.0)])
    nb = fam.norms(0.0, 0.0, sigma, 4.0)
    hs = np.array([0.05, 0.3, 1.0])
    H = np.array([(hw, 0.0, ht) for hw in hs for ht in hs])
    cells = []
    for w in (0.0, 0.3):
        for hw, _, ht in H:
            cells.append(((w, 0.0, ht), (hw, 0.0, ht)))
    c = np.array([x[0] for x in cells])
    h = np.array([x[1] for x in cells])
    b = cell_bounds(fam, nb, c, h, sigma, every=True)
    X = _jacobians(fam, -sigma + 1j * c[:, 0], c[:, 1], c[:, 2])[0][:, 0, 0]
    worst = -np.inf
    for uw in np.linspace(-1, 1, 9):
        for ut in np.linspace(-1, 1, 9):
            p = c + np.array([uw, 0.0, ut]) * h
            D = _jacobians(fam, -sigma + 1j * p[:, 0], p[:, 1], p[:, 2])[0][:, 0, 0]
            worst = max(worst, float(np.max(np.abs((D - X) / X) - b["rel"])))
    assert worst <= 1e-9, worst
