"""Objective ``stabilize``: a design with certified abscissa ``<= -decay`` at the problem's delays.

Search: the ``min-abscissa`` search (:func:`.min_abscissa.design_min_abscissa`);
met iff the certified abscissa is ``<= -decay`` (``synthesis.decay``, default
0: then ``< 0``); marginal within :data:`~.base.MARGINAL_TOL` of ``-decay``.
"""

from __future__ import annotations

from .base import Objective, Outcome, judge_abscissa
from .min_abscissa import design_min_abscissa

__all__ = ["Stabilize"]


class Stabilize(Objective):
    name = "stabilize"
    criterion = "certified spectral abscissa <= -decay (and < 0) at the problem's delays"

    def search(self, problem, opts, structure):
        return design_min_abscissa(problem, opts, structure)

    def judge(self, records, opts, artifacts) -> Outcome:
        return judge_abscissa(self.name, records[0] if records else None, float(opts.get("decay", 0.0)))
