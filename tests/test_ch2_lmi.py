"""Chapter 2: quadratic-stability LMI baseline (CVXPY), certificates re-checked independently."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import StaticGain, UncertainPlant, uncertain_closed_loop
from synth.design.uncertain import lmi
from synth.design.uncertain.lmi import lmi_feasible, quadratic_bound
from synth.errors import InvalidValueError
from synth.verify import tolerable_bound

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
EX23 = UncertainPlant(A=[[1, -1, -1], [1, 2, -2], [0, 0, 0]], B=[[0], [0], [1]],
                      dA=[[0, 0, 1], [0, 0, 0], [0, 0, 0]])


def _recheck(plant, R, K, Q):
    """Eigenvalue re-check of the LMI certificate, from scratch."""
    assert np.min(np.linalg.eigvalsh(Q)) > 0
    for r in (-R, R):
        Ar, Br = plant.at(r)
        Acl = Ar + Br @ K
        L = Acl @ Q + Q @ Acl.T
        assert np.max(np.linalg.eigvalsh(0.5 * (L + L.T))) < 0
        # the same certificate must hold at interior points (affine in r)
    for r in np.linspace(-R, R, 7):
        Ar, Br = plant.at(r)
        Acl = Ar + Br @ K
        assert np.max(np.linalg.eigvalsh(Acl @ Q + Q @ Acl.T)) < 0


@pytest.mark.parametrize("plant", [EX21, EX23])
def test_quadratic_bound_certificate_and_lemma21(plant):
    res = quadratic_bound(plant, rtol=1e-3)
    assert res.success and res.R > 0.95
    assert res.R <= 1.0 + 1e-6        # quadratic stabilizability implies a robust static gain: <= static limit
    _recheck(plant, res.R, res.K, res.check.Q)
    r_min, r_max = tolerable_bound(*uncertain_closed_loop(plant, StaticGain(res.K)))
    assert -r_min >= res.R and r_max >= res.R
    assert res.R_upper >= res.R


def test_lmi_infeasible_beyond_static_limit():
    assert not lmi_feasible(EX21, 1.05).certified
    assert lmi_feasible(EX21, 0.9).certified


def test_scalar_analytic_limit_both_solvers():
    p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])   # b = 1 + r vanishes at r = -1
    for solver in ("CLARABEL", "SCS"):
        res = quadratic_bound(p, solver=solver, rtol=1e-3)
        assert res.success
        assert_allclose(res.R, 1.0, atol=3e-3)


def test_solver_failure_is_a_failed_result(monkeypatch):
    import cvxpy as cp

    def boom(self, *a, **k):
        raise cp.SolverError("forced failure")

    monkeypatch.setattr(cp.Problem, "solve", boom)
    res = quadratic_bound(EX21)
    assert not res.success and res.K is None and "no half-width certified" in res.message
    assert res.status.value == "failed" and any("forced failure" in w for w in res.warnings)


def test_inaccurate_solves_are_captured_not_printed():
    """SCS says 'optimal_inaccurate' near the limit of Example 2.3: the warning is kept, the bound is INACCURATE."""
    import warnings

    with warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        res = quadratic_bound(EX23, solver="SCS")
    assert not [str(w.message) for w in escaped]
    assert res.status.value == "inaccurate" and "not proven" in res.message
    assert any("may be inaccurate" in w for w in res.warnings)
    _recheck(EX23, res.R, res.K, res.check.Q)          # the feasible side is still proven
    clean = quadratic_bound(EX23, solver="CLARABEL")
    assert clean.status.value == "certified" and not clean.warnings


def test_lmi_bad_input():
    with pytest.raises(InvalidValueError, match="solver must be one of"):
        lmi_feasible(EX21, 0.5, solver="MOSEK")
    with pytest.raises(InvalidValueError, match="R must be non-negative"):
        lmi_feasible(EX21, -1.0)
    with pytest.raises(InvalidValueError, match="rtol must be positive"):
        quadratic_bound(EX21, rtol=0.0)
    assert lmi.SOLVERS == ("CLARABEL", "SCS")
