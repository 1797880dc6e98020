"""Coverage of the thesis and its errata.

:data:`COVERAGE` lists every numbered example, figure (2.1-2.6, 3.1-3.16),
algorithm and remark of the thesis and its quantitative sentences; each maps
to comparison rows of results.json (``(example, text that the row's ref or
item contains)``; ``None`` points to the example's section, e.g. a figure)
or says why it is out of scope.  :data:`TEXT_ERRATA` are
errors visible in the thesis's text itself (evidence: the quoted text);
every other erratum is a comparison row with status ``erratum``, whose
evidence is a certified computation.
"""

from __future__ import annotations

from typing import Any, Mapping

from .crosscheck import cross_rows, reading_evidence, rows_of
from .fmt import table

__all__ = ["COVERAGE", "TEXT_ERRATA", "ARITHMETIC", "coverage_table", "errata_section", "text_errata",
           "rounding_notes"]

_FIG = "figure in the section"
#: placeholder evidence of a text erratum, replaced by computed numbers (:func:`.crosscheck.reading_evidence`)
READING = "the sentences as printed"
#: (thesis item, [(example, needle), ...], sentence when no row matches / what else covers it)
COVERAGE: list[tuple[str, list[tuple[str, str]], str]] = [
    ("Algorithm 2.1 (conditions of the method of contradiction)", [("ex2_1", "Algorithm 2.1"), ("ex2_2", "Algorithm 2.1")], ""),
    ("Remark 2.1 (static bound formula)", [("ex2_1", "Remark 2.1"), ("ex2_2", "Remark 2.1")], ""),
    ("Note: controllable canonical form (Sec. 2.3.1)", [], "out of scope: a hedged remark ('may not be possible') "
     "with no example or number to check"),
    ("Lemma 2.1", [("ex2_1", "Lemma 2.1"), ("ex2_2", "Lemma 2.1"), ("ex2_3", "Lemma 2.1")],
     "used as the verifier of every chapter-2 interval (tests check it against eigenvalues)"),
    ("Example 2.1, static limit |r| < 1", [("ex2_1", "static feedback")], ""),
    ("Example 2.1, controller (2.25) and its interval", [("ex2_1", "(2.25)")], ""),
    ("Fig. 2.1", [("ex2_1", "Fig. 2.1")], ""), ("Fig. 2.2", [("ex2_1", "Fig. 2.2")], ""),
    ("Example 2.2, static limit |r| < 1", [("ex2_2", "static feedback")], ""),
    ("Example 2.2, controller (2.29) and its interval", [("ex2_2", "(2.29)")], ""),
    ("Fig. 2.3", [("ex2_2", "Fig. 2.3")], ""), ("Fig. 2.4", [("ex2_2", "Fig. 2.4")], ""),
    ("Example 2.3, static limit |r| < 1", [("ex2_3", "static feedback")], ""),
    ("Example 2.3, controller (2.32) and its interval", [("ex2_3", "(2.32)")], ""),
    ("Fig. 2.5", [("ex2_3", "Fig. 2.5")], ""), ("Fig. 2.6", [("ex2_3", "Fig. 2.6")], ""),
    ("Dynamic feedback improves the bound (Sec. 2.4, conclusions)", [("ex2_1", "order 1"), ("ex2_2", "order 1"),
                                                                    ("ex2_3", "order 1")], ""),
    ("Figs. 3.1, 3.2 (block diagrams), Fig. 3.3 (flow diagram)", [], "out of scope: diagrams, no data"),
    ("Example 3.1 (FST margin 0.4839; τ < 1/a)", [("ex3_1", "")], ""),
    ("Example 3.2 (dynamic (3.6), Case I, τ = 0.5)", [("ex3_2", "")], ""),
    ("Example 3.3 (dynamic (3.6), Case II, τ = 0.25)", [("ex3_3", "")], ""),
    ("Example 3.4 (artificial delay, τ = 0.3565, τ_total = 0.7130)", [("ex3_4", "printed gains"), ("ex3_4", "maximal")], ""),
    ("'nearly 40 % enhancement' (Sec. 3.3.4)", [("ex3_4", "enhancement")], ""),
    ("Remark 3.1 (eigenvalues of A_d)", [], "out of scope: a qualitative explanation, not a result"),
    ("Algorithm 3.1 (continuous pole placement)", [("ex3_4", None)],
     "implemented as back-end 'cpp'; compared with the other back-ends in the ex3_4/ex3_5/ex3_6 sections"),
    ("Remark 3.2 (step proportional to the rightmost real part)", [], "out of scope: advice on convergence speed"),
    ("Figs. 3.4-3.6 (roots before/during/after)", [("ex3_4", None)], _FIG + " ex3_4 (roots figure)"),
    ("Fig. 3.7 (convergence, equal delays)", [("ex3_4", None)], _FIG + " ex3_4 (back-end convergence)"),
    ("Fig. 3.8 (simulation at τ_total = 0.7130)", [("ex3_4", None)], _FIG + " ex3_4 (simulation)"),
    ("Fig. 3.9 (divergence at τ = 0.3566)", [("ex3_4", "maximal delay")], "the failure point of the maximal-delay search"),
    ("Fig. 3.10 (τ_max vs a)", [("ex3_4", "fig3_10")], ""),
    ("Fig. 3.11 (τa vs τs)", [("ex3_5", "fig3_11"), ("ex3_5_swap", "maximal delay")],
     "ex3_5's figure plots the largest τs (τc = τs) against τa; the caption ('Variation of τa w.r.t. τs') and "
     "the text ('maximum tolerable τa w.r.t. variation of τs') name the largest τa against τs (τc = τs), whose "
     "one stated point (τs = 0.7240 → τa = 0.3480) ex3_5_swap checks; by the τc = τa symmetry below, ex3_5's "
     "curve is also the caption's plot with τc = τa (see errata: the text's 'tolerability of τs ... when τa is "
     "0.3480')"),
    ("τc = τa gives the same plot as τc = τs (Sec. 3.5.2)", [("ex3_5_swap", "τc = τa")],
     "point by point: ex3_5_swap's fig3_11_swap (largest τa, τc = τa, per τs) against ex3_5's fig3_11 (largest "
     "τs, τc = τs, per τa); the characteristic function depends on τa + τs and τc only, so the claim is exact "
     "and the rows test the maximal-delay search"),
    ("Problems beyond the thesis (issue 10)", [("dm_first_order", None), ("mimo_input_delay", None),
                                              ("unc_ab_3x2", None), ("dde_window", None)],
     "results-only sections (no [thesis] table): delay margin against 2/a, a MIMO input-delay plant, "
     "uncertainty in A and B, stability windows of a system unstable without delay"),
    ("τ_total 1.0640 (text) vs 1.0720 (captions)", [("ex3_5", "stated total")],
     "the text states 1.0640 twice (before Fig. 3.11 and after Fig. 3.12); both captions (Figs. 3.12, 3.13) say "
     "1.0720 = 0.3480 + 0.7240"),
    ("'almost twice' the static delay (Sec. 3.5.2, conclusions)", [("ex3_5", "static supremum")], ""),
    ("Figs. 3.12, 3.13 ('near about 64 iterations', simulation)", [("ex3_5", "iterations")],
     _FIG + " ex3_5 (convergence of every back-end, simulation)"),
    ("Fig. 3.14 (τa vs τc, peak near τc = 0.49)", [("ex3_6", "Fig. 3.14")], ""),
    ("Example 3.6, Figs. 3.15, 3.16 ('after an iteration of 70', gains [-10.4469 -5.2229])",
     [("ex3_6", "printed gains"), ("ex3_6", "iterations")], _FIG + " ex3_6 (convergence, simulation)"),
    ("Appendix A.1 (FST delay margin)", [("ex3_1", "delay margin")], ""),
    ("Appendix C (gain conventions C.1-C.3)", [("ex3_4", "printed gains"), ("ex3_6", "printed gains")], ""),
]

