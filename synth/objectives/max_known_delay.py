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

from .base import MARGINAL, MET, NOT_MET, Objective, Outcome
from ._start import start_for

__all__ = ["MaxKnownDelay"]


class MaxKnownDelay(Objective):
    name = "max-known-delay"
    criterion = ("a certified stabilizing design at the largest delay tau_max > 0 found along `ray`, "
                 "the search bracket closed (notion i: stabilizable at a known delay)")

    def search(self, problem, opts, structure):
        from ..design.delay import stages

        c0, start = start_for(problem, opts, structure)
        recs, art = stages.max_known_delay(problem, opts, c0)
        arts = {"max_delay": art}
        if opts.get("robust_decay", 0.0) > 0:  # the same search again, requiring abscissa < -robust_decay
            more, arts["max_delay_robust"] = stages.max_known_delay(problem, opts, c0, decay=opts["robust_decay"])
            recs = recs + more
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
            why = "no certificate" if c is None else f"{c.status.value}: {c.message}"
            return Outcome(self.name, NOT_MET, f"the design at the largest delay found is not certified ({why})")
        rec = max(ok, key=lambda r: r.values["tau_max"])
        t, status = float(rec.values["tau_max"]), rec.info.get("search_status", "")
        if t <= 0:
            return Outcome(self.name, NOT_MET, f"tau_max = {t:g}: no positive delay is stabilized")
        if status == "not_bracketed":
            return Outcome(self.name, MARGINAL, f"still stabilizable at t_upper = {t:.6g} (certified); the maximal "
                                                "delay lies beyond: raise synthesis.t_upper")
        if status != "converged":
            return Outcome(self.name, NOT_MET, f"certified design at t = {t:.6g}, but the search ended with "
                                               f"{status!r} before the bracket closed")
        return Outcome(self.name, MET, f"certified stabilizing design at ray parameter t = {t:.6g} "
                                       f"(delays {rec.controller.get('tau_a'):.6g}, {rec.controller.get('tau_s'):.6g}); "
                                       f"search fails at {rec.info.get('t_fail', float('nan')):.6g}")
