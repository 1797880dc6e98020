"""Objective ``max-robust-region``: the largest ``R`` with the loop stable for every ``|r| <= R`` and loop delay in ``[0, tau_bar]``.

Search: :func:`synth.design.robust_region.maximize_robust_region` on the
problem's uncertain delayed plant (``[plant] dA``/``dB`` and ``[delays]``; the
loop delay ``t`` is the total ``tau_a + tau_s``, split in the file's ratio) from
the structure's start controller, at ``synthesis.tau_bar`` with the required
decay ``synthesis.decay``.  Certificate:
:func:`synth.verify.certify_robust_region` on the whole box (stability at
interior points plus no root on the line ``Re s = -decay`` anywhere in it).

* ``not met``: no certified box (``R = 0`` or the certificate not certified);
* ``marginal``: a certified box, but with ``decay < MARGINAL_TOL`` (a root may sit
  practically on the axis inside the box: ask for ``synthesis.decay > 0``);
* ``met``: a certified box with ``R > 0`` and the required decay.
"""

from __future__ import annotations

from .base import MARGINAL, MARGINAL_TOL, MET, NOT_MET, Objective, Outcome, uncertified_reason
from .._rounding import bound_text

__all__ = ["MaxRobustRegion"]


class MaxRobustRegion(Objective):
    name = "max-robust-region"
    criterion = ("a certified R > 0: abscissa <= -decay for every |r| <= R and every loop delay in [0, tau_bar] "
                 "(branch and bound on the whole box, no grid)")

    def search(self, problem, opts, structure):
        from ..design.delay.records import controller_fields
        from ..design.delay.structure import start_controller
        from ..design.robust_region import DELAY_FREE_START_PMAX, delay_free_start, maximize_robust_region
        from ..problems.gain_cap import given_cap, within
        from ..records import DesignRecord

        plant = problem.plant
        c0 = start_controller(plant, opts["family"], order=opts["order"], biproper=opts["biproper"],
                              gains=opts["start_gains"] or None, fixed=opts["fixed"])
        kw = dict(tau_bar=float(opts["tau_bar"]), decay=float(opts["decay"]), size_max=float(opts["robust_R_max"]))
        cap = given_cap(problem)  # the file's max_gain bounds the search (and its starts)
        if cap is not None:
            c0, kw["max_gain"] = within(problem, c0), cap
        d = maximize_robust_region(plant, c0, **kw)
        if opts["family"] == "dynamic" and opts["biproper"] and not opts["fixed"]:
            # a second start: the delay-free design of this order at moderate gains (keep the better certified)
            # (several inputs / rank > 1: the sampled delay-free design from the start controller)
            box = {} if cap is None else {"p_max": min(cap, DELAY_FREE_START_PMAX)}
            c1 = delay_free_start(plant, opts["order"], start=c0, decay=kw["decay"], size_max=kw["size_max"], **box)
            d1 = None if c1 is None else maximize_robust_region(plant, within(problem, c1), **kw)
            if d1 is not None and d1.certified and (not d.certified or d1.R > d.R):
                d = d1
        rec = DesignRecord(opts["family"], "synth", controller_fields(d.controller),
                           {"robust_R": d.R if d.certificate is not None and d.certificate.certified else 0.0,
                            "tau_bar": d.tau_bar},
                           d.certificate, {"role": "max-robust-region", "decay": d.decay, "status": d.status.value,
                                           "evaluations": d.evaluations, "seconds": d.seconds,
                                           "message": d.message})
        return [rec], {"robust_region": {"R": d.R, "tau_bar": d.tau_bar, "decay": d.decay}}

    def judge(self, records, opts, artifacts) -> Outcome:
        if not records:
            return Outcome(self.name, NOT_MET, "the search returned no design")
        rec = records[0]
        c, R = rec.certificate, rec.values.get("robust_R")
        tb, decay = rec.values.get("tau_bar"), float(opts.get("decay", 0.0))
        if c is None or not c.certified or not R:
            why = uncertified_reason(c)
            return Outcome(self.name, NOT_MET, f"no certified box |r| <= R, t in [0, {tb:g}] with R > 0 ({why})")
        if decay < MARGINAL_TOL:
            return Outcome(self.name, MARGINAL, f"certified |r| <= {bound_text(R, 'down')} for every loop delay in [0, {tb:g}], "
                                                f"but with decay {decay:g} < {MARGINAL_TOL:g}: ask for "
                                                "synthesis.decay > 0")
        return Outcome(self.name, MET, f"certified |r| <= {bound_text(R, 'down')} for every loop delay in [0, {tb:g}], "
                                       f"abscissa <= -{decay:g} on the whole box")
