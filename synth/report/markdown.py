"""Assembly of ``reports/README.md``, the thesis-vs-synth comparison report.

The report is: a header (synth version, inputs commit, command), the verdict
(:mod:`.verdict`), the status rule (:mod:`.compare`), a summary table of the
``comparisons`` rows of results.json, the errata and the coverage of the
thesis (:mod:`.coverage`), then one section per example made by the chapter's renderer
``synth.report.ch2.render`` / ``synth.report.ch3.render``
(``render(result, outdir) -> (markdown, figures)``, ``outdir`` being
``reports/figures``).  Sections are cached as ``reports/sections/<name>.md``
so that ``synth reproduce --only NAME`` re-renders one example and keeps the
others.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

__all__ = ["write_section", "RENDERERS", "render_section", "summary_table", "assemble", "write_report",
           "claim_rows", "errata", "status_counts", "uncertified", "RESULT_ONLY"]

#: problem kind -> module with ``render(result, outdir)``
RENDERERS = {"uncertain": "synth.report.ch2", "delay": "synth.report.ch3", "dde": "synth.report.dde"}



from .fmt import cell as _cell  # noqa: E402  (one rendering of numbers: ∞ and —)
from .fmt import num  # noqa: E402
from .fmt import table as _table  # noqa: E402


def _generic_section(entry: Mapping) -> str:
    """Designs as a table, for kinds without a renderer."""
    keys = ["family", "source", "role", "r_min", "r_max", "spectral_abscissa", "delay_margin", "verified"]
    designs = entry.get("designs", [])
    keys = [k for k in keys if any(k in d for d in designs)]
    out = [_table(keys, ([d.get(k) for k in keys] for d in designs))] if designs else ["No designs."]
    for name, points in entry.get("sweeps", {}).items():
        out.append(f"Sweep `{name}`: {len(points)} points.")
    return "\n\n".join(out)


def _relink(markdown: str, figures: Iterable[str | Path], figdir: Path, report_dir: Path) -> tuple[str, list[str]]:
    """Rewrite figure links to paths relative to ``report_dir``; return those paths.

    A figure is an absolute path, a path relative to ``figdir`` (the
    renderers' contract) or, failing that, relative to the working directory.
    """
    rel = []
    for f in figures:
        p = Path(f)
        if not p.is_absolute():
            p = figdir / p if (figdir / p).exists() or not p.exists() else p
        r = Path(os.path.relpath(p.resolve(), report_dir.resolve())).as_posix()
        for form in {str(f), str(p), str(p.resolve()), p.name}:
            markdown = markdown.replace(f"]({form})", f"]({r})")
        rel.append(r)
    return markdown, rel


def render_section(result: Any, report_dir: str | Path) -> tuple[str, list[str]]:
    """The markdown section and figures of one example.

    Figures go to ``report_dir/figures``; links in the returned markdown are
    relative to ``report_dir``.  A kind whose renderer module does not exist
    yet gets a generic table of its designs.
    """
    report_dir = Path(report_dir)
    figdir = report_dir / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    kind = getattr(result.problem, "kind", None)
    title = getattr(result.problem, "title", result.name)
    modname = RENDERERS.get(kind)
    module = None
    if modname is not None:
        try:
            module = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name != modname:
                raise
    if module is None or not hasattr(module, "render"):
        from .results import example_entry

        body = _generic_section(example_entry(result))
        figures: list[str] = []
    else:
        body, figs = module.render(result, figdir)
        body, figures = _relink(body, figs, figdir, report_dir)
    if not body.lstrip().startswith("#"):
        body = f"### {result.name} — {title}\n\n{body}"
    return body.strip() + "\n", figures


def status_rule() -> str:
    """The one status rule, stated with the tolerances of :mod:`synth.report.compare`."""
    from . import compare as P
    from .rows_delay import ITERATION as ITER

    return "\n".join([
        "## How statuses are decided",
        "",
        "One policy, `synth/report/compare.py`, decides every status below:",
        "",
        f"- **reproduced**: synth's certified value rounded to the thesis's printed digits is the thesis's number "
        f"(tolerance {P.ROUNDING:g} unit of the last printed digit); for a boundary found by a search (a maximal "
        f"delay), the printed number lies in synth's certified bracket [last certified, first failed]; an exact "
        f"analytic claim (|r| < 1, τ < 1/a) within a relative {P.EXACT_RTOL:g} (the searches' bracket width).",
        f"- **beaten**: like with like (same structure, order and criterion), synth is better by more than that "
        f"tolerance, and still better with a required decay rate (abscissa ≤ -{P.MARGINAL_DECAY:g}; in chapter 2 "
        f"on the whole interval); otherwise **differs**, and the evidence says the gain is marginal.",
        "- **differs**: synth's certified value disagrees and the thesis's statement is not shown wrong by it.",
        "- a claim that two computed curves coincide (the τc = τa symmetry) is **reproduced** at a point when the "
        "two certified brackets overlap; such cross-example rows are computed from results.json "
        "(`synth/report/crosscheck.py`).",
        "- **erratum**: the thesis's own statement is wrong -- a certified computation on its own printed numbers "
        "contradicts it, or its numbers do not add up.",
        "- **result**: no thesis claim; synth's result only.",
        "- **inaccurate / failed / uncertified**: the record behind the row has no CERTIFIED certificate; no "
        "verdict is drawn.",
        "- **not proven**: an impossibility claim ('nothing stabilizes beyond', 'no static gain tolerates') that "
        "synth's computations are consistent with but do not prove -- such a claim is *reproduced* only with a "
        "proof; also a claim about a thesis design that is not printed, which synth's own different design "
        "cannot decide (not like with like).",
        f"- **(marginal)**: the verdict rests on |abscissa| < {P.MARGINAL_DECAY:g} (in chapter 2: the closed loop at "
        f"the test point, or the nominal loop of a design), or on a test point at an interval end (within "
        f"{P.END_RTOL:g}); the same rule and the same decay gate of *beaten* apply in both chapters.",
        "- an **erratum** is counted once per distinct thesis error; a difference in the last printed digit that "
        "rounding explains is not an erratum.",
        "",
        f"- **iteration** (Algorithm 3.1 and every back-end, here, in the figures and in bench.md): {ITER}.",
        "",
        "∞ is infinity; — means not applicable.",
    ])


from .tally import RESULT_ONLY as RESULT_ONLY  # noqa: E402  (re-exported)
from .tally import _label  # noqa: E402
from .tally import claim_rows as claim_rows  # noqa: E402  (re-exported)
from .tally import errata as errata  # noqa: E402  (re-exported)


def status_counts(doc: Mapping) -> dict[str, int]:
    """Row counts by status label, with ``erratum`` counting distinct errors (text errata included)."""
    from .coverage import text_errata

    counts: dict[str, int] = {}
    for _, c in claim_rows(doc):
        if c["status"] != "erratum":
            counts[_label(c)] = counts.get(_label(c), 0) + 1
    n_err = len(errata(doc)) + len(text_errata(doc))
    if n_err:
        counts["erratum (distinct thesis errors)"] = n_err
    return counts


def summary_table(doc: Mapping) -> str:
    """One table of the thesis's claims (every comparison row except synth-only results), with the counts."""
    rows = []
    for name, c in claim_rows(doc):
        label = _label(c)
        rows.append([f"[{name}](sections/{name}.md)", c.get("ref") or "—", c["item"], c["thesis"], c["synth"],
                     f"**{label}**" if c["status"] != "reproduced" else label, c["evidence"]])
    counts = status_counts(doc)
    head = ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) or "no comparison rows"
    n_rows = sum(1 for _, c in claim_rows(doc) if c["status"] == "erratum")
    note = (f" ({n_rows} erratum rows below; an error shown by several rows -- the same printed gains at two "
            f"delays, a printed interval and its figure point -- counts once)" if n_rows else "")
    return (f"{head}{note}. synth-only results (no thesis claim) are in the sections.\n\n"
            + _table(["example", "where", "claim", "thesis", "synth", "status", "evidence"], rows))


