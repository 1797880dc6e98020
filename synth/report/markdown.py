"""Assembly of ``reports/README.md``, the thesis-vs-synth comparison report.

The report is: a header (synth version, git commit, command, date, machine),
a summary table over every example built from the ``comparisons`` rows of
results.json, then one section per example made by the chapter's renderer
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

__all__ = ["RENDERERS", "render_section", "summary_table", "assemble", "write_report"]

#: problem kind -> module with ``render(result, outdir)``
RENDERERS = {"uncertain": "synth.report.ch2", "delay": "synth.report.ch3"}

_STATUS = {"reproduced": "reproduced", "differs": "**differs**", "beaten": "**beaten**"}


def _cell(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_cell(v) for v in x) + "]"
    return str(x).replace("|", "\\|").replace("\n", " ")


def _table(header: list[str], rows: Iterable[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _generic_section(entry: Mapping) -> str:
    """Designs as a table, for kinds without a renderer."""
    keys = ["family", "source", "r_min", "r_max", "spectral_abscissa", "delay_margin"]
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


def summary_table(doc: Mapping) -> str:
    """Thesis claim vs synth (verified) for every comparison row of every example."""
    rows = []
    counts = {"reproduced": 0, "differs": 0, "beaten": 0}
    for name, entry in doc.get("examples", {}).items():
        comps = entry.get("comparisons", [])
        if not comps:
            rows.append([name, "(no comparison rows)", None, None, None, None])
        for c in comps:
            counts[c["status"]] = counts.get(c["status"], 0) + 1
            rows.append([name, c["item"], c.get("thesis"), c.get("synth"), _STATUS.get(c["status"], c["status"]),
                         c.get("evidence")])
    head = ", ".join(f"{v} {k}" for k, v in counts.items())
    return f"{head}.\n\n" + _table(["example", "item", "thesis", "synth (verified)", "status", "evidence"], rows)


def _header(doc: Mapping) -> str:
    m = doc.get("machine", {})
    pk = m.get("packages", {})
    versions = ", ".join(f"{k} {v}" for k, v in pk.items() if v)
    return "\n".join([
        "# synth — comparison with the thesis",
        "",
        "Regenerated by `synth reproduce`; do not edit by hand. Every synth number below comes from a design "
        "certified by the independent verifiers (`synth.spectrum`, `synth.verify`); thesis numbers are quoted "
        "for comparison only. Machine-readable: [results.json](results.json) "
        "([schema](results.schema.json)).",
        "",
        f"- synth {doc.get('version')}, git commit `{doc.get('git_commit') or 'unknown'}`",
        f"- command: `{doc.get('command')}`",
        f"- generated: {doc.get('generated')}",
        f"- machine: {m.get('cpu')}, {m.get('cores')} cores ({m.get('usable_cores', '?')} usable), "
        f"Python {m.get('python')}, {m.get('platform')}",
        f"- packages: {versions}",
    ])


def assemble(doc: Mapping, sections: Mapping[str, str]) -> str:
    """The full report: header, summary table, then sections grouped by chapter."""
    parts = [_header(doc), "", "## Summary", "", summary_table(doc)]
    if doc.get("crashed"):
        parts += ["", "## Crashed examples", "", "These raised an unexpected exception; they have no results:", ""]
        parts += [f"- `{n}`: {_cell(msg)}" for n, msg in doc["crashed"].items()]
    chapters = (("uncertain", "## Chapter 2 — tolerable uncertainty bounds"),
                ("delay", "## Chapter 3 — feedback delays"))
    for kind, heading in chapters:
        names = [n for n, e in doc.get("examples", {}).items() if e.get("kind") == kind]
        if names:
            parts += ["", heading]
            for n in names:
                parts += ["", sections.get(n, f"### {n}\n\n(section not rendered)\n").strip()]
    return "\n".join(parts) + "\n"


def write_report(doc: Mapping, results: Iterable[Any], report_dir: str | Path) -> Path:
    """Render the sections of ``results``, reuse cached ones, write ``README.md``."""
    report_dir = Path(report_dir)
    cache = report_dir / "sections"
    cache.mkdir(parents=True, exist_ok=True)
    for result in results:
        body, _ = render_section(result, report_dir)
        (cache / f"{result.name}.md").write_text(body)
    sections = {}
    for name in doc.get("examples", {}):
        f = cache / f"{name}.md"
        if f.exists():
            sections[name] = f.read_text()
    path = report_dir / "README.md"
    path.write_text(assemble(doc, sections))
    return path
