"""Chapter-3 runner on a matrix plant (issue 10): n = 3 states, m = 2 inputs.

Oracle independent of synth's closed-loop builder: the characteristic matrix
``lam I - A - B K exp(-lam (tau_a + tau_s))`` is written out here with NumPy;
each listed rightmost root must make it singular, and the record's abscissa
must be the real part of the rightmost one.
"""

from __future__ import annotations

import numpy as np
import pytest

from synth.design.delay.runner import run
from synth.problems import problem_from_dict

A = [[0.5, 1.0, 0.0], [0.0, -1.0, 1.0], [0.2, 0.0, 0.3]]
B = [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]


def _problem(**synthesis):
    return problem_from_dict({"name": "mimo", "kind": "delay", "plant": {"A": A, "B": B},
                              "delays": {"tau_a": 0.1, "tau_s": 0.05, "tau_c": 0.05},
                              "synthesis": {"simulate": False, **synthesis}})


def _smallest_singular_value(K, lam, tau):
    M = lam * np.eye(3) - np.asarray(A) - np.asarray(B) @ K * np.exp(-lam * tau)
    return np.linalg.svd(M, compute_uv=False)[-1] / np.linalg.norm(M, 2)


def test_static_mimo_plant_min_abscissa_and_max_delay():
    r = run(_problem(family="static", ray=[1.0, 1.0, 0.0], t_start=0.1, t_upper=1.0, tol=1e-2))
    roles = {d.info["role"]: d for d in r.designs}
    assert set(roles) == {"min-abscissa", "max-known-delay"}
    assert all(d.verified and d.certificate.figures["stable"] for d in r.designs)
    for d, roots in zip(r.designs, r.artifacts["design_roots"]):
        K = np.asarray(d.controller["k"])
        assert K.shape == (2, 3)  # a matrix gain, not the scalar thesis structure
        tau = d.controller["tau_a"] + d.controller["tau_s"]
        lam = complex(*roots[0])
        assert _smallest_singular_value(K, lam, tau) < 1e-8
        assert abs(lam.real - d.values["spectral_abscissa"]) < 1e-6
    # open loop A is unstable (eigenvalue > 0), the design is stable at the file's delays
    assert max(np.linalg.eigvals(A).real) > 0 > roles["min-abscissa"].values["spectral_abscissa"]
    assert roles["max-known-delay"].values["tau_max"] > 0.1 + 0.05


def test_mimo_start_gains_length_is_checked():
    with pytest.raises(ValueError, match=r"synthesis\.start_gains' must have 6 entries"):
        run(_problem(family="static", start_gains=[-1.0, -1.0]))


@pytest.mark.slow
def test_dynamic_biproper_order2_mimo():
    r = run(_problem(family="dynamic", order=2, biproper=True, max_delay=False))
    (d,) = r.designs
    assert d.verified and d.certificate.figures["stable"] and d.controller["order"] == 2
    assert np.asarray(d.controller["Dc"]).shape == (2, 3)
