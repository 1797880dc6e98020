"""Texts of the front door: ``synth solve`` summaries, ``synth options``, ``synth analyze``.

Everything here renders declarations or results computed elsewhere:
``synth options`` reads the option declarations that validate problem files
(:data:`synth.problems.options.OPTIONS` when present, else each runner's
``OPTIONS``), ``synth analyze`` calls
:func:`synth.verify.windows.analyze_delay_system`.
"""

from __future__ import annotations

import importlib
from typing import Any

from .fmt import num, table

__all__ = ["summary_text", "option_rows", "options_text", "analyze_problem", "sweep_points", "KINDS"]

KINDS = ("uncertain", "delay", "dde")


def _cell(d: dict, key: str) -> str:
    flag = d.get(f"{key}_infinite")
    if flag:
        return num(flag * float("inf"))
    v = d.get(key)
    if isinstance(v, list):
        return "[" + ", ".join(_cell({"x": x}, "x") for x in v) + "]"
    return num(v) if isinstance(v, (int, float)) or v is None else str(v)


def summary_text(name: str, entry: dict, timings: dict, failed: bool) -> str:
    """The ``synth solve`` summary of one results.json entry."""
    lines = [f"{name}: {entry.get('title')} (kind {entry.get('kind')})"]
    cols = ["family", "source", "role", "method", "order", "r_min", "r_max", "k", "a_c", "b_c", "tau_a", "tau_s",
            "tau_c", "spectral_abscissa", "delay_margin", "verified"]
    designs = entry["designs"]
    cols = [c for c in cols if any(c in d for d in designs)]
    if designs:
        rows = [[_cell(d, c) for c in cols] for d in designs]
        widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(cols)]
        lines.append("designs:")
        lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(cols, widths)))
        lines += ["  " + "  ".join(v.ljust(w) for v, w in zip(r, widths)) for r in rows]
    else:
        lines.append("designs: none")
    for sweep, pts in entry.get("sweeps", {}).items():
        bad = sum(1 for p in pts if p.get("verified") is not True)
        lines.append(f"sweep {sweep}: {len(pts)} points" + (f", {bad} not certified" if bad else ""))
    if entry["comparisons"]:
        lines.append("thesis vs synth (status policy: synth.report.compare):")
        for c in entry["comparisons"]:
            st = c["status"] + (" (marginal)" if c.get("marginal") else "")
            lines.append(f"  {c['item']}: thesis {c['thesis']}, synth {c['synth']} -> {st} ({c['evidence']})")
    if timings:
        lines.append("timings: " + ", ".join(f"{k} {num(v, 4)} s" for k, v in timings.items()))
    lines.append("status: FAILED (no certified synth design, or a design failed verification)" if failed
                 else "status: ok (every synth design certified by the independent verifier)")
    return "\n".join(lines)


def sweep_points(out: Any) -> tuple[list[dict], int]:
    """JSON points of a sweep and how many of them have no certified design."""
    from ..records import DesignRecord
    from .results import record_json, to_jsonable

    points = list(getattr(out, "points", out))
    if all(isinstance(p, DesignRecord) for p in points):
        return [record_json(p) for p in points], sum(1 for p in points if not p.verified)
    points = to_jsonable(points)  # legacy dict points: verified must be literally True
    return points, sum(1 for p in points if p.get("verified") is not True)


def option_rows(kind: str) -> list[list[Any]]:
    """``[name, type, default, choices, meaning]`` of every ``[synthesis]`` option of ``kind``.

    Generated from :data:`synth.problems.options.OPTIONS`, the declarations that validate problem files.
    """
    from ..problems.options import options_table

    return [[o.name, getattr(o.type, "__name__", str(o.type)), repr(o.default),
             ", ".join(map(str, o.choices)) if o.choices else "", o.help] for o in options_table(kind)]


def options_text(kind: str | None = None) -> str:
    """Markdown-style tables of the options of ``kind`` (every kind that has declarations when ``None``)."""
    from ..errors import ProblemFileError, SynthError

    kinds = [kind] if kind else list(KINDS)
    parts = []
    for k in kinds:
        try:
            rows = option_rows(k)
        except (ProblemFileError, SynthError):
            if kind:
                raise
            continue
        parts.append(f"[synthesis] options of kind = \"{k}\"\n\n"
                     + table(["option", "type", "default", "choices", "meaning"], rows))
    return "\n\n".join(parts)


def _analysis_lines(doc: dict) -> list[str]:
    lines = []
    roots = doc.get("roots") or doc.get("rightmost_roots") or []
    if roots:
        lines.append("rightmost roots: " + ", ".join(
            f"{num(r['re'], 6)}{'+' if r['im'] >= 0 else '-'}{num(abs(r['im']), 6)}j" if isinstance(r, dict)
            else num(r) for r in roots))
    for key in ("spectral_abscissa", "delay_margin"):
        if key in doc:
            v = doc[key]
            flag = doc.get(f"{key}_infinite")
            lines.append(f"{key.replace('_', ' ')}: {num(flag * float('inf')) if flag else num(v)}")
    wins = doc.get("windows")
    if wins is not None:
        lines.append(f"stability windows of the delay scale s in [0, {num(doc.get('s_max'))}]: "
                     + ("none" if not wins else ""))
        for w in wins:
            lo, hi = w.get("lo", w.get("s_lo")), w.get("hi", w.get("s_hi"))
            lines.append(f"  ({num(lo)}, {num(hi)})" + (f"  [{w['certificate']['status']}]"
                                                     if isinstance(w.get("certificate"), dict) else ""))
    for key, cert in doc.items():
        if isinstance(cert, dict) and {"kind", "status", "message"} <= set(cert):
            lines.append(f"certificate {key}: {cert['status']} ({cert['message']})")
    return lines


def analyze_problem(path) -> tuple[str, dict, bool]:
    """Analyse the delay system of a problem file of kind ``"dde"``; return (text, JSON, all certified)."""
    from ..errors import ProblemFileError
    from ..problems import load_problem

    problem = load_problem(path)
    if problem.kind != "dde":
        raise ProblemFileError(f"{path}: field 'kind' must be 'dde' for synth analyze; got {problem.kind!r}")
    try:
        windows = importlib.import_module("synth.verify.windows")
    except ModuleNotFoundError as exc:
        if exc.name != "synth.verify.windows":
            raise
        raise ProblemFileError("synth analyze needs synth.verify.windows, which this synth does not have yet") from None
    opts = dict(problem.synthesis)
    result = windows.analyze_delay_system(problem.system, s_max=float(opts.get("s_max", 4.0)),
                                          count=int(opts.get("count", 6)))
    doc = {"name": problem.name, "title": problem.title, **result.to_json()}
    certs = [v for v in _walk_certificates(doc)]
    ok = bool(certs) and all(c == "certified" for c in certs)
    text = "\n".join([f"{problem.name}: {problem.title} (kind dde)"] + _analysis_lines(doc)
                     + [f"status: {'ok (every certificate certified)' if ok else 'NOT CERTIFIED (see above)'}"])
    return text, doc, ok


def _walk_certificates(obj):
    if isinstance(obj, dict):
        if {"kind", "status", "message"} <= set(obj):
            yield obj["status"]
        for v in obj.values():
            yield from _walk_certificates(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _walk_certificates(v)
