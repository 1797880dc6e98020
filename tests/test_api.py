"""Programmatic API: synth.solve and plants from arrays or python-control StateSpace."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import lambertw

import synth
from synth.api import delayed_plant, result_failed, solve, uncertain_plant, uncertified_designs, uncertified_points
from synth.design.base import ExampleResult
from synth.errors import InvalidValueError, ProblemFileError

control = pytest.importorskip("control")

A = [[1.0, -1.0], [1.0, 2.0]]
B = [[-1.0], [-2.0]]


def test_lazy_exports():
    assert synth.solve is solve
    assert synth.load_problem is synth.problems.load_problem
    assert synth.Problem is synth.problems.Problem


def test_solve_path_and_problem(fake_runner, write_problem):
    path = write_problem("ex_api")
    r1 = solve(path)
    r2 = solve(synth.load_problem(path))
    r3 = solve(str(path))
    assert isinstance(r1, ExampleResult) and r1.name == "ex_api"
    assert r1.designs[0].values["r_max"] == r2.designs[0].values["r_max"] == r3.designs[0].values["r_max"]
    assert not result_failed(r1)


def test_solve_method_override(fake_runner, write_problem):
    path = write_problem("ex_api")
    r = solve(path, method="fail")
    assert r.designs[0].info["method"] == "fail" and result_failed(r)
    with pytest.raises(ProblemFileError, match=r"synthesis\.method' must be one of"):
        solve(path, method="nelder-mead")


def test_solve_method_not_declared(fake_runner_no_method, write_problem):
    path = write_problem("ex_api", text="name = 'ex_api'\nkind = 'delay'\n[plant]\na = 2.0\nb = 1.0\n")
    with pytest.raises(ProblemFileError, match=r"option 'method' is not declared for kind 'delay'"):
        solve(path, method="casadi")


def test_solve_executor_does_not_change_result(fake_runner, write_problem):
    from synth.executors import ProcessExecutor

    path = write_problem("ex_api")
    serial = solve(path)
    with ProcessExecutor(2) as ex:
        parallel = solve(path, executor=ex)
    assert serial.artifacts["starts"] == parallel.artifacts["starts"]
    from synth.report.results import record_json

    assert record_json(serial.designs[0]) == record_json(parallel.designs[0])


def test_solve_rejects_other_types():
    with pytest.raises(InvalidValueError, match=r"problem must be a synth\.Problem or the path"):
        solve(3.5)


def test_result_failed_rules():
    from synth.records import DesignRecord
    from synth.verify.certificate import Certificate, Status

    cert = lambda st: Certificate("delay-loop", st, -1.0 if st is not Status.FAILED else None, "m")  # noqa: E731
    ok = DesignRecord("static", "synth", certificate=cert(Status.CERTIFIED))
    assert not result_failed(ExampleResult("x", designs=[ok]))
    assert result_failed(ExampleResult("x", designs=[]))
    assert result_failed(ExampleResult("x", designs=[DesignRecord("static", "synth")]))  # no certificate
    for st in (Status.INACCURATE, Status.FAILED):   # an objective (role) without a certified design
        bad = DesignRecord("static", "synth", certificate=cert(st), info={"role": "max-known-delay"})
        assert result_failed(ExampleResult("x", designs=[ok, bad]))
        # beside a certified design of the same role it is a finding (the gain-bound fallback), not a failure
        good = DesignRecord("static", "synth", certificate=cert(Status.CERTIFIED), info={"role": "max-known-delay"})
        assert not result_failed(ExampleResult("x", designs=[ok, bad, good]))
        assert uncertified_designs(ExampleResult("x", designs=[ok, bad, good])) == 1
    swept = ExampleResult("x", designs=[ok], sweeps={"s": [DesignRecord("static", "synth", certificate=cert(Status.FAILED)),
                                                          ok]})
    assert not result_failed(swept) and uncertified_points(swept) == {"s": 1}
    # a thesis design failing verification is a finding, not a failure of synth
    assert not result_failed(ExampleResult("x", designs=[ok, DesignRecord("static", "thesis")]))


def test_uncertain_plant_from_statespace_matches_arrays():
    sys_ = control.ss(A, B, np.eye(2), np.zeros((2, 1)))
    p1 = uncertain_plant(sys_, dB=[[1.0], [0.0]])
    p2 = uncertain_plant(np.array(A), np.array(B), dB=[[1.0], [0.0]])
    assert_allclose(p1.A, p2.A, rtol=0, atol=0)
    assert_allclose(p1.B, p2.B, rtol=0, atol=0)
    K = synth.StaticGain([[-4 / 7, 23 / 7]])
    b1 = synth.tolerable_bound(*synth.uncertain_closed_loop(p1, K))
    b2 = synth.tolerable_bound(*synth.uncertain_closed_loop(p2, K))
    assert b1 == b2
    # independent oracle: brute-force eigenvalue scan of M0 + r M1 over r in [0, 1]
    M0, M1 = synth.uncertain_closed_loop(p1, K)
    rs = np.linspace(0.0, 1.0, 20001)
    unstable = [r for r in rs if np.linalg.eigvals(M0 + r * M1).real.max() >= 0]
    assert_allclose(unstable[0], b1[1], atol=1e-4, rtol=0)


def test_delayed_plant_from_statespace_and_lambert_w():
    p = delayed_plant(control.ss([[2.0]], [[1.0]], [[1.0]], [[0.0]]), tau_a=0.1, tau_s=0.15)
    q = delayed_plant(2.0, 1.0, tau_a=0.1, tau_s=0.15)
    r = delayed_plant([[2.0]], [[1.0]], tau_a=0.1, tau_s=0.15)
    assert_allclose(p.A, q.A, rtol=0, atol=0)
    assert_allclose(r.B, q.B, rtol=0, atol=0)
    assert (p.tau_a, p.tau_s) == (0.1, 0.15)
    k, tau = -3.0, 0.25
    loop = synth.delay_closed_loop(p, synth.StaticGain([[k]]))
    lam = 2.0 + lambertw(k * tau * np.exp(-2.0 * tau)) / tau
    assert_allclose(synth.spectral_abscissa(loop), lam.real, rtol=0, atol=1e-8)


def test_plant_helpers_reject_bad_input():
    sys_ = control.ss(A, B, np.eye(2), np.zeros((2, 1)))
    with pytest.raises(InvalidValueError, match=r"B must be omitted when the plant is given as a StateSpace"):
        uncertain_plant(sys_, B, dB=[[1.0], [0.0]])
    with pytest.raises(InvalidValueError, match=r"B is required when the plant is given as a matrix A"):
        uncertain_plant(A, dB=[[1.0], [0.0]])
    with pytest.raises(InvalidValueError, match=r"continuous-time"):
        delayed_plant(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    with pytest.raises(InvalidValueError, match=r"delay tau_a must be finite and non-negative"):
        delayed_plant(2.0, 1.0, tau_a=-1.0)
    with pytest.raises(synth.DimensionError, match=r"matrix B has the wrong number of rows"):
        delayed_plant(A, [[1.0]])


def test_max_known_delay_documents_itself_under_its_public_name():
    """help(synth.max_known_delay) used to show a docstring and example calling max_tolerable_delay (issue 21)."""
    import synth

    f = synth.max_known_delay
    assert f.__name__ == "max_known_delay"
    assert "max_tolerable_delay" not in f.__doc__ and ">>> r = max_known_delay(" in f.__doc__
