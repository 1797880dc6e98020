"""The Nelder-Mead port (synth.design.delay.methods.simplex) against SciPy's: same calls, same iterates.

Oracle: ``scipy.optimize.minimize(method="Nelder-Mead")`` itself, run on the same objectives; every
point at which the objective is called, every callback point and the result must agree to the bit.
"""

import numpy as np
import pytest
from scipy.optimize import minimize

from synth import ArtificialDelayController, DelayedFeedbackPlant, StaticGain
from synth.design.delay.methods.base import Parameterization
from synth.design.delay.methods.nelder_mead import _Objective
from synth.design.delay.methods.simplex import nelder_mead


def _traced(f):
    calls = []

    def g(x):
        calls.append(np.array(x, dtype=float).tobytes())
        return f(x)
    return g, calls


def _both(f, x0, **opt):
    out = []
    for run in ("scipy", "port"):
        g, calls = _traced(f)
        cb = []
        if run == "scipy":
            r = minimize(g, x0, method="Nelder-Mead", callback=lambda xk: cb.append(np.asarray(xk).tobytes()),
                         options=opt)
            res = (np.asarray(r.x).tobytes(), float(r.fun), bool(r.success), int(r.nit))
        else:
            r = nelder_mead(g, x0, callback=lambda xk: cb.append(np.asarray(xk).tobytes()), **opt)
            res = (r.x.tobytes(), r.fun, r.success, r.nit)
        out.append((calls, cb, res))
    return out


def _objective(plant, controller):
    return _Objective(plant, Parameterization.build(controller, None), 12)


CASES = [
    # (objective factory, start, maxiter, adaptive)
    (lambda: _objective(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25),
                        ArtificialDelayController.scalar(-1.0, -1.0, tau_c=0.34)), [-1.0, -1.0], 400, False),
    (lambda: _objective(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.45, 0.25),
                        ArtificialDelayController.scalar(-1.0, -1.0, tau_c=0.34)), [-10.0, -20.0], 100, False),
    (lambda: _objective(DelayedFeedbackPlant([[0.5, 1.0, 0.0], [0.0, -1.0, 1.0], [1.0, 0.0, 0.2]],
                                             [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]], tau_a=0.6),
                        StaticGain([[-2.0, -1.0, 0.0], [-1.0, 0.0, -2.0]])),
     [-2.0, -1.0, 0.0, -1.0, 0.0, -2.0], 150, True),
    (lambda: (lambda x: float(np.sum((x - 1.0) ** 2) + 3 * abs(x[0] * x[1] - 0.5))), [0.0, 2.0, -1.0], 300, True),
    (lambda: (lambda x: float(round(x[0] ** 2 + 2 * x[1] ** 2, 1))), [1.3, 0.0], 80, False),  # ties
    # piecewise constant: equal values decide the contraction's acceptance (SciPy's ``fxc <= fxr``)
    (lambda: (lambda x: float(np.floor(4 * abs(x[0] - 0.3)) + np.floor(4 * abs(x[1] + 0.2)))), [2.0, 1.0], 80, False),
    (lambda: (lambda x: float(np.floor(3 * (x[0] ** 2 + x[1] ** 2)))), [0.7, -1.1], 80, False),
]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_port_calls_and_iterates_match_scipy(case):
    make, x0, maxiter, adaptive = CASES[case]
    (c1, b1, r1), (c2, b2, r2) = _both(make(), np.array(x0, dtype=float), xatol=1e-9, fatol=1e-11, maxiter=maxiter,
                                       adaptive=adaptive)
    assert len(c1) == len(c2) and c1 == c2
    assert b1 == b2 and len(b1) > 5
    assert r1 == r2


def test_port_stops_like_scipy_on_an_exception():
    class Stop(Exception):
        pass

    def f(x):
        v = float((x[0] - 2) ** 2 + (x[1] + 1) ** 2)
        if v < 1e-3:
            raise Stop(np.array(x))
        return v
    got = []
    for run in (lambda: minimize(f, [0.0, 0.0], method="Nelder-Mead"), lambda: nelder_mead(f, [0.0, 0.0])):
        with pytest.raises(Stop) as exc:
            run()
        got.append(exc.value.args[0].tobytes())
    assert got[0] == got[1]


def test_objective_fast_path_is_dgeev_of_the_collocation_matrix():
    """The affine objective's Fortran-ordered, overwritten dgeev gives the values of the general path
    (``dense_eigvals`` of the matrix built from the controller) to the bit."""
    from synth.controllers import delay_closed_loop
    from synth.spectrum.collocation import generator_matrix
    from synth.spectrum.eigs import dense_eigvals

    plant = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25)
    par = Parameterization.build(ArtificialDelayController.scalar(-1.0, -1.0, tau_c=0.34), None, max_gain=1e5)
    obj = _Objective(plant, par, 12)
    assert obj._fast
    rng = np.random.default_rng(7)
    for q in [np.array([-5.2229, -10.4469]), *(rng.normal(scale=8.0, size=(6, 2)))]:
        M = generator_matrix(delay_closed_loop(plant, par.controller(q)), 12)
        M_aff = obj.affine.matrix(q)
        assert obj(q) == float(dense_eigvals(M_aff).real.max())
        assert abs(obj(q) - float(dense_eigvals(M).real.max())) <= 1e-8 * max(1.0, float(np.abs(M).max()))
