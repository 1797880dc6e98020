"""Chapter-2 runner: one problem file -> certified static, quadratic and dynamic designs.

Stages (each timed): Algorithm 2.1 / Remark 2.1 and the LP proof of the
static limit; the best static gain (multistart Nelder-Mead/Powell on the
Lemma 2.1 bound); the quadratic-stability LMI baseline; dynamic controllers
of the requested orders (CasADi); re-verification of the thesis's printed
controllers.  Every design is re-verified by :mod:`synth.verify` on the
closed loop of :func:`synth.uncertain_closed_loop` before it is listed.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ...controllers import DynamicController, StaticGain
from ...errors import InvalidValueError, ProblemFileError
from ..._json import to_jsonable
from ..base import ExampleResult
from .algorithm21 import algorithm21, static_limit_lp, static_supremum_lp
from .checks import rounding_sensitivity, simulation_check
from .common import jsonable_end, symmetric, verified_bound
from .dynamic import design_dynamic
from .limits import order_limit
from .lmi import SOLVERS, quadratic_bound
from .static import best_static_bound

__all__ = ["OPTIONS", "run", "design_record", "thesis_controllers", "jsonable"]

OPTIONS: dict[str, tuple[type, Any, str]] = {
    "orders": (list, [1, 2, 3], "dynamic controller orders"),
    "starts": (int, 1, "random starts of the lowest dynamic order (thesis controllers are extra starts)"),
    "starts_higher": (int, 1, "random starts of each higher order (the lower-order best is always a start)"),
    "seed": (int, 0, "seed of every random start"),
    "symmetric": (bool, True, "maximize |r| < R (true) or the interval length R- + R+ (false)"),
    "lmi_solver": (str, "CLARABEL", "CVXPY solver of the quadratic-stability LMIs: CLARABEL or SCS"),
    "init_scale": (float, 2.0, "spread of the random dynamic starts, p ~ init_scale N(0, 1)"),
    "p_max": (float, 1000.0, "bound on every dynamic-controller entry"),
    "ladder": (list, [10.0, 100.0], "smaller entry bounds solved first (continuation)"),
    "r_cap": (float, 100.0, "largest half-width sought"),
    "max_rounds": (int, 8, "cutting-point NLP rounds per start and bound"),
    "static_starts": (int, 4, "random starts of the best-static search"),
    "static_maxfev": (int, 500, "evaluations per local method per static start"),
    "k_max": (float, 1e4, "bound on static gain entries"),
    "sim_delta": (float, 0.02, "relative distance of the simulation checks from each end"),
    "thesis_decimals": (int, 4, "printed decimals of the thesis's controllers (rounding check)"),
    "rounding_samples": (int, 200, "samples of the rounding check"),
    "time_budget": (float, 0.0, "seconds after which further dynamic orders are skipped (0: none)"),
}


#: allowed values, checked by synth.problems when a file is loaded (so the error names the file)
CHOICES = {"lmi_solver": SOLVERS}


def _check_options(opts) -> dict:
    o = {k: (opts[k] if k in opts else v[1]) for k, v in OPTIONS.items()}
    orders = o["orders"]
    if not orders or not all(isinstance(k, int) and not isinstance(k, bool) and k >= 1 for k in orders):
        raise InvalidValueError(f"synthesis.orders must be a non-empty list of integers >= 1; got {orders!r}")
    if o["lmi_solver"] not in SOLVERS:
        raise InvalidValueError(f"synthesis.lmi_solver must be one of {SOLVERS}; got {o['lmi_solver']!r}")
    for key in ("starts", "starts_higher", "static_starts", "static_maxfev", "max_rounds", "rounding_samples"):
        if o[key] < (0 if key.startswith("starts") else 1):
            raise InvalidValueError(f"synthesis.{key} must be positive; got {o[key]!r}")
    for key in ("p_max", "r_cap", "k_max", "sim_delta", "init_scale"):
        if not o[key] > 0:
            raise InvalidValueError(f"synthesis.{key} must be positive; got {o[key]!r}")
    return o


def jsonable(x):
    """Plain JSON types: numpy -> Python, non-finite floats -> None (JSON null), tuples -> lists.

    Examples
    --------
    >>> jsonable({"a": (np.float64(1.5), float("inf"))})
    {'a': [1.5, None]}
    """
    return to_jsonable(x)


def _lists(M) -> list:
    return np.asarray(M, dtype=float).tolist()


def design_record(plant, controller, *, family: str, source: str, sim_delta: float = 0.02, **extra) -> dict | None:
    """JSON-ready design, or ``None`` if the verifier rejects it (``M0`` not Hurwitz).

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> d = design_record(p, StaticGain([[-2.0]]), family="static", source="synth")
    >>> d["r_min"], d["r_max"], d["verified"]
    (-0.5, None, True)
    """
    bound = verified_bound(plant, controller)
    if bound is None:
        return None
    rec: dict[str, Any] = {"family": family, "source": source, "order": int(getattr(controller, "order", 0))}
    if isinstance(controller, StaticGain):
        rec["Dc"] = _lists(controller.K)
    else:
        rec.update(Ac=_lists(controller.Ac), Bc=_lists(controller.Bc), Cc=_lists(controller.Cc),
                   Dc=_lists(controller.Dc))
    rec.update(r_min=jsonable_end(bound[0]), r_max=jsonable_end(bound[1]),
               symmetric_bound=jsonable_end(symmetric(bound)), verified=True,
               max_abs_entry=float(np.max(np.abs(controller.parameters))))
    rec["sim_check"] = simulation_check(plant, controller, bound, delta=sim_delta)
    rec.update(extra)
    return jsonable(rec)


def thesis_controllers(problem) -> list[tuple[dict, Any]]:
    """``(entry, controller)`` for every ``[[thesis.designs]]`` entry."""
    out = []
    for i, d in enumerate(problem.thesis.get("designs", [])):
        try:
            if d.get("family") in ("static", "quadratic"):
                ctrl = StaticGain(d["Dc"])
            else:
                ctrl = DynamicController(Ac=d["Ac"], Bc=d["Bc"], Cc=d["Cc"], Dc=d["Dc"])
        except (KeyError, ValueError) as exc:
            raise ProblemFileError(f"{problem.path}: thesis.designs[{i}] is not a valid controller ({exc})") from None
        out.append((d, ctrl))
    return out


def _end(x, sign) -> str:
    return ("-inf" if sign < 0 else "inf") if x is None else f"{x:.6f}"


def _row(item, thesis, synth, status, evidence) -> dict:
    return {"item": item, "thesis": thesis, "synth": synth, "status": status, "evidence": evidence}


def _status(thesis_val, synth_val, *, rtol=1e-3, higher_is_better=True) -> str:
    if thesis_val is None or synth_val is None:
        return "differs"
    if math.isclose(thesis_val, synth_val, rel_tol=rtol, abs_tol=rtol):
        return "reproduced"
    if higher_is_better and synth_val > thesis_val:
        return "beaten"
    return "differs"


def run(problem, *, executor=None, progress: bool = False) -> ExampleResult:
    """Run the chapter-2 pipeline on one problem (see the module docstring).

    Parameters
    ----------
    problem : synth.problems.Problem
        ``kind = "uncertain"``; ``problem.synthesis`` holds the :data:`OPTIONS`.
    executor : object with ``.map(fn, items)``, optional
        Runs multistarts (default serial); results do not depend on it.
    progress : bool
        Print one line per stage.

    Returns
    -------
    ExampleResult
    """
    if getattr(problem, "kind", None) != "uncertain":
        raise InvalidValueError(f"problem.kind must be 'uncertain'; got {getattr(problem, 'kind', None)!r}")
    o = _check_options(problem.synthesis)
    plant, th = problem.plant, problem.thesis
    designs, rows, timings, art = [], [], {}, {}
    say = print if progress else (lambda *a, **k: None)
    t_all = time.perf_counter()

    # ---- Algorithm 2.1, Remark 2.1, LP proof of the static limit -------------
    t0 = time.perf_counter()
    static_claim = th.get("static_limit")
    if plant.n == 2 and plant.m == 1 and not np.any(plant.dA) and np.array_equal(plant.dB, [[1.0], [0.0]]):
        a21 = algorithm21(plant)
        art["algorithm21"] = {"conditions": a21.conditions, "applies": a21.applies,
                              "applies_except_a4": a21.applies_except_a4, "remark_bound": a21.remark_bound}
        if "algorithm21_applies" in th:
            failed = [k for k, v in a21.conditions.items() if v is not True]
            rows.append(_row("Algorithm 2.1 applies", th["algorithm21_applies"], a21.applies,
                             "reproduced" if a21.applies == th["algorithm21_applies"] else "differs",
                             f"conditions failing: {failed}; conditions 1,3,4 hold: {a21.applies_except_a4}; "
                             f"condition 2 (a4 = 1) makes condition 4 divide by zero"))
        if "remark21_bound" in th:
            rows.append(_row("Remark 2.1 static bound", th["remark21_bound"], a21.remark_bound,
                             _status(th["remark21_bound"], a21.remark_bound, higher_is_better=False),
                             "|(b1 (a4 - 1) - a2 b2) / (1 + a4)| evaluated on the plant"))
    if plant.m == 1:
        sup = static_supremum_lp(plant)
        lp_at = static_limit_lp(plant, static_claim) if static_claim else None
        art["static_lp"] = {"supremum": sup, "exact": bool(plant.n == 2 and not np.any(plant.dA)),
                            "at_claim": None if lp_at is None else {
                                "R": lp_at.R, "feasible": lp_at.feasible, "t": lp_at.t,
                                "farkas": None if lp_at.farkas is None else lp_at.farkas.tolist()}}
        kind = "exact (n = 2, dA = 0)" if art["static_lp"]["exact"] else "necessary-condition only"
        rows.append(_row("static limit, LP on characteristic coefficients at r = +-R", static_claim, sup,
                         _status(static_claim, sup, higher_is_better=False) if static_claim else "differs",
                         f"{kind}; LP infeasible at R = claim: "
                         f"{None if lp_at is None else not lp_at.feasible}"))
    timings["algorithm21_lp"] = time.perf_counter() - t0

    # ---- best static gain -------------------------------------------------------
    t0 = time.perf_counter()
    st = best_static_bound(plant, starts=o["static_starts"], seed=o["seed"], maxfev=o["static_maxfev"],
                           k_max=o["k_max"], executor=executor)
    timings["static"] = time.perf_counter() - t0
    say(f"[{problem.name}] static: {st.symmetric_bound:.6f} ({timings['static']:.1f} s)")
    if st.success:
        rec = design_record(plant, StaticGain(st.K), family="static", source="synth", sim_delta=o["sim_delta"],
                            method="Nelder-Mead + Powell multistart on the Lemma 2.1 bound",
                            seconds=st.seconds, per_start=list(st.per_start))
        if rec:
            designs.append(rec)
            rows.append(_row("best static symmetric bound", static_claim, rec["symmetric_bound"],
                             _status(static_claim, rec["symmetric_bound"], higher_is_better=False)
                             if static_claim else "differs",
                             f"sup over K by {o['static_starts']} starts; gain {np.round(st.K, 4).tolist()}"))

    # ---- quadratic stability (LMI) ---------------------------------------------
    t0 = time.perf_counter()
    q = quadratic_bound(plant, solver=o["lmi_solver"])
    timings["quadratic"] = time.perf_counter() - t0
    say(f"[{problem.name}] quadratic: {q.R:.6f} ({timings['quadratic']:.1f} s)")
    art["quadratic"] = {"success": q.success, "R": q.R, "R_upper": q.R_upper, "solver": q.solver,
                        "solves": q.solves, "iterations": q.iterations, "message": q.message,
                        "min_eig_Q": None if q.check is None else q.check.min_eig_Q,
                        "max_eig_lyap": None if q.check is None else q.check.max_eig_lyap}
    if q.success:
        rec = design_record(plant, StaticGain(q.K), family="quadratic", source="synth", sim_delta=o["sim_delta"],
                            method=f"LMI bisection ({q.solver})", quadratic_R=q.R, seconds=q.seconds,
                            lmi_min_eig_Q=q.check.min_eig_Q, lmi_max_eig_lyap=q.check.max_eig_lyap)
        if rec:
            designs.append(rec)
            rows.append(_row("quadratic-stability bound (one Lyapunov matrix)", static_claim, q.R,
                             _status(static_claim, q.R, higher_is_better=False) if static_claim else "differs",
                             f"bisection bracket [{q.R:.6f}, {q.R_upper:.6f}]; Q eig min {q.check.min_eig_Q:.3g}, "
                             f"vertex Lyapunov eig max {q.check.max_eig_lyap:.3g}; Lemma 2.1 of K: "
                             f"({q.r_min:.6f}, {q.r_max:.6f})"))

    # ---- the thesis's controllers ----------------------------------------------
    t0 = time.perf_counter()
    thesis_ctrls = thesis_controllers(problem)
    for entry, ctrl in thesis_ctrls:
        rnd = rounding_sensitivity(plant, ctrl, decimals=o["thesis_decimals"], samples=o["rounding_samples"],
                                   seed=o["seed"])
        rec = design_record(plant, ctrl, family=entry.get("family", "dynamic"), source="thesis",
                            sim_delta=o["sim_delta"], equation=entry.get("equation"),
                            claimed_r_min=entry.get("r_min"), claimed_r_max=entry.get("r_max"),
                            rounding=rnd)
        label = f"thesis controller {entry.get('equation', '')} interval"
        if rec is None:
            rows.append(_row(label, [entry.get("r_min"), entry.get("r_max")], None, "differs",
                             "closed loop not Hurwitz at r = 0"))
            continue
        designs.append(rec)
        claim = (entry.get("r_min"), entry.get("r_max"))
        got = (rec["r_min"], rec["r_max"])
        same = all(c is not None and g is not None and abs(c - g) <= 1e-4 * max(1, abs(c))
                   or (c is None and g is None) for c, g in zip(claim, got))
        rows.append(_row(label, list(claim), list(got), "reproduced" if same else "differs",
                         f"Lemma 2.1 on the printed digits; perturbing each entry by +-{rnd['half_unit']:g} "
                         f"gives r_min in {rnd['r_min_range']}, r_max in {rnd['r_max_range']}"))
    timings["thesis"] = time.perf_counter() - t0

    # ---- dynamic controllers -----------------------------------------------------
    thesis_sym = max([symmetric((d.get("r_min", 0), d.get("r_max", 0))) for d, _ in thesis_ctrls
                      if d.get("family") == "dynamic"] or [0.0])
    art["dynamic"] = {}
    lower = None
    for i, order in enumerate(sorted(o["orders"])):
        if o["time_budget"] and time.perf_counter() - t_all > o["time_budget"]:
            art["dynamic"][order] = {"skipped": "time budget"}
            continue
        t0 = time.perf_counter()
        init = [c for d, c in thesis_ctrls if isinstance(c, DynamicController) and c.order == order]
        if lower is not None:
            init.append(lower)
        elif st.success:
            init.append(StaticGain(st.K))
        res = design_dynamic(plant, order, starts=o["starts"] if i == 0 else o["starts_higher"], seed=o["seed"],
                             mode="symmetric" if o["symmetric"] else "asymmetric",
                             p_max=o["p_max"], ladder=tuple(o["ladder"]), r_cap=o["r_cap"],
                             max_rounds=o["max_rounds"], init_scale=o["init_scale"], initial=init,
                             executor=executor)
        timings[f"dynamic_order_{order}"] = time.perf_counter() - t0
        art["dynamic"][order] = {"success": res.success, "message": res.message,
                                 "starts": [{"value": s.value, "rounds": s.rounds, "history": list(s.history)}
                                            for s in res.starts]}
        say(f"[{problem.name}] dynamic order {order}: {res.symmetric_bound:.6f} "
            f"({timings[f'dynamic_order_{order}']:.1f} s)")
        if not res.success:
            continue
        lower = res.controller
        limit = order_limit(plant, order).bound if plant.m == 1 else None
        art["dynamic"][order]["upper_bound_lp"] = limit
        rec = design_record(plant, res.controller, family="dynamic", source="synth", sim_delta=o["sim_delta"],
                            method="CasADi/IPOPT, Lienard-Chipart at sampled r + Lemma 2.1 cutting points",
                            seconds=timings[f"dynamic_order_{order}"], p_max=o["p_max"],
                            order_upper_bound=limit)
        if rec is None:
            continue
        if limit is not None and rec["symmetric_bound"] > limit * (1 + 1e-9):
            raise AssertionError(  # two independent computations contradict each other: a bug, fail loudly
                f"{problem.name}: verified order-{order} bound {rec['symmetric_bound']} exceeds the LP limit {limit}")
        designs.append(rec)
        rows.append(_row(f"dynamic order {order} symmetric bound", thesis_sym or None, rec["symmetric_bound"],
                         _status(thesis_sym, rec["symmetric_bound"]) if thesis_sym else "differs",
                         f"Lemma 2.1 ({_end(rec['r_min'], -1)}, {_end(rec['r_max'], 1)}); "
                         f"max |entry| {rec['max_abs_entry']:.4g}; "
                         f"simulation check passed: {rec['sim_check']['passed']}; "
                         f"no order-{order} controller can exceed "
                         f"{'n/a' if limit is None else format(limit, '.6g')} "
                         f"(LP on closed-loop coefficient positivity at r = +-R)"))
    timings["total"] = time.perf_counter() - t_all
    return ExampleResult(name=problem.name, designs=designs, comparisons=jsonable(rows), artifacts=art,
                         timings=timings, problem=problem)
