"""The one status policy (synth.report.compare) on hand-made records, facts and [thesis] tables."""

from __future__ import annotations

import math

import pytest

from synth.records import DesignRecord
from synth.report.claims import compare
from synth.report.compare import MARGINAL_DECAY, Comparison, round_agrees, unit
from synth.verify.certificate import Certificate, Status


def cert(value, status=Status.CERTIFIED, kind="delay-loop"):
    return Certificate(kind, status, value, "hand-made", {"stable": value is not None and value < 0})


def delay_rec(role, tau_max=None, alpha=-0.1, status=Status.CERTIFIED, **info):
    ctrl = {"a": 2.0, "b": 1.0, "a_c": -6.97, "b_c": -13.9, "tau_a": 0.348, "tau_s": tau_max or 0.5, "tau_c": 0.5}
    vals = {"spectral_abscissa": alpha}
    if tau_max is not None:
        vals["tau_max"] = tau_max
    return DesignRecord("artificial-delay", "synth" if role != "thesis-printed" else "thesis", ctrl, vals,
                        cert(alpha, status), {"role": role, **info})


def by_item(rows, text):
    got = [r for r in rows if text in r.item]
    assert got, [r.item for r in rows]
    return got


def test_printed_digits_rule():
    assert unit(0.3565) == pytest.approx(1e-4) and unit(40) == 10.0 and unit(0.2) == pytest.approx(0.1)
    assert round_agrees(0.2036, 0.2) and not round_agrees(0.1425, 0.15) and round_agrees(1.17093, 1.1709)
    assert not round_agrees(0.9974, 1.0, decimals=3)


def test_no_thesis_table_gives_no_rows():
    assert compare("delay", {}, [delay_rec("min-abscissa")]) == []
    assert compare("uncertain", None, []) == []


def test_beaten_only_with_the_decay_requirement():
    th = {"max_delay": 0.724}
    main = delay_rec("max-known-delay", 0.8452, alpha=-5e-7, t_fail=0.8453)
    low = delay_rec("max-known-delay", 0.639, alpha=-0.0100, t_fail=0.6391, required_decay=MARGINAL_DECAY)
    row = by_item(compare("delay", th, [main, low]), "largest delay along the ray")[0]
    assert row.status == "differs" and row.marginal and "not beaten with a decay requirement" in row.evidence
    high = delay_rec("max-known-delay", 0.80, alpha=-0.0100, t_fail=0.8001, required_decay=MARGINAL_DECAY)
    row = by_item(compare("delay", th, [main, high]), "largest delay along the ray")[0]
    assert row.status == "beaten" and not row.marginal
    # a claim inside the certified bracket is reproduced, above it differs
    inside = delay_rec("max-known-delay", 0.35653, t_fail=0.35661)
    assert by_item(compare("delay", {"max_delay": 0.3565}, [inside]), "along the ray")[0].status == "reproduced"
    assert by_item(compare("delay", {"max_delay": 0.45}, [inside]), "along the ray")[0].status == "differs"


def test_status_needs_a_certified_record():
    th = {"max_delay": 0.3565}
    for status in (Status.INACCURATE, Status.FAILED):
        rec = delay_rec("max-known-delay", 0.35653, t_fail=0.35661, status=status)
        assert by_item(compare("delay", th, [rec]), "along the ray")[0].status == status.value
    bare = DesignRecord("static", "synth", {"a": 2.0}, {"tau_max": 0.3565}, None,
                        {"role": "max-known-delay", "t_fail": 0.3566})
    assert by_item(compare("delay", th, [bare]), "along the ray")[0].status == "uncertified"


def test_printed_gains_unstable_is_an_erratum_and_marginal_is_named():
    th = {"designs": [{"reading": "as printed"}, {"reading": "swapped"}]}
    rows = compare("delay", th, [delay_rec("thesis-printed", alpha=2.27, reading="as printed"),
                                 delay_rec("thesis-printed", alpha=-3.8e-4, reading="swapped")])
    printed, swapped = by_item(rows, "as printed")[0], by_item(rows, "swapped")[0]
    assert printed.status == "erratum" and not printed.marginal
    assert swapped.status == "reproduced" and swapped.marginal and swapped.label == "reproduced (marginal)"


def test_stated_totals_must_add_up():
    rows = compare("delay", {"tau_total_text": 1.0640, "tau_total_caption": 1.0720}, [],
                   delays={"tau_a": 0.348, "tau_s": 0.724})
    assert [r.status for r in rows] == ["erratum", "reproduced"]


