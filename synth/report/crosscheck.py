"""Checks that compare two examples of results.json (statuses decided by :mod:`.compare`).

A thesis claim such as "one may choose τc = τa and the plot of τs versus τa
would be the same" (Sec. 3.5.2) relates two computations that live in two
problem files.  Their rows are built here from the results document, so
that ``synth reproduce --only`` of either example keeps them current; the
report lists them with the example's own rows (:func:`rows_of`).

:data:`SYMMETRY_CHECKS` pairs a sweep with the sweep it must reproduce
point by point; :func:`reading_evidence` gives the computed numbers behind
the Fig. 3.11 text erratum (:mod:`.coverage`).
"""

from __future__ import annotations

from typing import Mapping

from . import compare as P
from .fmt import num

__all__ = ["SYMMETRY_CHECKS", "ARGUMENT", "symmetry_rows", "cross_rows", "rows_of", "reading_evidence", "STATED_PAIR"]

#: why the τa <-> τs swap must leave the curve unchanged (stated in every row)
ARGUMENT = ("analytic: the closed loop's characteristic function (s − a)(s − a_c e^{−s τc}) − b b_c e^{−s (τa + τs)} "
            "depends on τa + τs and τc only, so swapping τa and τs while τc follows leaves every root in place and "
            "the two curves must coincide up to the search tolerance (an oracle for the whole maximal-delay search)")

#: (example, sweep, reference example, reference sweep, thesis ref, what the sweep computes, what the reference does)
SYMMETRY_CHECKS = [
    ("ex3_5_swap", "fig3_11_swap", "ex3_5", "fig3_11", "Sec. 3.5.2, τc = τa symmetry",
     "largest τa with τc = τa at τs = {v}", "largest τs with τc = τs at τa = {v} ({ref} {sweep})"),
]


def _points(doc: Mapping, name: str, sweep: str) -> list[dict]:
    return list(doc.get("examples", {}).get(name, {}).get("sweeps", {}).get(sweep, []))


def _bracket(p: Mapping) -> tuple:
    return (p.get("tau_max") if p.get("verified", True) else None), p.get("t_fail")


def symmetry_rows(doc: Mapping, check: tuple) -> list[P.Comparison]:
    """One row per point of the checked sweep: its bracket against the reference sweep's at the same value.

    Examples
    --------
    >>> pt = lambda v, lo, hi: {"family": "f", "sweep_value": v, "tau_max": lo, "t_fail": hi,
    ...                         "certificate": {"status": "certified"}}
    >>> doc = {"examples": {"x": {"sweeps": {"s": [pt(0.2, 0.5663, 0.5671)]}},
    ...                     "r": {"sweeps": {"t": [pt(0.2, 0.5664, 0.5670), pt(0.3, 0.72, 0.73)]}}}}
    >>> [c.status for c in symmetry_rows(doc, ("x", "s", "r", "t", "ref", "a {v}", "b {v} ({ref} {sweep})"))]
    ['reproduced']
    """
    name, sweep, ref, ref_sweep, where, what, what_ref = check
    refs = _points(doc, ref, ref_sweep)
    out = []
    for p in sorted(_points(doc, name, sweep), key=lambda p: float(p.get("sweep_value", 0.0))):
        v = float(p["sweep_value"])
        q = next((r for r in refs if r.get("family") == p.get("family")
                  and abs(float(r.get("sweep_value", float("nan"))) - v) < 1e-9), None)
        item = f"{what.format(v=num(v))} vs {what_ref.format(v=num(v), ref=ref, sweep=ref_sweep)}"
        if q is None:
            out.append(P.Comparison(where, item, "the same plot", num(p.get("tau_max")), "failed",
                                    f"{ref} has no {ref_sweep} point at {num(v)} (rerun {ref})"))
            continue
        (lo1, hi1), (lo2, hi2) = _bracket(p), _bracket(q)
        st = P.gate(P.gate(P.same_boundary((lo1, hi1), (lo2, hi2)), p), q)
        overlap = "overlap" if st == P.REPRODUCED else "do not overlap"
        out.append(P.Comparison(where, item, "the same plot", f"{num(lo1)} vs {num(lo2)}", st,
                                f"certified brackets [{num(lo1)}, {num(hi1)}] and [{num(lo2)}, {num(hi2)}] {overlap} "
                                f"(difference {num(None if lo1 is None or lo2 is None else abs(lo1 - lo2), 2)}); "
                                + ARGUMENT, synth_value=lo1))
    return out


