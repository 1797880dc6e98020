"""Objective ``max-uncertainty``: the largest tolerable interval of ``r`` in ``(A + r dA, B + r dB)``.

Search: :func:`synth.design.uncertain.tolerable.maximize_tolerable_bound`
(the chapter-2 runner for ``kind = "uncertain"``; on a ``kind = "delay"``
plant with ``dA``/``dB``, no delay and state feedback, the same function at
the structure's order), certified by Lemma 2.1
(:func:`synth.verify.certify.certify_interval`).  Judge: the verified design
with the largest symmetric bound ``R``; met iff ``r_min < 0 < r_max`` (the
nominal loop is stable and some uncertainty is tolerated); marginal when
``R`` reached the search cap ``r_cap`` (the supremum may be larger) or is
below :data:`~.base.MARGINAL_TOL`; not met without a verified design.
"""

from __future__ import annotations

import math

from ..errors import InvalidValueError
from .base import MARGINAL, MARGINAL_TOL, MET, NOT_MET, Objective, Outcome, uncertified_reason

__all__ = ["MaxUncertainty", "ROLES"]

#: the chapter-2 runner's roles that are designs of this objective
ROLES = ("best-static", "dynamic")


def _end(x) -> float:
    return math.inf if x is None else float(x)


class MaxUncertainty(Objective):
    name = "max-uncertainty"
    criterion = "a certified tolerable interval r_min < 0 < r_max (Lemma 2.1), its half-width R maximized"
    kinds = ("uncertain", "delay")

    def search(self, problem, opts, structure):
        from ..design.uncertain.records import design_record
        from ..design.uncertain.tolerable import maximize_tolerable_bound
        from ..systems import UncertainPlant

        p = problem.plant
        if p.tau_a or p.tau_s or p.state_delays or not p.state_feedback:
            raise InvalidValueError("max-uncertainty on a delay plant needs zero delays and state feedback (C = I); "
                                    "use kind = 'uncertain' or drop the delays")
        if not p.uncertain:
            raise InvalidValueError("max-uncertainty needs an uncertainty direction: [plant] dA or dB")
        if structure.kind == "artificial-delay" or structure.fixed:
            raise InvalidValueError("max-uncertainty takes a static or dynamic structure with every entry free")
        order = structure.controller_order(p)
        res = maximize_tolerable_bound(UncertainPlant(p.A, p.B, p.dA, p.dB), order, seed=opts.get("seed", 0))
        if res.controller is None:
            return [], {"max_uncertainty": {"status": res.status.value, "message": res.message}}
        rec = design_record(UncertainPlant(p.A, p.B, p.dA, p.dB), res.controller,
                            family="static" if order == 0 else "dynamic", source="synth",
                            role="best-static" if order == 0 else "dynamic",
                            certified=((res.r_min, res.r_max), res.certificate), info={"seconds": res.seconds})
        return ([rec] if rec is not None else []), {"max_uncertainty": {"status": res.status.value,
                                                                        "message": res.message}}

    def judge(self, records, opts, artifacts) -> Outcome:
        recs = [r for r in records if r.source == "synth" and r.info.get("role") in ROLES]
        if not recs:
            return Outcome(self.name, NOT_MET, "no design: no controller of the structure stabilizes the nominal plant")
        ok = [r for r in recs if r.verified]
        if not ok:
            c = recs[0].certificate
            why = uncertified_reason(c)
            return Outcome(self.name, NOT_MET, f"no tolerable interval is certified ({why})")
        rec = max(ok, key=lambda r: min(-_end(r.values.get("r_min")) if r.values.get("r_min") is not None
                                        else math.inf, _end(r.values.get("r_max"))))
        lo = -math.inf if rec.values.get("r_min") is None else float(rec.values["r_min"])
        hi = _end(rec.values.get("r_max"))
        R = min(-lo, hi)
        if not (lo < 0 < hi):
            return Outcome(self.name, NOT_MET, f"certified interval ({lo:.6g}, {hi:.6g}) does not contain r = 0")
        cap = float(opts.get("r_cap", math.inf))
        if R >= cap:
            return Outcome(self.name, MARGINAL, f"certified |r| < {R:.6g} reached the search cap r_cap = {cap:g}; "
                                                "the supremum may be larger")
        if R < MARGINAL_TOL:
            return Outcome(self.name, MARGINAL, f"certified |r| < {R:.3g}: practically no uncertainty is tolerated")
        return Outcome(self.name, MET, f"certified tolerable interval ({lo:.6g}, {hi:.6g}), |r| < {R:.6g} "
                                       f"({rec.info.get('role')}, order {rec.controller.get('order', 0)})")
