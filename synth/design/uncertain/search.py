"""The search of the ``max-uncertainty`` objective on a ``kind = "uncertain"`` problem (chapter 2).

:func:`design_max_uncertainty` is what :class:`synth.objectives.max_uncertainty.MaxUncertainty`
runs for any plant ``x' = (A + r dA) x + (B + r dB) u`` with state feedback, any ``n``, ``m``:

1. the best static gain (:func:`.tolerable.maximize_tolerable_bound` at order 0; role ``best-static``);
2. the quadratic-stability LMI gain (:func:`.lmi.quadratic_bound`; role ``quadratic``): a certified
   design of its own and a start of the dynamic search;
3. dynamic controllers of the ``orders`` (role ``dynamic``; ``dynamic_method = "casadi+pq"``: CasADi up
   to ``pq_casadi_orders``, each continued in ``p + r q`` space, higher orders continued from the
   padded order below only), each seeded with the better static gain or the order below, so never
   worse than static;
4. with ``decay_design``, a decay-aware design per order (:mod:`.decay_design`), kept on the record
   as ``info["decay_design"]``.

Every record is a :class:`synth.records.DesignRecord` certified by Lemma 2.1
(:func:`synth.verify.certify.certify_interval`).  Nothing here reads the
problem's ``[thesis]`` table: extra starts come in as ``starts``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from ...controllers import DynamicController, StaticGain
from ...errors import InvalidValueError
from ...records import DesignRecord
from .common import quick_bound, symmetric
from .decay_design import decay_design
from .facts import SUPREMUM_DECAY
from .lmi import quadratic_bound
from .polish import polish_fixed_order
from .pq_stage import applies as pq_applies
from .pq_stage import pq_order
from .records import controller_from_fields, design_record
from .tolerable import maximize_tolerable_bound

__all__ = ["design_max_uncertainty"]


def design_max_uncertainty(problem, o, *, starts=(), executor=None, say=None) -> tuple[list, dict, dict]:
    """``(records, artifacts, timings)`` of the search (module docstring) with validated options ``o``.

    ``artifacts``: ``{"quadratic": the LMI summary, "dynamic": {order: search summary}}``;
    ``timings``: seconds per stage (``static``, ``quadratic``, ``dynamic_order_<k>``, ...).
    ``starts``: extra dynamic starts (e.g. published controllers).
    """
    plant = problem.plant
    say = say or (lambda *a, **k: None)
    timings: dict[str, float] = {}
    t_all = t0 = time.perf_counter()
    st_rec, static = _static_stage(plant, o, executor)
    timings["static"] = time.perf_counter() - t0
    say(f"[{problem.name}] static: {static.symmetric_bound:.6f} ({timings['static']:.1f} s)")
    t0 = time.perf_counter()
    q_rec, q_art = _quadratic_stage(plant, o)
    timings["quadratic"] = time.perf_counter() - t0
    say(f"[{problem.name}] quadratic: {q_art['R']:.6f} ({timings['quadratic']:.1f} s)")
    lmi_gain = None if q_rec is None else controller_from_fields(q_rec.controller)
    dyn, dyn_art, dyn_t = _dynamic_stage(problem, o, static, lmi_gain, executor, t_all, say, starts)
    timings.update(dyn_t)
    if o["decay_design"] and o["dynamic_method"] in ("pq", "casadi+pq"):
        dyn, dec_t = _decay_stage(plant, o, dyn, executor, say, problem.name)
        timings.update(dec_t)
    records = [r for r in (st_rec, q_rec) if r is not None] + dyn
    return records, {"quadratic": q_art, "dynamic": dyn_art}, timings


def _static_stage(plant, o, executor) -> tuple[DesignRecord | None, Any]:
    res = maximize_tolerable_bound(plant, 0, seed=o["seed"], static_starts=o["static_starts"],
                                   static_maxfev=o["static_maxfev"], k_max=o["k_max"], executor=executor)
    if res.controller is None:
        return None, res
    rec = design_record(plant, res.controller, family="static", source="synth", role="best-static",
                        sim_delta=o["sim_delta"], certified=((res.r_min, res.r_max), res.certificate),
                        info={"method": "Nelder-Mead + Powell multistart on the Lemma 2.1 bound",
                              "seconds": res.seconds, "per_start": list(res.search.per_start)})
    return rec, res


def _quadratic_stage(plant, o) -> tuple[DesignRecord | None, dict]:
    q = quadratic_bound(plant, solver=o["lmi_solver"])
    summary = {"status": q.status.value, "R": q.R, "R_upper": q.R_upper, "solver": q.solver, "solves": q.solves,
               "iterations": q.iterations, "message": q.message, "warnings": list(q.warnings),
               "min_eig_Q": None if q.check is None else q.check.min_eig_Q,
               "max_eig_lyap": None if q.check is None else q.check.max_eig_lyap}
    if not q.success:
        return None, summary
    # quadratic_R is proven by the eigenvalue re-check of (Q, K) and r_min, r_max by the certificate;
    # whether R is the *largest* such half-width (the bracket [R, R_upper]) is the LMI result's own
    # status, kept in info["lmi"] and in the fact "quadratic_bracket"
    rec = design_record(plant, StaticGain(q.K), family="quadratic", source="synth", role="quadratic",
                        sim_delta=o["sim_delta"], values={"quadratic_R": q.R},
                        info={"method": f"LMI bisection ({q.solver})", "seconds": q.seconds, "lmi": summary})
    return rec, summary


def _check_pq(problem, order: int) -> None:
    if not pq_applies(problem.plant, order):
        raise InvalidValueError(f"{problem.name}: synthesis.dynamic_method = 'pq' needs a single-input plant "
                                "with a rank-one [dA dB] (chi = p + r q) and controllable (A, B); use 'casadi'")


def _dynamic_stage(problem, o, static, quadratic, executor, t_all, say, starts=()) -> tuple[list[DesignRecord], dict, dict]:
    """Dynamic designs per order, each seeded with the best static gain (search or LMI) or the lower order.

    ``starts``: extra starts (their dynamic controllers of each order are starts of that order; the
    runner passes the problem file's printed designs, :func:`.thesis.dynamic_starts`).

    Order ``n_c`` contains the static gains and every lower order, so each
    order's result is at least the best of them (:func:`.dynamic.design_dynamic`'s
    ``floor``): the NLP starts from the better of the static search's gain and
    the LMI gain ``quadratic`` among those with entries within ``p_max``, the
    other one (the LMI's entries often lie far beyond ``p_max``) is kept as a floor.
    """
    plant, records, art, timings = problem.plant, [], {}, {}
    seeds = [c for c in (static.controller, quadratic) if c is not None]
    inbox = [c for c in seeds if float(np.max(np.abs(c.K))) <= o["p_max"]]
    start = max(inbox, key=lambda c: symmetric(quick_bound(plant, c)), default=None)  # first wins a tie
    floor = [c for c in seeds if c is not start]
    given = [c for c in starts if isinstance(c, DynamicController)]  # the caller's extra starts
    lower = None
    pq_lower = static.controller
    prev = None          # casadi+pq: the controller of the order below's record (padded as a pq start and floor)
    for i, order in enumerate(sorted(o["orders"])):
        if o["time_budget"] and time.perf_counter() - t_all > o["time_budget"]:
            art[order] = {"skipped": "time budget"}
            continue
        if o["dynamic_method"] == "pq":
            _check_pq(problem, order)
            rec, art[order], timings[f"dynamic_order_{order}"], ctrl = pq_order(
                plant, order, o, pq_lower, [c for c in given if c.order == order], executor)
            if rec is not None:
                records.append(rec)
                pq_lower = ctrl
                say(f"[{problem.name}] dynamic order {order} (pq): {rec.values['symmetric_bound']:.6f}")
            continue
        both = o["dynamic_method"] == "casadi+pq" and pq_applies(plant, order)
        if both and prev is not None and order > o["pq_casadi_orders"]:
            # above pq_casadi_orders the CasADi design was superseded by the continuation on every thesis example
            rec, art[order], timings[f"pq_order_{order}"], ctrl = pq_order(
                plant, order, o, prev, [c for c in given if c.order == order], executor, starts=o["pq_starts_higher"])
            if rec is not None:
                records.append(rec)
                lower = prev = ctrl
                say(f"[{problem.name}] dynamic order {order} (pq from the padded order below): "
                    f"{rec.values['symmetric_bound']:.6f}")
                continue
        init = [c for c in given if c.order == order]
        init += [lower] if lower is not None else ([start] if start is not None else [])
        res = maximize_tolerable_bound(plant, order, symmetric=o["symmetric"], seed=o["seed"],
                                       starts=o["starts"] if i == 0 else o["starts_higher"], initial=init,
                                       p_max=o["p_max"], ladder=o["ladder"], r_cap=o["r_cap"],
                                       max_rounds=o["max_rounds"], init_scale=o["init_scale"], floor=floor,
                                       executor=executor)
        timings[f"dynamic_order_{order}"] = res.seconds
        art[order] = {"status": res.status.value, "message": res.message, "search": res.search.message,
                      "starts": [{"value": s.value, "rounds": s.rounds, "history": list(s.history)}
                                 for s in res.search.starts]}
        say(f"[{problem.name}] dynamic order {order}: {res.symmetric_bound:.6f} ({res.seconds:.1f} s)")
        if res.controller is None:
            continue
        lower = res.controller
        kept = max((s for s in res.search.starts if s.success), key=lambda s: s.value).rounds == 0
        method = ("seed kept: exact embedding of a static or lower-order design (no CasADi/IPOPT start improved it)"
                  if kept else "CasADi/IPOPT, Lienard-Chipart at sampled r + Lemma 2.1 cutting points")
        certified, polish = ((res.r_min, res.r_max), res.certificate), None
        if both:
            pq_rec, art[order]["pq"], timings[f"pq_order_{order}"], ctrl = pq_order(
                plant, order, o, prev, [res.controller], executor,
                starts=o["pq_starts"] if prev is None else o["pq_starts_higher"])
            if pq_rec is not None and pq_rec.values["symmetric_bound"] > res.symmetric_bound:
                lower = prev = ctrl
                records.append(replace(pq_rec, info={**pq_rec.info, "method": method + "; then continued in "
                                                     "p + r q coefficient space (Nelder-Mead until converged)",
                                                     "seed_kept": kept, "casadi_bound": res.symmetric_bound}))
                say(f"[{problem.name}] pq continuation of order {order}: {pq_rec.values['symmetric_bound']:.6f}")
                continue
        if o["polish_maxfev"] and plant.m == 1:
            pol = polish_fixed_order(plant, res.controller, p_max=o["p_max"], maxfev=o["polish_maxfev"])
            timings[f"polish_order_{order}"] = pol.seconds
            polish = {"before": pol.start_bound, "after": pol.symmetric_bound, "rounds": pol.rounds,
                      "converged": pol.converged, "evaluations": pol.evaluations, "seconds": pol.seconds}
            if pol.controller is not res.controller:
                lower, certified = pol.controller, None
                method += "; then Nelder-Mead on the p + r q coefficients (polish_fixed_order)"
            say(f"[{problem.name}] polish order {order}: {pol.start_bound:.6f} -> {pol.symmetric_bound:.6f}")
        rec = design_record(plant, lower, family="dynamic", source="synth", role="dynamic",
                            sim_delta=o["sim_delta"], certified=certified,
                            info={"method": method, "seconds": res.seconds, "p_max": o["p_max"], "seed_kept": kept,
                                  "padded": bool(kept) or _padded(plant, lower),
                                  **({"polish": polish} if polish else {})})
        records.append(rec)
        prev = lower
    return records, art, timings


def _padded(plant, ctrl) -> bool:
    """A single-input controller whose ``a`` and ``N`` share a stable root (a lower-order design, padded)."""
    if plant.m != 1 or not isinstance(ctrl, DynamicController):
        return False
    from .fixed_order import common_root, controller_theta

    return common_root(plant, ctrl.order, controller_theta(plant, ctrl), rtol=1e-6) is not None


def _decay_stage(plant, o, records, executor, say, name) -> tuple[list[DesignRecord], dict]:
    """``decay_design``: each verified synth dynamic record gets a decay-aware design (``info["decay_design"]``).

    Order by order, from the record's own controller and the padded decay design of
    the order below (:func:`.decay_design.decay_design`, certified by
    :func:`.records.decay_interval`); :func:`_add_decay_bounds` keeps the wider one.
    """
    out, timings, low = [], {}, None
    for rec in records:
        order = rec.controller.get("order", 0)
        if not (rec.verified and rec.info.get("role") == "dynamic" and rec.source == "synth" and order >= 1
                and pq_applies(plant, order)):
            out.append(rec)
            continue
        # a padded record is the order below's design: so is its decay design (the padded lower decay design)
        padded = bool(rec.info.get("padded")) and low is not None
        ctrl, d, sec = decay_design(plant, order, SUPREMUM_DECAY, seeds=[controller_from_fields(rec.controller)],
                                    lower=low, p_max=o["p_max"], maxfev=o["pq_maxfev"], max_restarts=o["pq_restarts"],
                                    keep=o["pq_keep"], seed=o["seed"], r_cap=o["r_cap"], executor=executor,
                                    search=not padded)
        timings[f"decay_order_{order}"] = sec
        if ctrl is not None and (d.get("certificate") or {}).get("status") == "certified":
            low = ctrl
            rec = replace(rec, info={**rec.info, "decay_design": {
                **d, "method": "p + r q coefficient-space design of the shifted loop M0 + decay I (plant A + decay I, "
                "controller Ac + decay I), from this record's controller and the padded decay design of the order "
                "below; certified by Lemma 2.1 on M0 + decay I", "seconds": sec}})
            say(f"[{name}] decay-aware order {order}: {d['symmetric_bound']:.6f} ({sec:.1f} s)")
        out.append(rec)
    return out, timings