def test_sweep_point_rounding_and_tau_total_label():
    def point(value, tau, fail, family="static"):
        return DesignRecord(family, "synth", {"a": value, "b": 1.0, "tau_a": tau, "tau_s": tau, "tau_c": 0.0},
                            {"tau_max": tau, "spectral_abscissa": -1e-3}, cert(-1e-3),
                            {"role": "max-known-delay", "sweep": "fig3_10", "sweep_value": value, "t_fail": fail})
    pts = {"fig3_10": [point(3.5, 0.14247, 0.14320), point(1.0, 0.71284, 0.71346, "artificial-delay")]}
    th = {"sweep_points": [{"family": "static", "variable": "a", "value": 3.5, "tau_max": 0.15},
                           {"family": "artificial-delay", "variable": "a", "value": 1.0, "tau_max": 0.7130,
                            "quantity": "tau_total"}]}
    rows = compare("delay", th, [], pts)
    assert rows[0].status == "differs"  # 0.1425 does not round to "near 0.15"
    assert rows[1].status == "erratum" and "per-delay" in rows[1].evidence


def test_fig3_14_peak_under_both_readings():
    def point(tc, hi, first):
        return DesignRecord("artificial-delay", "synth", {"tau_a": hi, "tau_s": 0.25, "tau_c": tc},
                            {"tau_max": hi, "spectral_abscissa": -1e-3}, cert(-1e-3),
                            {"role": "max-known-delay", "sweep_value": tc, "windows": [[0.05, first, first + 1e-3],
                                                                                        [first + 0.1, hi, hi + 1e-3]]})
    pts = [point(0.4, 0.50, 0.50), point(0.49, 0.59, 0.59), point(0.6, 0.70, 0.30), point(0.7, 0.80, 0.20)]
    rows = compare("delay", {"fig3_14_peak_tau_c": 0.49}, [], {"fig3_14": pts})
    # one claim, one row: the reading the thesis used (its procedure); the windows reading is evidence
    (procedure,) = rows
    assert procedure.status == "reproduced" and procedure.synth_value == 0.49
    assert "the other reading (windows reading" in procedure.evidence and "peaks at τc = 0.7" in procedure.evidence


def _unc(role, r_min, r_max, order=0, status=Status.CERTIFIED, **info):
    fam = "dynamic" if role in ("dynamic", "thesis-printed") else ("quadratic" if role == "quadratic" else "static")
    return DesignRecord(fam, "thesis" if role == "thesis-printed" else "synth", {"order": order, "Dc": [[1.0]]},
                        {"r_min": r_min, "r_max": r_max, "symmetric_bound": min(-r_min, r_max)},
                        Certificate("uncertain-interval", status, min(-r_min, r_max), "hand-made"),
                        {"role": role, **info})


def test_chapter2_like_with_like_and_errata():
    th = {"static_limit": 1.0, "algorithm21_applies": True, "static_test_points": [0.0, 1.0, 1.1],
          "figures": ["Fig. 2.1", "Fig. 2.2"], "dynamic_test_points": [1.11],
          "designs": [{"family": "dynamic", "order": 1, "equation": "(2.32)", "r_min": -21.3666, "r_max": 1.6698}]}
    recs = [_unc("best-static", -1.0, 1.0), _unc("quadratic", -0.9974, 0.9974),
            _unc("thesis-printed", -math.inf, 0.2408, 1, equation="(2.32)"),
            _unc("dynamic", -1.70, 1.6953, 1), _unc("dynamic", -1.70, 1.6953, 2)]
    # the runner's fact shapes (synth.design.uncertain.facts): Example 2.1's coefficients
    facts = {"algorithm21": {"applies": False, "applies_except_a4": True,
                             "conditions": {"1_trace_eq_det": True, "2_a4_eq_1": False},
                             "coefficients": {"a1": 1.0, "a2": -1.0, "a3": 1.0, "a4": 2.0, "b1": -1.0, "b2": -2.0}},
             "remark21_bound": {"value": 1.0}, "static_limit": {"supremum": 1.0, "exact": True},
             "order_limits": {"1": 3.0, "2": 5.0}}
    rows = compare("uncertain", th, recs, facts=facts)
    status = {r.item: r.status for r in rows}
    assert status["Algorithm 2.1 (method of contradiction) applies"] == "erratum"
    remark = by_item(rows, "Remark 2.1")[0]
    assert remark.status == "erratum" and remark.synth_value == -1.0  # the printed formula, signed
    assert status["static feedback: largest symmetric bound |r| < R"] == "reproduced"
    quad = by_item(rows, "quadratic")[0]
    assert quad.status == "result" and quad.thesis_value is None  # the thesis ran no LMI
    assert status["printed controller (2.32): Lemma 2.1 interval"] == "erratum"
    end = by_item(rows, "at r = 1")[0]
    # r = 1 is the interval end of synth's gain, and the thesis's gain is not printed: neither confirmed nor refuted
    assert end.marginal and end.status == "not proven" and "not like with like" in end.evidence
    assert by_item(rows, "at r = 0")[0].status == "reproduced"   # a static gain stable at r = 0 exists
    assert by_item(rows, "(2.32) at r = 1.11")[0].status == "erratum"
    assert status["best certified dynamic controller of order 1"] == "beaten"
    assert status["best certified dynamic controller of order 2"] == "result"  # not compared with order 1
    assert by_item(rows, "Algorithm 2.1")[0].erratum   # one erratum line