#: errors in the thesis's text itself: (where, what is wrong, evidence)
TEXT_ERRATA = [
    ("Algorithm 2.1, condition 2", "'a4 = +1' cannot hold together with condition 4, which divides by a4 − 1; both "
     "examples have a1 = 1 (and a4 = 2, 3), and (2.11) gives r = b1 exactly when a1 = 1: likely a typo for a1 = +1",
     "Algorithm 2.1 evaluated on Examples 2.1 and 2.2 under both readings (rows of ex2_1, ex2_2): as printed "
     "condition 2 fails; read as a1 = +1 every condition holds"),
    ("Example 2.3, text before Fig. 2.5", "'stable at r = 0, 0.9 and 1 but unstable for a chosen r ≥ 1' "
     "contradicts itself at r = 1", "the sentence as printed; synth's best static gain has r = 1 at its interval end"),
    ("Sec. 3.5.3, before (3.32)", "'The characteristics equation of the closed loop system (3.17)' refers to the "
     "equal-delay system; the equation is that of (3.31)", "equation numbers as printed"),
    ("Sec. 3.5.2, text before Fig. 3.11", "'the maximum tolerability of τs has been enhanced to 0.7240 when τa "
     "is equal to 0.3480' maximizes τs, while the sentence before it ('maximum tolerable τa w.r.t. variation of "
     "τs') and the caption ('Variation of τa w.r.t. τs') maximize τa", READING),
    ("Example 3.6, text before Fig. 3.15", "'τ_d = 0.25': no τ_d is defined; τ_s is meant",
     "Example 3.6 and Appendix C.3 use τ_s"),
    ("Example 3.6 vs Appendix C.3", "the text states τs = 0.25 ('stable at τa = 0.30, τc = 0.34 and τs = 0.25'); "
     "the code that computed the gains sets tau_s=0.2565", "both values as printed; the printed gains are "
     "evaluated at both (rows of ex3_6): the error in the gains is the same at either delay"),
    ("Example 2.1, text after Fig. 2.1", "'consider a dynamic state feedback controller for system (2.25)': "
     "(2.25) is the controller; the plant is (2.16)", "equation numbers as printed"),
    ("(3.26) and (3.32)", "the characteristic equations are printed as '{λ I − A − ...} = 0', a matrix set to "
     "zero; the determinant (as in (3.5), det(λ I − A − A_d e^{−λτ}) = 0) is missing",
     "the equations as printed"),
    ("Appendix C.1.1 vs C.1.3", "sys_tau returns tau=[9] (its comment lists 9 parameters, τ the 9th), while "
     "sys_derim lists 11 (par(9) = k1, par(10) = k2, par(11) = tau): the delay's index differs between the two "
     "files of one model", "the listings as printed"),
]


