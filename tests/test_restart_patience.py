"""Nelder-Mead's restart ``patience`` and the repeated ``min-abscissa`` call of ``compare_methods``."""

import numpy as np
import pytest

from synth import ArtificialDelayController, DelayedFeedbackPlant
from synth.design.delay import bracket, stages
from synth.design.delay.methods import nelder_mead as nm
from synth.design.delay.methods.base import Parameterization, Status
from synth.errors import InvalidValueError
from synth.problems import problem_from_dict


def _runs_with(monkeypatch, values, patience, abandoned=()):
    """Run :func:`run_nelder_mead` with ``_run`` faked: the main run ends at 1.0, restart ``k`` at
    ``values[k]`` (abandoned by the give-up test if ``k in abandoned``); return how many restarts ran."""
    calls = []

    def fake(obj, start, opts, maxiter, stop, on_iteration=None, level=None):
        k = len(calls)
        calls.append(k)
        f = 1.0 if k == 0 else values[k - 1]
        gave = k - 1 in abandoned
        return np.asarray(start, dtype=float), f, Status.stagnated if gave else Status.converged, gave

    monkeypatch.setattr(nm, "_run", fake)
    plant = DelayedFeedbackPlant.scalar(2.0, 1.0).with_delays(0.3, 0.3)
    par = Parameterization.build(ArtificialDelayController.scalar(-1.0, -1.0).with_tau_c(0.3), None, 1e4)
    opts = nm.NelderMeadOptions(restarts=1, patience=patience)   # 4 surface seeds + 1 random start
    out = nm.run_nelder_mead(plant, par, target="minimize", options=opts, rng=np.random.default_rng(0))
    return len(calls) - 1, out


@pytest.mark.parametrize("patience, expected", [(None, 5), (1, 1), (2, 4), (3, 5)])
def test_patience_stops_after_consecutive_idle_restarts(monkeypatch, patience, expected):
    # restart values: idle, better (resets the count), idle, idle, idle
    n, _ = _runs_with(monkeypatch, [2.0, 0.5, 3.0, 3.0, 3.0], patience)
    assert n == expected


def test_patience_keeps_the_best_restart(monkeypatch):
    n, out = _runs_with(monkeypatch, [0.9, 0.8, 0.7, 0.95, 0.6], 1)
    assert n == 4   # each of the first three improved; the fourth is idle, so the fifth does not run
    n, out = _runs_with(monkeypatch, [0.9, 0.8, 2.0, 0.1, 0.1], 1)
    assert n == 3 and out.history.abscissa.size >= 1


def test_an_abandoned_restart_breaks_the_idle_sequence(monkeypatch):
    # restart 0 is abandoned (seeds_give_up) above the best: it does not count, restart 1 still runs
    assert _runs_with(monkeypatch, [2.0, 3.0, 3.0, 3.0, 3.0], 1, abandoned=(0,))[0] == 2
    assert _runs_with(monkeypatch, [2.0, 3.0, 3.0, 3.0, 3.0], 2, abandoned=(1,))[0] == 4
    assert _runs_with(monkeypatch, [2.0, 3.0, 3.0, 3.0, 3.0], 1)[0] == 1


def test_patience_is_validated():
    with pytest.raises(InvalidValueError, match="patience"):
        nm.NelderMeadOptions(patience=0)
    with pytest.raises(InvalidValueError, match="patience"):
        nm.NelderMeadOptions(patience=1.5)


def test_the_bracket_search_solves_with_the_patience():
    o = bracket.give_up_options("nelder-mead", None)
    assert o.patience == bracket.RESTART_PATIENCE
    assert bracket.give_up_options("hybrid", None).nelder_mead.patience == bracket.RESTART_PATIENCE


def test_repeated_min_abscissa_call_is_not_recomputed(monkeypatch):
    data = {"name": "demo", "kind": "delay", "plant": {"a": 1.0, "b": 1.0}, "delays": {"tau_a": 0.2, "tau_s": 0.1}}
    problem = problem_from_dict(data)
    c0 = ArtificialDelayController.scalar(-1.0, -1.0)
    calls = []

    def fake(plant, controller0, delays, **kw):
        calls.append(kw["method"])
        return ("result", len(calls))

    monkeypatch.setattr(stages, "_LAST", [None, None, None, 0.0])
    monkeypatch.setattr(stages, "minimize_abscissa", fake)
    kw = dict(method="nelder-mead", seed=0, max_gain=1e4, free=(True, True))
    delays = (0.2, 0.1, 0.0)
    r1, _ = stages._minimize_once(problem, c0, delays, **kw)
    r2, _ = stages._minimize_once(problem, ArtificialDelayController.scalar(-1.0, -1.0), delays, **kw)
    assert calls == ["nelder-mead"] and r2 is r1
    # each call below differs from the one before it in one thing only: each runs
    c1, d1, other = ArtificialDelayController.scalar(-1.0, -2.0), (0.2, 0.1, 0.1), problem_from_dict(data)
    stages._minimize_once(problem, c0, d1, **kw)                                     # other delays
    stages._minimize_once(problem, c1, d1, **kw)                                     # another start
    stages._minimize_once(problem, c1, d1, **{**kw, "free": (True, False)})          # another mask
    stages._minimize_once(problem, c1, d1, **{**kw, "free": (True, False), "seed": 1})          # another seed
    stages._minimize_once(problem, c1, d1, **{**kw, "free": (True, False), "seed": 1, "method": "bfgs"})
    stages._minimize_once(other, c1, d1, **{**kw, "free": (True, False), "seed": 1, "method": "bfgs"})
    assert len(calls) == 7
