"""The front page (reports/README.md) from the committed results: short, one row per claim, derived header."""

from __future__ import annotations

import copy
import json
from collections import Counter
from pathlib import Path

import pytest

from synth.problems import load_problem
from synth.report import markdown
from synth.report.claims import compare_entry
from synth.report.results import _delays

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "reports" / "results.json"


@pytest.fixture(scope="module")
def doc():
    """The committed results.json with its rows re-derived by the current policy (no solver runs)."""
    if not RESULTS.exists():
        pytest.skip("no reports/results.json")
    d = json.loads(RESULTS.read_text())
    for name, e in d["examples"].items():
        path = ROOT / "problems" / f"{name}.toml"
        if path.exists():
            p = load_problem(path)
            e["comparisons"] = [c.to_json() for c in compare_entry(e, getattr(p, "thesis", None), _delays(p))]
    return d


def _table_rows(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.startswith("|") and not ln.startswith("|---")]


def test_front_page_is_short_and_prints_no_row_twice(doc):
    text = markdown.assemble(doc)
    assert len(text.splitlines()) <= 300, len(text.splitlines())
    dup = [r for r, n in Counter(_table_rows(text)).items() if n > 1]
    assert not dup, dup[:3]
    # every claim row is in the one claims table; synth-only results are not
    claims = markdown.claim_rows(doc)
    assert claims and all(c["status"] != "result" for _, c in claims)


def test_header_names_every_uncertified_number(doc):
    head = markdown.assemble(doc).split("## Verdict")[0]
    for phrase in markdown.uncertified(doc):
        assert phrase in head
    # a mutated record: a certified design turned inaccurate must appear in the header
    bad = copy.deepcopy(doc)
    d = next(d for d in bad["examples"]["ex3_4"]["designs"] if d.get("role") == "max-known-delay")
    d["certificate"]["status"] = "inaccurate"
    assert "ex3_4 max-known-delay" in markdown.assemble(bad).split("## Verdict")[0]
    clean = copy.deepcopy(doc)
    clean["examples"] = {"ex3_4": doc["examples"]["ex3_4"]}
    assert "except these" not in markdown.assemble(clean).split("## Verdict")[0]


def test_errata_count_distinct_errors(doc):
    groups = markdown.errata(doc)
    rows = [r for _, rs in groups for r in rs]
    assert len(groups) < len(rows)    # the Ex 3.6 gains at two delays, (2.32) and its Fig. 2.6 point
    by_name = {name: [w for w, rs in groups if any(n == name for n, _ in rs)] for name in ("ex3_6", "ex2_3")}
    assert len(by_name["ex3_6"]) == 1 and len(by_name["ex2_3"]) == 1
    counts = markdown.status_counts(doc)
    from synth.report.coverage import text_errata

    assert counts["erratum (distinct thesis errors)"] == len(groups) + len(text_errata(doc))