def test_chapter2_decay_gate_typo_reading_and_padding():
    th = {"algorithm21_applies": True, "static_limit": 1.0, "static_test_points": [0.0, 1.1],
          "designs": [{"family": "dynamic", "order": 1, "equation": "(2.25)", "r_min": -1.1709, "r_max": 1.2655}]}
    dyn = lambda order, Ac, Bc, Cc, sym, **kw: DesignRecord(
        "dynamic", "synth", {"order": order, "Ac": Ac, "Bc": Bc, "Cc": Cc, "Dc": [[1.0, 2.0]]},
        {"r_min": -sym, "r_max": sym, "symmetric_bound": sym}, Certificate("uncertain-interval", Status.CERTIFIED,
                                                                           sym, "hand-made"), {"role": "dynamic", **kw})
    one = dyn(1, [[-3.0]], [[1.0, 2.0]], [[4.0]], 1.79, abscissa_r0=-0.04, decay_interval=[-1.85, 1.1008])
    two = dyn(2, [[-3.0, 0.0], [0.0, -1.0]], [[1.0, 2.0], [0.0, 0.0]], [[4.0, 0.0]], 1.79, abscissa_r0=-0.04,
              decay_interval=[-1.85, 1.1008])
    facts = {"algorithm21": {"applies": False, "applies_except_a4": True, "applies_typo_reading": True,
                             "conditions": {"2_a4_eq_1": False, "2_a1_eq_1": True},
                             "coefficients": {"a1": 1.0, "a2": -1.0, "a3": 1.0, "a4": 3.0, "b1": 1.0, "b2": 2.0}},
             "static_limit": {"supremum": 1.0, "exact": False}}
    static = _unc("best-static", -1.0, 1.0, abscissa_r0=-2.8e-7, decay_interval=None)
    rows = compare("uncertain", th, [static, one, two], facts=facts)
    alg = by_item(rows, "Algorithm 2.1")[0]
    assert alg.status == "reproduced" and "typo for a1 = +1" in alg.evidence
    # beaten at bare stability (1.79 > 1.1709) but not with abscissa <= -0.01 (1.1008): differs, marginal
    o1 = by_item(rows, "order 1")[0]
    assert o1.status == "differs" and o1.marginal and "not called beaten" in o1.evidence
    o2 = by_item(rows, "order 2")[0]
    assert "(the order-1 design, padded)" in o2.synth and "padded with 1 state(s)" in o2.evidence
    # an impossibility claim without a proof (inexact LP) is not proven; the static gain barely decays
    lim = by_item(rows, "static feedback")[0]
    assert lim.status == "not proven" and lim.marginal
    p0 = by_item(rows, "at r = 0")[0]
    assert p0.status == "reproduced" and p0.marginal   # outside its decay-rate interval: stable only just


def test_comparison_json_round_trip_with_infinity():
    c = Comparison("x", "y", "1", "∞", "differs", "e", synth_value=math.inf)
    d = c.to_json()
    assert d["synth_value"] is None and d["synth_value_infinite"] == 1
    assert Comparison.from_json(d) == c
    with pytest.raises(ValueError, match="status must be one of"):
        Comparison("x", "y", "1", "2", "better", "e")


def test_a_test_point_at_an_interval_end_is_never_reproduced():
    th = {"static_test_points": [-1.0, 1.5], "figures": ["Fig. 2.1"]}   # the text: all stable but the last
    row = compare("uncertain", th, [_unc("best-static", -1.0, 1.0)])[0]
    assert row.marginal and row.status == "not proven" and "end" in row.evidence


