"""Objective ``max-delay-margin``: a controller stable for every loop delay in ``[0, margin]`` (notion ii).

Search: :func:`synth.design.delay.stages.max_delay_margin`
(:func:`synth.design.objectives.maximize_delay_margin`, certified by
:func:`synth.verify.margin_design.certify_margin_design`).  Met iff the
``delay-margin`` certificate is ``certified`` with a positive margin and the
achieved decay meets ``synthesis.decay``; marginal when the achieved decay is
within :data:`~.base.MARGINAL_TOL` of zero (a root parked near ``s = 0``:
the supremum is approached, not attained).
"""

from __future__ import annotations

from .base import MARGINAL, MARGINAL_TOL, MET, NOT_MET, Objective, Outcome, uncertified_reason
from ..verify.delay_bound import bound_source
from .._rounding import bound_text

__all__ = ["MaxDelayMargin", "bound_phrase"]


class MaxDelayMargin(Objective):
    name = "max-delay-margin"
    criterion = ("a certified delay margin > 0 (stable for every loop delay in [0, margin]) with the required "
                 "decay on [0, (1 - margin_frac) margin]")

    def search(self, problem, opts, structure):
        from ..design.delay import stages

        recs, art = stages.max_delay_margin(problem, opts, structure)
        return recs, {"delay_margin": art}

    def judge(self, records, opts, artifacts) -> Outcome:
        if not records:
            return Outcome(self.name, NOT_MET, "the search returned no design")
        rec = records[0]
        c, dm = rec.certificate, rec.values.get("delay_margin")
        if c is None or not c.certified or dm is None:
            why = uncertified_reason(c)
            return Outcome(self.name, NOT_MET, f"the delay margin is not certified ({why})")
        if not dm > 0:
            return Outcome(self.name, NOT_MET, f"certified delay margin {dm:g}: unstable at zero delay")
        need, got = float(opts.get("decay", 0.0)), rec.info.get("decay_achieved")
        if got is None or got < need:
            return Outcome(self.name, NOT_MET, f"certified margin {bound_text(dm, 'down')}, but the achieved decay {got} is below "
                                               f"the required {need:g}")
        if got < MARGINAL_TOL:
            return Outcome(self.name, MARGINAL, f"certified margin {bound_text(dm, 'down')}, but the achieved decay {got:.3g} < "
                                                f"{MARGINAL_TOL:g}: a root is parked near the imaginary axis; "
                                                "ask for synthesis.decay > 0")
        return Outcome(self.name, MET, f"certified delay margin {bound_text(dm, 'down')} (total loop delay){bound_phrase(rec.info)}, "
                                       f"decay {got:.3g} >= {need:g}")


def bound_phrase(info) -> str:
    """`` = x % of the <supremum|upper bound> over all LTI controllers v`` or ``; no bound applies: why``.

    Examples
    --------
    >>> bound_phrase({"delay_margin_bound": {"applies": True, "value": 2.0, "tight": True, "label": "supremum "
    ...               "over all LTI controllers"}, "percent_of_bound": 86.74})
    ' = 86.7 % of the supremum over all LTI controllers 2 (Middleton & Miller 2007)'
    >>> bound_phrase({"delay_margin_bound": {"applies": True, "value": 1.0, "tight": False, "label": "upper "
    ...               "bound over all LTI controllers"}, "percent_of_bound": 32.0})
    ' = 32.0 % of the upper bound over all LTI controllers 1 (2/a over the largest real unstable pole a)'
    """
    b = (info or {}).get("delay_margin_bound")
    if not b:
        return ""
    if not b.get("applies"):
        return f"; no bound over all LTI controllers applies ({b.get('reason')})"
    if b.get("value") == "inf":
        return "; open-loop stable: no finite bound"
    pct = info.get("percent_of_bound")
    why = bound_source(b)
    return (f" = {pct:.1f} % of the {b['label']} {b['value']:.6g} ({why})" if pct is not None
            else f"; {b['label']} {b['value']:.6g} ({why})")