def uncertified(doc: Mapping) -> list[str]:
    """Every synth number of results.json that does not come from a CERTIFIED certificate, one phrase each.

    A record whose certificate is not ``certified``, a sub-result with its own status (the LMI of a
    quadratic design), a fact with a status, and sweep points without a certified design.
    """
    out = []
    for name, e in doc.get("examples", {}).items():
        for d in e.get("designs", []):
            if d.get("source") != "synth":
                continue
            st = (d.get("certificate") or {}).get("status", "uncertified")
            what = d.get("role") or d.get("family")
            val = next((d.get(k) for k in ("tau_max", "symmetric_bound", "spectral_abscissa") if d.get(k) is not None),
                       None)
            if st != "certified":
                out.append(f"{name} {what} {num(val)} ({st})")
            for k, v in d.items():
                if k != "certificate" and isinstance(v, Mapping) and v.get("status") in ("inaccurate", "failed"):
                    sub = v.get("R", v.get("value"))
                    out.append(f"{name} {what}: its {k.upper()} bound {num(sub)} ({v['status']})")
        for k, f in e.get("facts", {}).items():
            if isinstance(f, Mapping) and f.get("status") in ("inaccurate", "failed") and not any(
                    k.startswith(x) for x in ("quadratic",)):
                out.append(f"{name} fact {k} ({f['status']})")
        for sweep, pts in e.get("sweeps", {}).items():
            bad = [p for p in pts if (p.get("certificate") or {}).get("status") != "certified"]
            if bad:
                out.append(f"{name} {sweep}: {len(bad)} of {len(pts)} sweep point(s) without a certified design "
                           f"(drawn as gaps)")
    return out


