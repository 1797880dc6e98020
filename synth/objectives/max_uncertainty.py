"""Objective ``max-uncertainty``: the largest tolerable interval of ``r`` in ``(A + r dA, B + r dB)``.

Search: for ``kind = "uncertain"``, :func:`synth.design.uncertain.search.design_max_uncertainty`
(best static gain, quadratic-stability LMI gain, dynamic orders; the chapter-2
runner dispatches to it); on a ``kind = "delay"`` plant with ``dA``/``dB``, no
delay and state feedback, :func:`synth.design.uncertain.tolerable.maximize_tolerable_bound`
at the structure's order (output feedback or fixed entries: from the ``stabilize``
design, :func:`_output_search`); every design certified by Lemma 2.1
(:func:`synth.verify.certify.certify_interval`).  Judge: the verified design
with the largest symmetric bound ``R``; met iff ``r_min < 0 < r_max`` (the
nominal loop is stable and some uncertainty is tolerated); marginal when
``R`` reached the search cap ``r_cap`` (the supremum may be larger) or is
below :data:`~.base.MARGINAL_TOL`; not met without a verified design.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidValueError
from ..problems.gain_cap import given_cap
from .base import MARGINAL, MARGINAL_TOL, MET, NOT_MET, Objective, Outcome, uncertified_reason
from .._rounding import bound_text

__all__ = ["MaxUncertainty", "ROLES", "R_CAP"]

#: the chapter-2 runner's roles that are designs of this objective
ROLES = ("best-static", "dynamic")
#: The largest half-width the searches of a ``kind = "delay"`` file seek (it has no ``r_cap`` option):
#: a certified ``R`` at or above it is ``marginal`` (the supremum may be larger).
R_CAP = 100.0


def _end(x) -> float:
    return math.inf if x is None else float(x)


class MaxUncertainty(Objective):
    name = "max-uncertainty"
    criterion = "a certified tolerable interval r_min < 0 < r_max (Lemma 2.1), its half-width R maximized"
    kinds = ("uncertain", "delay")

    def search(self, problem, opts, structure, *, starts=(), executor=None, say=None):
        if problem.kind == "uncertain":  # the chapter-2 search: static, quadratic LMI, dynamic orders
            from ..design.uncertain.search import design_max_uncertainty

            records, art, timings = design_max_uncertainty(problem, opts, starts=starts, executor=executor,
                                                           say=say)
            return records, {**art, "timings": timings}
        from ..design.uncertain.records import design_record
        from ..design.uncertain.tolerable import maximize_tolerable_bound
        from ..systems import UncertainPlant

        p = problem.plant
        if p.tau_a or p.tau_s or p.state_delays:
            raise InvalidValueError(f"synthesis.objective = 'max-uncertainty' needs a delay-free plant (Lemma 2.1 "
                                    f"is a matrix test); got delays.tau_a = {p.tau_a:g}, delays.tau_s = {p.tau_s:g}, "
                                    f"{len(p.state_delays)} state delay term(s) in [plant]; for an uncertainty "
                                    "with delays use objective = 'max-robust-region' (every delay in [0, tau_bar])")
        if not p.uncertain:
            raise InvalidValueError("synthesis.objective = 'max-uncertainty' needs an uncertainty direction: "
                                    "[plant] dA or dB (nonzero)")
        if structure.kind == "artificial-delay":
            raise InvalidValueError("synthesis.structure: max-uncertainty takes 'static' or 'dynamic'; "
                                    "got 'artificial-delay'")
        if not p.state_feedback or structure.fixed:
            return _output_search(problem, opts, structure)
        order = structure.controller_order(p)
        cap = given_cap(problem)
        box = {} if cap is None else {"k_max": cap, "p_max": cap,
                                      "ladder": tuple(b for b in (10.0, 100.0) if b < cap)}
        res = maximize_tolerable_bound(UncertainPlant(p.A, p.B, p.dA, p.dB), order, seed=opts.get("seed", 0),
                                       r_cap=R_CAP, **box)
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
            return Outcome(self.name, NOT_MET, f"certified interval ({bound_text(lo, 'up')}, {bound_text(hi, 'down')}) does not contain r = 0")
        cap = float(opts.get("r_cap", R_CAP))  # a delay-kind file has no r_cap: its searches stop at R_CAP
        if R >= cap:
            return Outcome(self.name, MARGINAL, f"certified |r| < {bound_text(R, 'down')} reached the search cap r_cap = {cap:g}; "
                                                "the supremum may be larger")
        if R < MARGINAL_TOL:
            return Outcome(self.name, MARGINAL, f"certified |r| < {R:.3g}: practically no uncertainty is tolerated")
        return Outcome(self.name, MET, f"certified tolerable interval ({bound_text(lo, 'up')}, {bound_text(hi, 'down')}), "
                                       f"|r| < {bound_text(R, 'down')} "
                                       f"({rec.info.get('role')}, order {rec.controller.get('order', 0)})")


def _output_search(problem, opts, structure):
    """Output feedback (``C != I``) or fixed entries: :func:`~synth.design.uncertain.output_tolerable.
    maximize_output_tolerable_bound` from the stabilize objective's design, certified by Lemma 2.1 on the loop."""
    from ..design.uncertain.output_tolerable import maximize_output_tolerable_bound
    from ..design.uncertain.records import design_record
    from ..systems import UncertainPlant
    from .stabilize import design_stabilize

    p = problem.plant
    up = UncertainPlant(p.A, p.B, p.dA, p.dB)
    recs, _ = design_stabilize(problem, {**opts, "decay": 0.0}, structure)
    art = {"max_uncertainty": {"start": "stabilize objective's design", "start_verified": bool(recs and recs[0].verified)}}
    if not recs or not recs[0].verified or recs[0].certificate.figures.get("stable") is not True:
        art["max_uncertainty"].update(status="failed", message="no stabilizing output-feedback start")
        return [], art
    from ..design.delay.loops import controller_of

    c0 = controller_of(recs[0].family, recs[0].controller, n=p.n, m=p.m)
    cap, seed = float(opts.get("r_cap", R_CAP)), opts.get("seed", 0)
    box = {} if given_cap(problem) is None else {"p_max": given_cap(problem)}  # the file's max_gain
    res = None
    if structure.kind == "dynamic" and structure.embed_static(p, np.zeros((p.m, p.p)), -1.0) is not None:
        # start from the best static output feedback with a decoupled controller state (Bc = 0): the loop's
        # interval is the static one, so the dynamic design is never worse than static
        from ..structure import Structure

        s = Structure("static")
        srecs, _ = design_stabilize(problem, {**opts, "decay": 0.0, "family": "static"}, s)
        if srecs and srecs[0].verified and srecs[0].certificate.figures.get("stable") is True:
            st = maximize_output_tolerable_bound(up, p.C, controller_of("static", srecs[0].controller, n=p.n, m=p.m),
                                                 s.mask(p), r_cap=cap, seed=seed, **box)
            if st.controller is not None:
                alpha = float(np.max(np.linalg.eigvals(p.A + p.B @ st.controller.K @ p.C).real))
                c0 = structure.embed_static(p, st.controller.K, alpha)
                art["max_uncertainty"].update(start="decoupled best static output feedback",
                                              static_bound=st.symmetric_bound)
    res = maximize_output_tolerable_bound(up, p.C, c0, structure.mask(p), r_cap=cap, seed=seed, **box)
    art["max_uncertainty"].update(status="found" if res.controller is not None else "failed", message=res.message)
    if res.controller is None:
        return [], art
    order = structure.controller_order(p)
    out = {"C": p.C.tolist(), "output_feedback": {k: np.asarray(v).tolist() for k, v in
                                                 (("K", res.controller.K),) if order == 0} if order == 0 else
           {k: getattr(res.controller, k).tolist() for k in ("Ac", "Bc", "Cc", "Dc")},
           "structure_text": structure.describe(p), "seconds": res.seconds, "evaluations": res.evaluations,
           "controller_form": "state form of the output-feedback controller (K C; Bc C, Dc C)"}
    rec = design_record(up, res.state_controller, family="static" if order == 0 else "dynamic", source="synth",
                        role="best-static" if order == 0 else "dynamic", info=out)
    return ([rec] if rec is not None else []), art
