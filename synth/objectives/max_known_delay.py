"""Objective ``max-known-delay``: the largest delay along ``ray`` at which the structure stabilizes (notion i).

Search: :func:`synth.design.delay.stages.max_known_delay` (growth + bracket
with the structure's free entries, gain-bound fallback); with
``robust_decay > 0`` once more requiring that decay, and the outcome judges
that second search.  Judge: the verified
record with the largest ``tau_max``; met iff its certificate is ``certified``
and stable, ``tau_max > 0`` and the bracket closed; marginal when the search
was still stabilizing at ``t_upper`` (the maximum lies beyond: a supremum
not reached); not met for an empty search (no stabilizing controller even at
the smallest delay tried), an uncertified design, or a search out of steps.
"""

from __future__ import annotations

import math

import numpy as np

from ..problems.gain_cap import within
from .base import MARGINAL, MET, NOT_MET, Objective, Outcome, uncertified_reason
from ._start import start_for
from .._rounding import bound_text

__all__ = ["MaxKnownDelay"]


class MaxKnownDelay(Objective):
    name = "max-known-delay"
    criterion = ("a certified stabilizing design at the largest delay tau_max > 0 found along `ray`, "
                 "the search bracket closed (notion i: stabilizable at a known delay)")

    def search(self, problem, opts, structure):
        from ..design.delay import stages

        static = None
        if (structure.kind == "dynamic" and not opts.get("start_gains")
                and structure.embed_static(problem.plant, np.zeros((problem.plant.m, problem.plant.p)), -1.0)
                is not None):
            static = _static_search(problem, opts)
        if static is not None:  # start at the static maximum, from the static design with a decoupled state
            c0, start = _embedded(problem, structure, static)
            opts = {**opts, "t_start": min(max(static.values["tau_max"], opts["t_start"]), opts["t_upper"])}
        else:
            c0, start = start_for(problem, opts, structure)
        recs, art = stages.max_known_delay(problem, opts, c0)
        arts = {"max_delay": art}
        if opts.get("robust_decay", 0.0) > 0:  # the same search again, requiring abscissa < -robust_decay
            more, arts["max_delay_robust"] = stages.max_known_delay(problem, opts, c0, decay=opts["robust_decay"])
            recs = recs + more
        if static is not None and not _reaches(recs, static.values["tau_max"]):
            recs = recs + [_kept(problem, opts, structure, static, c0)]
        for r in recs:
            r.info.update(start)
        return recs, arts

    def judge(self, records, opts, artifacts) -> Outcome:
        decay = float(opts.get("robust_decay", 0.0))
        art = (artifacts or {}).get("max_delay_robust" if decay > 0 else "max_delay", {})
        searches = art.get("searches", [])
        records = [r for r in records if float(r.info.get("required_decay", 0.0)) == decay]
        if not records:
            status = searches[-1]["status"] if searches else "no search ran"
            return Outcome(self.name, NOT_MET, f"the search found no stabilizing controller (status {status}: "
                                               "not even at the smallest delay tried)")
        ok = [r for r in records if r.verified and r.certificate.figures.get("stable") is not False
              and r.values.get("tau_max") is not None and math.isfinite(r.values["tau_max"])]
        if not ok:
            c = records[0].certificate
            why = uncertified_reason(c)
            return Outcome(self.name, NOT_MET, f"the design at the largest delay found is not certified ({why})")
        rec = max(ok, key=lambda r: r.values["tau_max"])
        t, status = float(rec.values["tau_max"]), rec.info.get("search_status", "")
        if t <= 0:
            return Outcome(self.name, NOT_MET, f"tau_max = {t:g}: no positive delay is stabilized")
        if status == "not_bracketed":
            return Outcome(self.name, MARGINAL, f"still stabilizable at t_upper = {bound_text(t, 'down')} (certified); the maximal "
                                                "delay lies beyond: raise synthesis.t_upper")
        if status != "converged":
            return Outcome(self.name, NOT_MET, f"certified design at t = {bound_text(t, 'down')}, but the search ended with "
                                               f"{status!r} before the bracket closed")
        return Outcome(self.name, MET, f"certified stabilizing design at ray parameter t = {bound_text(t, 'down')} "
                                       f"(delays {bound_text(rec.controller.get('tau_a'), 'down')}, "
                                       f"{bound_text(rec.controller.get('tau_s'), 'down')}); "
                                       f"search fails at {rec.info.get('t_fail', float('nan')):.6g}")


def _static_search(problem, opts):
    """The certified static max-known-delay record (decay 0), or None."""
    from ..design.delay import stages
    from ..structure import Structure

    so = {**opts, "family": "static", "fixed": {}, "start_gains": []}
    recs, _ = stages.max_known_delay(problem, so, Structure("static").start(problem.plant))
    ok = [r for r in recs if r.verified and r.values.get("tau_max") is not None and r.values["tau_max"] > 0]
    return max(ok, key=lambda r: r.values["tau_max"]) if ok else None


def _embedded(problem, structure, static):
    """The static design at its maximal delay with a decoupled controller state."""
    K = np.atleast_2d(np.asarray(static.controller["k"], dtype=float))
    c0 = within(problem, structure.embed_static(problem.plant, K, float(static.values["spectral_abscissa"])))
    return c0, {"start": "decoupled static max-known-delay design", "static_tau_max": static.values["tau_max"],
                "static_K": K.tolist()}


def _reaches(records, t: float) -> bool:
    return any(r.verified and r.values.get("tau_max") is not None and r.values["tau_max"] >= t for r in records
               if float(r.info.get("required_decay", 0.0)) == 0.0)


def _kept(problem, opts, structure, static, c0):
    """The decoupled static design at the static maximum, certified afresh (the dynamic search ended below it)."""
    from ..design.delay.loops import certify_design
    from ..design.delay.records import design_record

    ta, ts = static.controller["tau_a"], static.controller["tau_s"]
    cert = certify_design(problem.plant, c0, (ta, ts, 0.0))
    info = {k: static.info[k] for k in ("t_fail", "search_status", "ray_base", "ray_direction") if k in static.info}
    return design_record(problem.plant.with_delays(ta, ts), c0, family="dynamic", source="synth", certificate=cert,
                         s_max=opts["s_max"], tau_max=static.values["tau_max"], role="max-known-delay",
                         required_decay=0.0, method="decoupled static design kept (the dynamic search ended below it)",
                         **info)