def test_coverage_names_every_thesis_figure_example_algorithm_and_remark():
    import re

    from synth.report.coverage import COVERAGE

    text = " ".join(item for item, _, _ in COVERAGE)
    figs = {f"2.{i}" for i in range(1, 7)} | {f"3.{i}" for i in range(1, 17)}
    named = set(re.findall(r"\b[23]\.\d+\b", text))
    for lo, hi in re.findall(r"([23]\.\d+)-([23]\.\d+)", text):  # ranges such as 3.4-3.6
        named |= {f"{lo.split('.')[0]}.{i}" for i in range(int(lo.split(".")[1]), int(hi.split(".")[1]) + 1)}
    assert figs <= named, sorted(figs - named)
    for thing in ["Example 2.1", "Example 2.2", "Example 2.3", "Example 3.1", "Example 3.2", "Example 3.3",
                  "Example 3.4", "Example 3.6", "Algorithm 2.1", "Algorithm 3.1", "Remark 2.1", "Remark 3.1",
                  "Remark 3.2", "Lemma 2.1", "40 %", "almost twice", "canonical form", "τc = τa", "iteration"]:
        assert thing in text, thing
    assert all(note or needles for _, needles, note in COVERAGE)  # each item: rows, or a sentence why not


def test_supremum_claims_and_the_record_a_row_stands_on():
    def rec(family, tau, status=Status.CERTIFIED, bound=1e5):
        return DesignRecord(family, "synth", {"a": 2.0, "b": 1.0, "tau_a": tau, "tau_s": 0.0}, {"tau_max": tau,
                            "spectral_abscissa": -1e-3}, cert(-1e-3, status),
                            {"role": "max-known-delay", "t_fail": tau + 1e-3, "gain_bound": bound})
    th = {"max_delay_sup": 0.5}
    fact = {"static_supremum": {"supremum_total_delay": 0.5, "criterion": "a (tau_a + tau_s) < 1"}}
    row = compare("delay", th, [rec("static", 0.49997)], facts=fact)[0]
    assert row.status == "reproduced" and "proven" in row.evidence
    # a design certified beyond a claimed supremum refutes it
    assert compare("delay", th, [rec("dynamic", 0.52)])[0].status == "erratum"
    # the gain-bound fallback: the row stands on the certified record, the larger uncertified one is named
    rows = compare("delay", th, [rec("dynamic", 0.49965, Status.INACCURATE), rec("dynamic", 0.4977, bound=1e3)])
    # an impossibility claim without a proof for this structure: not proven (it is reproduced only with one)
    assert rows[0].status == "not proven" and rows[0].synth_value == 0.4977
    assert "not proven" in rows[0].evidence and "reached 0.49965 but that design is inaccurate" in rows[0].evidence


def test_fig3_14_peak_next_to_a_gap_is_not_resolved():
    def point(tc, hi):
        ok = hi is not None
        return DesignRecord("artificial-delay", "synth", {"tau_a": hi, "tau_s": 0.25, "tau_c": tc},
                            {"tau_max": hi, "spectral_abscissa": -1e-3 if ok else None}, cert(-1e-3) if ok else None,
                            {"role": "max-known-delay", "sweep_value": tc,
                             "windows": [[0.05, hi, hi + 1e-3]] if ok else [], "warm_retries_failed": [] if ok else [0.49]})
    th = {"fig3_14_peak_tau_c": 0.49}
    (windows,) = compare("delay", th, [], {"fig3_14": [point(0.4, 0.5), point(0.49, 0.6), point(0.55, None)]})
    # the largest certified point 0.49 matches the claim, but 0.55 has no design: the curve may go on rising
    assert windows.status == "differs" and "not resolved" in windows.evidence
    assert "also not from its certified neighbours' designs" in windows.evidence
    (windows,) = compare("delay", th, [], {"fig3_14": [point(0.4, 0.5), point(0.49, 0.6), point(0.55, 0.55)]})
    assert windows.status == "reproduced" and "resolved to [0.4, 0.55]" in windows.evidence


def test_printed_gains_unstable_only_at_the_last_printed_digit_are_reproduced_marginal():
    def printed(margin, absc=1.9e-4, reading="swapped"):
        return DesignRecord("dynamic", "thesis", {"a": 2.0, "b": 1.0, "a_c": -24262.0, "b_c": -48525.0,
                                                  "tau_a": 0.5, "tau_s": 0.0, "tau_c": 0.0},
                            {"spectral_abscissa": absc, "delay_margin": margin, "delay_margin_scaled": margin},
                            cert(absc), {"role": "thesis-printed", "reading": reading})
    th = {"ref": "Ex. 3.2", "max_delay": 0.5}
    # stable for every delay up to 0.49995, which rounds to the printed 0.5: the stated delay is reproduced
    row = compare("delay", th, [printed(0.49995)])[0]
    assert row.status == "reproduced" and row.marginal and "rounds to the printed delays" in row.evidence
    # up to 0.44 only (or far from marginal): an erratum, with its one-line description
    bad = compare("delay", th, [printed(0.44)])[0]
    assert bad.status == "erratum" and bad.erratum.startswith("Ex. 3.2: the printed gains")
    assert compare("delay", th, [printed(0.0, absc=1.8, reading="as printed")])[0].status == "erratum"