def _header(doc: Mapping) -> str:
    bad = uncertified(doc)
    cert = ("Every synth number below comes from a design certified by the independent verifiers "
            "(`synth.spectrum`, `synth.verify`)" if not bad else
            "Every synth number below comes from a design certified by the independent verifiers "
            "(`synth.spectrum`, `synth.verify`), except these, which the rows mark with their status: "
            + "; ".join(bad))
    return "\n".join([
        "# synth — comparison with the thesis",
        "",
        f"Regenerated by `synth reproduce`; do not edit by hand. {cert}. Thesis numbers are quoted "
        "for comparison only. Machine-readable: [results.json](results.json) "
        "([schema](results.schema.json)); wall-clock timings and the machine are in `timings.json` "
        "(not committed: they change on every run); benchmarks: [bench.md](bench.md).",
        "",
        f"- synth {doc.get('version')}, inputs at git commit `{doc.get('git_commit') or 'unknown'}`",
        f"- command: `{doc.get('command')}`",
    ])


def _section_links(doc: Mapping) -> str:
    chapters = (("uncertain", "Chapter 2 (tolerable uncertainty)"), ("delay", "Chapter 3 (feedback delays)"),
                ("dde", "Delay systems (analysis)"))
    lines = ["## Per-example detail", "",
             "Designs, figures, searches and synth-only results of each example (the claims table above is not "
             "repeated there):", ""]
    known = {k for k, _ in chapters}
    for kind, heading in chapters + ((None, "Other problems"),):
        names = [n for n, e in doc.get("examples", {}).items()
                 if (e.get("kind") == kind if kind else e.get("kind") not in known)]
        if names:
            lines.append(f"- {heading}: " + ", ".join(f"[{n}](sections/{n}.md)" for n in names))
    return "\n".join(lines)


