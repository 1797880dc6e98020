"""Chapter-2 runner: one ``kind = "uncertain"`` problem file -> certified designs, facts and the outcome.

:func:`run` is a dispatcher, as the delay runner is:

1. the objective of :mod:`synth.objectives` named by ``synthesis.objective``
   (``max-uncertainty``) does the design, its search and its certificate, and
   gives the outcome: for ``kind = "uncertain"`` its search is
   :func:`.search.design_max_uncertainty` (best static gain, the
   quadratic-stability LMI gain, dynamic controllers of the requested
   ``orders``, each seeded with the better static gain or the order below, and
   with ``decay_design`` a decay-aware design per order);
2. the thesis comparison the problem's ``[thesis]`` table asks for
   (:mod:`.thesis`): the printed controllers ``[[thesis.designs]]``
   re-certified with a rounding check (role ``thesis-printed``; they are also
   extra starts of step 1's search of their order) and the published
   ``static_limit`` at which the static LP is decided;
3. the facts of the plant (:func:`.facts.analysis_facts`: Algorithm 2.1 /
   Remark 2.1 for plants of the thesis's class (2.4), LP static and order
   limits, the supremum over all LTI controllers), checked against every
   certified design, and every verified design's interval with every
   eigenvalue ``<= -1e-3`` (``info["decay_bound"]``; the wider of its own and
   its decay-aware design's).

Every design is a :class:`synth.records.DesignRecord` whose certificate comes
from :func:`synth.verify.certify.certify_interval`; ``info["role"]`` is one
of ``best-static``, ``quadratic``, ``dynamic`` (the objective's) or
``thesis-printed``.  The runner writes no comparison and no status word:
:mod:`synth.report` compares the records and facts with the ``[thesis]`` table.
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..._json import to_jsonable
from ...errors import InvalidValueError
from ...executors import blas_threads
from ...problems.options import validate_options
from ...records import DesignRecord
from ..base import ExampleResult
from . import thesis
from .facts import SUPREMUM_DECAY, analysis_facts
from .records import controller_from_fields, decay_interval
from .thesis import thesis_controllers

__all__ = ["run", "thesis_controllers"]


def _options(problem) -> dict:
    if getattr(problem, "kind", None) != "uncertain":
        raise InvalidValueError(f"problem.kind must be 'uncertain'; got {getattr(problem, 'kind', None)!r}")
    return validate_options(problem.path or problem.name, "uncertain", dict(problem.synthesis),
                            problem.plant.n, problem.plant.m)


def _check_order_limits(name, records, facts) -> None:
    """Two independent computations must agree: no certified bound above its order's LP limit."""
    limits = facts.get("order_limits", {})
    for rec in records:
        limit = limits.get(str(rec.controller["order"]))
        if limit is not None and rec.verified and rec.values["symmetric_bound"] > limit * (1 + 1e-9):
            raise AssertionError(f"{name}: certified order-{rec.controller['order']} bound "
                                 f"{rec.values['symmetric_bound']} exceeds the LP limit {limit}")


def _check_supremum(name, records, facts) -> None:
    """The Pick-matrix supremum over all LTI controllers bounds every certified design (another independent pair)."""
    for key in ("all_lti", "decay"):
        sup = (facts.get("supremum") or {}).get(key) or {}
        if sup.get("value") is None:
            continue
        field = "symmetric_bound" if key == "all_lti" else "decay_bound"
        for rec in records:
            v = rec.values.get(field) if key == "all_lti" else (rec.info.get(field) or {}).get("symmetric_bound")
            if rec.verified and v is not None and v > sup["value"] * (1 + 1e-9):
                raise AssertionError(f"{name}: certified order-{rec.controller['order']} {field} {v} exceeds "
                                     f"the supremum over all LTI controllers {sup['value']} ({key})")


def _add_decay_bounds(plant, records) -> list[DesignRecord]:
    """Every verified design's interval with every eigenvalue <= -SUPREMUM_DECAY (``info["decay_bound"]``).

    A record with a certified ``info["decay_design"]`` (:func:`_decay_stage`) reports the wider of the two
    intervals; ``decay_bound["controller"]`` is then the decay-aware design (its own controller otherwise) and
    ``decay_bound["own"]`` the record's own controller's value.
    """
    out = []
    for rec in records:
        if rec.verified:
            ctrl = controller_from_fields(rec.controller)
            own = decay_interval(plant, ctrl, SUPREMUM_DECAY)
            best = own
            dd = rec.info.get("decay_design")
            if dd and (dd.get("certificate") or {}).get("status") == "certified" and \
                    dd["symmetric_bound"] > own["symmetric_bound"]:
                best = {k: dd[k] for k in ("decay", "r_min", "r_max", "symmetric_bound", "certificate", "controller")}
                best["design"] = "decay-aware"
                best["own"] = own["symmetric_bound"]
            rec = replace(rec, info={**rec.info, "decay_bound": best})
        out.append(rec)
    return out


def run(problem, *, executor=None, progress: bool = False) -> ExampleResult:
    """Run the chapter-2 pipeline on one problem (see the module docstring).

    Parameters
    ----------
    problem : synth.problems.Problem
        ``kind = "uncertain"``; ``problem.synthesis`` holds the options of
        :data:`synth.problems.options.OPTIONS` ``["uncertain"]`` (re-validated here).
    executor : object with ``.map(fn, items)``, optional
        Runs multistarts (default serial); results do not depend on it.
    progress : bool
        Print one line per stage.

    Returns
    -------
    ExampleResult
        ``designs`` (records with certificates), ``facts``, ``artifacts``
        (search histories), ``timings``.

    Notes
    -----
    Runs with one BLAS thread (:func:`synth.executors.blas_threads`): the
    matrices are small and threaded BLAS on a shared machine is many times slower.
    """
    with blas_threads(1):
        return _run(problem, executor, progress)


def _run(problem, executor, progress: bool) -> ExampleResult:
    from ...objectives import get as objective

    o = _options(problem)
    plant = problem.plant
    say = print if progress else (lambda *a, **k: None)
    t_all = time.perf_counter()
    # 1. the objective (its search and certificate, and the outcome)
    obj = objective(o["objective"]).run(problem, o, None, starts=thesis.dynamic_starts(problem),
                                        executor=executor, say=say)
    art = dict(obj.artifacts)
    timings: dict[str, float] = dict(art.pop("timings", {}))
    # 2. the thesis comparison the [thesis] table asks for
    t0 = time.perf_counter()
    printed = thesis.printed_designs(problem, o)
    timings["thesis"] = time.perf_counter() - t0
    # 3. the facts of the plant, checked against every certified design; every design's decay-1e-3 interval
    t0 = time.perf_counter()
    facts = analysis_facts(plant, o["orders"], static_at=thesis.static_at(problem))
    timings["facts"] = time.perf_counter() - t0
    mine = list(obj.records)
    dyn = [r for r in mine if r.info.get("role") == "dynamic"]
    _check_order_limits(problem.name, dyn, facts)
    designs = _add_decay_bounds(plant, [r for r in mine if r.info.get("role") != "dynamic"] + printed + dyn)
    _check_supremum(problem.name, designs, facts)
    timings["total"] = time.perf_counter() - t_all
    q_art = art.get("quadratic") or {}
    if q_art:
        facts["quadratic_bracket"] = to_jsonable({k: q_art[k] for k in ("status", "R", "R_upper", "solver",
                                                                         "message", "warnings")})
    return ExampleResult(name=problem.name, designs=designs, facts=facts, artifacts=art, timings=timings,
                         problem=problem, outcomes=(obj.outcome,))
