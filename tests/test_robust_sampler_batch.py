"""The sampler's batched worst abscissa is exactly the maximum of its per-sample abscissa (same matrices, one
LAPACK call per size): the searches' trajectories, and so the report's numbers, do not depend on the batching."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import synth
from synth.design._robust_sampler import _PENALTY, AffineSampler, _batch_max
from synth.design.robust_region import add_decoupled_states
from synth.problems import load_problem

ROOT = Path(__file__).resolve().parents[1]


def _loop_max(s, p, R, tb, n_r=3, n_t=3):
    S = s.stack(p)
    rs = np.linspace(-R, R, n_r) if R > 0 else [0.0]
    ts = np.linspace(0.0, tb, n_t) if tb > 0 else [0.0]
    return max(s.abscissa(S, float(r), float(t)) for r in rs for t in ts)


@pytest.mark.parametrize("order", [0, 1])
def test_worst_is_the_per_sample_maximum_bit_for_bit(order):
    prob = load_problem(ROOT / "problems" / "robust" / "robust_ex2_1_delay.toml")
    c0 = synth.StaticGain(np.reshape(prob.synthesis["start_gains"], (1, -1)))
    c0 = add_decoupled_states(c0, order) if order else c0
    s = AffineSampler(prob.plant, c0, 6)
    rng = np.random.default_rng(7)
    p0 = np.asarray(c0.parameters, dtype=float)
    for _ in range(60):
        p = p0 + rng.standard_normal(p0.size) * rng.choice([0.01, 0.5, 5.0])
        R, tb = rng.uniform(0.0, 2.0), rng.uniform(0.0, 0.3)
        for n_r, n_t in ((3, 3), (2, 4), (1, 1)):
            assert s.worst(p, R, tb, n_r=n_r, n_t=n_t) == _loop_max(s, p, R, tb, n_r, n_t)
    assert s.worst(p0, 0.0, 0.0) == _loop_max(s, p0, 0.0, 0.0)  # a degenerate box: one sample


def test_batch_max_penalizes_a_non_finite_matrix_alone():
    good = np.diag([-1.0, -2.0])
    assert _batch_max([good, good]) == -1.0
    assert _batch_max([good, np.full((2, 2), np.nan)]) == _PENALTY  # eigvals raises: each alone
    huge = np.full((2, 2), 1e308)  # finite entries, an infinite eigenvalue
    assert not np.all(np.isfinite(np.linalg.eigvals(huge)))
    assert _batch_max([good, huge]) == _PENALTY
    assert _batch_max([]) == -np.inf