def assemble(doc: Mapping, sections: Mapping[str, str] | None = None) -> str:
    """The front page: header, verdict, status rule, the thesis claims, errata, coverage, links to the sections.

    The per-example sections (``sections/<name>.md``) are separate pages; ``sections`` is accepted for
    compatibility and not inlined (no row is printed twice).
    """
    from .coverage import coverage_table, errata_section
    from .verdict import verdict

    parts = [_header(doc), ""]
    v = verdict(doc)
    if v:
        parts += [v]
    parts += [status_rule(), "", "## Thesis claims", "", summary_table(doc), "", "## Errata", "",
              errata_section(doc), "", "## Coverage of the thesis", "", coverage_table(doc), "", _section_links(doc)]
    if sections and "robust" in sections and "robust" not in doc.get("examples", {}):  # issue 19 (report/robust.py)
        parts += ["- Robust to uncertainty and delay at once (certified (r, tau) regions, static vs order 1): "
                  "[robust](sections/robust.md)"]
    if doc.get("crashed"):
        parts += ["", "## Crashed examples", "", "These raised an unexpected exception; they have no results:", ""]
        parts += [f"- `{n}`: {_cell(msg)}" for n, msg in doc["crashed"].items()]
    return "\n".join(parts) + "\n"


def _image_links(markdown: str) -> list[str]:
    import re

    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)


def write_section(result: Any, report_dir: str | Path) -> Path:
    """Render one example's section and figures into ``report_dir`` (``sections/<name>.md``)."""
    report_dir = Path(report_dir)
    cache = report_dir / "sections"
    cache.mkdir(parents=True, exist_ok=True)
    old = cache / f"{result.name}.md"
    before = set(_image_links(old.read_text())) if old.exists() else set()
    body, figures = render_section(result, report_dir)
    for stale in before - set(figures):   # a figure this example no longer draws is not left behind
        path = report_dir / stale
        if path.suffix == ".png" and path.parent.resolve() == (report_dir / "figures").resolve():
            path.unlink(missing_ok=True)
    old.write_text(body)
    return old


def prune_stale(report_dir: str | Path, keep: Iterable[str]) -> list[Path]:
    """After a full run: delete ``sections/<name>.md`` for a name not in ``keep`` (nor ``robust``), then every
    ``figures/*.png`` that no remaining section, ``README.md`` or ``bench.md`` links; return what was deleted.

    A problem file that was removed or moved out of the run (``problems/unmet/``) leaves no page behind
    that no longer matches what ``synth solve`` prints.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> (d / "sections").mkdir(); (d / "figures").mkdir()
    >>> _ = (d / "sections" / "a.md").write_text("![x](figures/a.png)")
    >>> _ = (d / "sections" / "gone.md").write_text("![y](figures/gone.png)")
    >>> _ = (d / "figures" / "a.png").write_bytes(b""); _ = (d / "figures" / "gone.png").write_bytes(b"")
    >>> sorted(p.name for p in prune_stale(d, ["a"]))
    ['gone.md', 'gone.png']
    """
    report_dir = Path(report_dir)
    keep = set(keep) | {"robust"}
    gone = [f for f in sorted((report_dir / "sections").glob("*.md")) if f.stem not in keep]
    for f in gone:
        f.unlink()
    pages = sorted((report_dir / "sections").glob("*.md")) + [report_dir / "README.md", report_dir / "bench.md"]
    linked = {(report_dir / link).resolve() for page in pages if page.exists()
              for link in _image_links(page.read_text())}
    stale = [f for f in sorted((report_dir / "figures").glob("*.png")) if f.resolve() not in linked]
    for f in stale:
        f.unlink()
    return gone + stale


def write_report(doc: Mapping, results: Iterable[Any], report_dir: str | Path) -> Path:
    """Render the sections of ``results`` (:func:`write_section`), reuse cached ones, write ``README.md``."""
    report_dir = Path(report_dir)
    cache = report_dir / "sections"
    cache.mkdir(parents=True, exist_ok=True)
    for result in results:
        write_section(result, report_dir)
    sections = {}
    for name in doc.get("examples", {}):
        f = cache / f"{name}.md"
        if f.exists():
            sections[name] = f.read_text()
    if (cache / "robust.md").exists():  # written by synth reproduce (synth.report.robust)
        sections.setdefault("robust", (cache / "robust.md").read_text())
    path = report_dir / "README.md"
    path.write_text(assemble(doc, sections))
    return path