def cross_rows(doc: Mapping) -> dict[str, list[P.Comparison]]:
    """Every cross-example row, by the example it belongs to (the checked one)."""
    out: dict[str, list[P.Comparison]] = {}
    for check in SYMMETRY_CHECKS:
        if check[0] in doc.get("examples", {}):
            out.setdefault(check[0], []).extend(symmetry_rows(doc, check))
    return out


def rows_of(doc: Mapping, name: str, cross: Mapping[str, list] | None = None) -> list[dict]:
    """The comparison rows of example ``name`` (JSON dicts): its own, then its cross-example rows."""
    cross = cross_rows(doc) if cross is None else cross
    own = list(doc.get("examples", {}).get(name, {}).get("comparisons", []))
    return own + [c.to_json() for c in cross.get(name, [])]


def _max_known(doc: Mapping, name: str, decay: bool) -> dict | None:
    recs = [d for d in doc.get("examples", {}).get(name, {}).get("designs", [])
            if d.get("role") == "max-known-delay" and bool(d.get("required_decay")) == decay
            and d.get("tau_max") is not None]
    cert = [d for d in recs if (d.get("certificate") or {}).get("status") == "certified"]
    return max(cert or recs, key=lambda d: d["tau_max"]) if recs else None


def _tag(d: Mapping) -> str:
    st = (d.get("certificate") or {}).get("status", "uncertified")
    return f"{num(d['tau_max'], 4)} ({st}, abscissa {num(d.get('spectral_abscissa'), 2)})"


#: the pair the thesis states in Sec. 3.5.2 (τa = 0.3480, τs = τc = 0.7240)
STATED_PAIR = (0.3480, 0.7240)


def reading_evidence(doc: Mapping) -> str:
    """Computed numbers behind the Fig. 3.11 reading erratum (empty when the examples did not run).

    The largest τa at τs = τc = 0.724 (``ex3_5_swap``'s search) and the largest
    τs (= τc) at τa = 0.348 (``ex3_5``'s search, bare stability and with its
    required decay); the distance of :data:`STATED_PAIR` to each reading.
    """
    swap, main, rob = _max_known(doc, "ex3_5_swap", False), _max_known(doc, "ex3_5", False), \
        _max_known(doc, "ex3_5", True)
    if swap is None or main is None:
        return ""
    ta, ts = STATED_PAIR
    sweep = [p for p in _points(doc, "ex3_5", "fig3_11") if abs(float(p.get("sweep_value", -1)) - ta) < 1e-9
             and (p.get("certificate") or {}).get("status") == "certified" and p.get("tau_max") is not None]
    d_caption = abs(swap["tau_max"] - ta)
    d_sentence = min(abs(r["tau_max"] - ts) for r in [main, rob] + sweep if r is not None)
    text = (f"computed: the largest τa at τs = τc = {num(swap.get('tau_s'))} is {_tag(swap)} (ex3_5_swap); the "
            f"largest τs = τc at τa = {num(main.get('tau_a'))} is {_tag(main)}")
    if sweep:
        text += f" ({_tag(sweep[0])} in its fig3_11 sweep)"
    if rob is not None:
        text += f", and {_tag(rob)} with abscissa ≤ -{num(rob.get('required_decay'))}"
    text += (f" (ex3_5). The stated pair is {num(d_caption, 2)} s from the curve the caption names (largest τa "
             f"against τs) and at least {num(d_sentence, 2)} s from the curve the sentence names (largest τs at "
             f"τa = {num(ta)})")
    return text + (": it is a point of the caption's curve" if d_caption < d_sentence / 10 else "")
