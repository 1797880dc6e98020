"""Objective ``min-hinf``: the smallest certified closed-loop H-infinity norm from ``w`` to ``z``.

Search: :func:`synth.design.hinf.minimize_hinf` for ``synthesis.method`` and each
of ``compare_methods`` from the same start (problem kind ``"hinf"``); the norm of
every record is the one :func:`synth.verify.hinf.hinf_norm` certified, never the
optimizer's.  Judged on the best certified record:

* ``not met``: no record whose certificate (closed loop stable with the required
  decay, proven by root counts; norm bracketed within ``hinf_rtol``) is certified;
* ``marginal``: certified, but the norm is not below the start's certified norm
  (the search did not improve on the start);
* ``met``: certified, and below the start's norm (or the start had no finite
  certified norm: it lacked the decay).
"""

from __future__ import annotations

import math

from .base import MARGINAL, MET, NOT_MET, Objective, Outcome, best_record, uncertified_reason
from .._rounding import bound_text

__all__ = ["MinHinf"]


class MinHinf(Objective):
    name = "min-hinf"
    criterion = ("certified H-infinity norm of a closed loop certified stable with abscissa <= -decay; "
                 "met when certified and below the start's norm")
    kinds = ("hinf",)

    def search(self, problem, opts, structure):
        from ..design.hinf.records import designs

        records, timings = designs(problem)
        return records, {"timings": timings}

    def judge(self, records, opts, artifacts) -> Outcome:
        best = best_record(records, "hinf_norm")
        if best is None:
            return Outcome(self.name, NOT_MET, "the search returned no design")
        cert = best.certificate
        if cert is None or not cert.certified or best.values.get("hinf_norm") is None:
            why = uncertified_reason(cert)
            return Outcome(self.name, NOT_MET, f"no design with a certified norm ({why})")
        norm, start = float(best.values["hinf_norm"]), best.values.get("hinf_norm_start")
        if start is not None and math.isfinite(start) and not norm < start:
            return Outcome(self.name, MARGINAL, f"certified norm {bound_text(norm, 'up')} is not below the start's {bound_text(start, 'up')}")
        gain = f" (start {bound_text(start, 'up')})" if start is not None else " (the start lacked the decay)"
        return Outcome(self.name, MET, f"certified H-infinity norm {bound_text(norm, 'up')}{gain}, stable with decay "
                                       f"{float(opts.get('decay', 0.0)):g}")
