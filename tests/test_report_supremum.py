"""The chapter-2 rows state the supremum over all LTI controllers beside the LP (necessary) bound."""

from __future__ import annotations

from synth import UncertainPlant
from synth.controllers import DynamicController
from synth.design.uncertain.facts import analysis_facts
from synth.design.uncertain.records import decay_interval, design_record
from synth.report import rows_uncertain

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
THESIS = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])


def test_order_row_names_the_supremum_and_the_lp_as_necessary():
    facts = analysis_facts(EX21, [1])
    rec = design_record(EX21, THESIS, family="dynamic", source="synth", role="dynamic",
                        info={"decay_bound": decay_interval(EX21, THESIS, 1e-3)})
    rows = rows_uncertain.rows({"ref": "Ex. 2.1"}, [rec], facts)
    sup = next(r for r in rows if r.item.startswith("supremum over all LTI controllers"))
    assert sup.synth == "1.82843" and sup.status == "result" and "not attained" in sup.evidence
    order = next(r for r in rows if r.item == "best certified dynamic controller of order 1")
    val = rec.values["symmetric_bound"]
    assert "necessary condition (LP on characteristic coefficients)" in order.evidence
    assert f"synth at {100 * val / facts['supremum']['all_lti']['value']:.2f} % of it" in order.evidence
    assert "with every eigenvalue <= -0.001 inside the interval" in order.evidence


def test_rank_two_plant_says_not_covered():
    p = UncertainPlant(A=[[0.5, 1.0], [0.0, -1.0]], B=[[1.0], [1.0]], dA=[[1.0, 0.0], [0.0, 1.0]])
    rows = rows_uncertain.rows({"ref": "x"}, [], analysis_facts(p, [1]))
    sup = next(r for r in rows if r.item.startswith("supremum over all LTI controllers"))
    assert "not covered" in sup.evidence and "rank > 1" in sup.evidence


def test_verdict_states_each_order_as_a_share_of_the_certified_supremum():
    from synth.report.verdict import _ch2

    dyn = {"family": "dynamic", "source": "synth", "role": "dynamic", "order": 1, "symmetric_bound": 1.5,
           "verified": True}
    sup = {"all_lti": {"value": 2.0, "certificate": {"status": "certified"}}}
    doc = {"examples": {"x": {"kind": "uncertain", "designs": [dyn], "facts": {"supremum": sup}}}}
    text = "\n".join(_ch2(doc))
    assert "1.5 at order 1 (75.00 % of the supremum)" in text and "supremum over all LTI controllers is 2" in text
    sup["all_lti"]["certificate"]["status"] = "inaccurate"   # an uncertified supremum is not a reference
    assert "% of the supremum" not in "\n".join(_ch2(doc))