#: entries of the thesis's printed closed-loop matrices that do not follow from its printed controller:
#: (where, entry, [(coefficient, printed number), ...] summed, printed result)
ARITHMETIC = [
    ("Example 2.1, (2.26)", "M0[2,2] = a22 + b2 k2 with (2.16) and (2.25)", [(1.0, 2.0), (-2.0, 51.1517)], -100.3033),
    ("Example 2.2, (2.30)", "M0[2,1] = a21 + b2 k1 with (2.28) and (2.29)", [(1.0, 1.0), (2.0, 25.0799)], 51.1597),
    ("Example 2.2, (2.30)", "M0[2,3] = b2 k3 with (2.28) and (2.29)", [(2.0, 5.9040)], 11.8081),
]


def rounding_notes() -> list[str]:
    """Last-digit differences of the printed closed loops: rounding of unrounded gains, *not* errata."""
    out = []
    for where, what, terms, printed in ARITHMETIC:
        value = sum(c * x for c, x in terms)
        if abs(value - printed) > 1e-9:
            expr = " + ".join(f"{c:g}·{x:g}" if c != 1.0 else f"{x:g}" for c, x in terms)
            out.append(f"{where} {what}: printed {printed!r}, {expr} = {value:.4f}")
    return out


def text_errata(doc: Mapping[str, Any] | None = None) -> list[tuple[str, str, str]]:
    """The errors visible in the text itself: ``(where, what is wrong, evidence)``."""
    reading = reading_evidence(doc) if doc else ""
    return [(where, what, f"{ev}; {reading}" if ev is READING and reading else ev) for where, what, ev in TEXT_ERRATA]


def _rows_for(doc: Mapping[str, Any], needles, cross) -> list[dict]:
    out = []
    for name, needle in needles:
        for c in rows_of(doc, name, cross):
            if needle is not None and (needle in c.get("ref", "") or needle in c.get("item", "")):
                out.append(c)
    return out


def coverage_table(doc: Mapping[str, Any]) -> str:
    """Thesis item -> statuses of its rows (counts), or the sentence saying why none."""
    rows, cross = [], cross_rows(doc)
    for item, needles, note in COVERAGE:
        found = _rows_for(doc, needles, cross)
        counts: dict[str, int] = {}
        for c in found:
            key = c["status"] + (" (marginal)" if c.get("marginal") else "")
            counts[key] = counts.get(key, 0) + 1
        where = ", ".join(sorted({n for n, _ in needles if doc.get("examples", {}).get(n)}))
        status = ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) if counts else "—"
        rows.append([item, where or "—", status, note])
    return table(["thesis item", "examples", "rows (status)", "note"], rows)


def errata_section(doc: Mapping[str, Any]) -> str:
    """The errata's place on the front page: the list opens the verdict (one line each); here, what is *not* one."""
    from .tally import errata

    n = len(errata(doc)) + len(text_errata(doc))
    lines = [f"{n} distinct thesis errors, listed one line each at the top of the verdict ([What is wrong in the "
             f"thesis](#errata)); the erratum rows of the claims table give the computed numbers."]
    notes = rounding_notes()
    if notes:
        lines += ["", "Not errata (rounding in the last printed digit, consistent with a closed loop computed from "
                      "unrounded gains): " + "; ".join(notes) + "."]
    return "\n".join(lines)
