"""Run every benchmark piece and write ``bench.md`` / ``bench.json``.

A piece is a module ``synth.bench.<name>`` with ``run(repeats=...) ->
list[dict]``: one row per measured case, e.g. ``{"case": ..., "method": ...,
"median_s": ..., ...}``.  A row may instead carry the raw wall-clock samples
as ``"times"`` (list of seconds); the runner then adds ``median_s``,
``min_s`` and ``repeats``.  A piece that raises is recorded as failed and the
others still run.
"""

from __future__ import annotations

import importlib
import inspect
import json
import pkgutil
import statistics
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..errors import InvalidValueError

__all__ = ["BenchReport", "discover_pieces", "run_benchmarks", "write_bench", "bench_markdown"]

_NOT_PIECES = {"runner", "render"}


@dataclass(frozen=True)
class BenchReport:
    """Results of one ``synth bench`` run.

    Attributes
    ----------
    machine : dict
        :func:`synth.report.results.machine_info`.
    repeats : int
    quick : bool
    pieces : dict
        ``name -> list of rows`` (rows JSON-ready, medians filled in).
    errors : dict
        ``name -> one-line error`` for pieces that raised.
    seconds : dict
        Wall-clock seconds per piece.
    """

    machine: dict
    repeats: int
    quick: bool
    pieces: dict[str, list[dict]] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return not self.errors


def discover_pieces() -> list[str]:
    """Names of the benchmark pieces present in :mod:`synth.bench`, sorted."""
    import synth.bench as pkg

    return sorted(m.name for m in pkgutil.iter_modules(pkg.__path__)
                  if not m.name.startswith("_") and m.name not in _NOT_PIECES)


def _finish_row(row: dict) -> dict:
    row = dict(row)
    times = row.get("times")
    if isinstance(times, (list, tuple)) and times and all(isinstance(t, (int, float)) for t in times):
        row.setdefault("median_s", statistics.median(times))
        row.setdefault("min_s", min(times))
        row.setdefault("repeats", len(times))
    return row


def _call(run: Callable, repeats: int, quick: bool):
    params = inspect.signature(run).parameters
    kwargs: dict[str, Any] = {"repeats": repeats}
    if "quick" in params or any(p.kind is p.VAR_KEYWORD for p in params.values()):
        kwargs["quick"] = quick
    return run(**kwargs)


def run_benchmarks(*, repeats: int = 5, quick: bool = False, only: list[str] | None = None,
                   echo: Callable[[str], None] | None = None) -> BenchReport:
    """Run the benchmark pieces (all, or ``only``) with ``repeats`` repetitions each.

    Raises
    ------
    InvalidValueError
        ``repeats < 1`` or an unknown piece name in ``only``.
    """
    from ..report.results import machine_info, to_jsonable

    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise InvalidValueError(f"repeats must be a positive integer; got {repeats!r}")
    names = discover_pieces()
    if only:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise InvalidValueError(f"unknown benchmark piece(s) {unknown}; available: {names}")
        names = [n for n in names if n in only]
    pieces, errors, seconds = {}, {}, {}
    for name in names:
        if echo:
            echo(f"bench {name} ...")
        t0 = time.perf_counter()
        try:
            module = importlib.import_module(f"synth.bench.{name}")
            rows = _call(module.run, repeats, quick)
            pieces[name] = [to_jsonable(_finish_row(r)) for r in rows]
        except Exception as exc:  # a broken piece must not hide the others
            errors[name] = f"{type(exc).__name__}: {exc}"
            last = traceback.extract_tb(exc.__traceback__)[-1:]
            if last:
                errors[name] += f" (at {Path(last[0].filename).name}:{last[0].lineno})"
        seconds[name] = time.perf_counter() - t0
    return BenchReport(machine_info(), repeats, quick, pieces, errors, seconds)


def _doc(report: BenchReport, command: str) -> dict:
    return {"command": command, "repeats": report.repeats, "quick": report.quick, "machine": report.machine,
            "pieces": report.pieces, "errors": report.errors, "seconds": report.seconds}


def bench_markdown(report: BenchReport, *, command: str = "synth bench", outdir: str | Path | None = None) -> str:
    """``bench.md``: machine, definitions, per-piece tables (:func:`synth.bench.render.render_markdown`)."""
    from .render import render_markdown

    return render_markdown(_doc(report, command), command=command, outdir=outdir)


def write_bench(report: BenchReport, outdir: str | Path, *, command: str = "synth bench") -> tuple[Path, Path]:
    """Write ``outdir/bench.md`` (with its performance-profile figure) and ``outdir/bench.json``; return their paths."""
    from ..report.results import to_jsonable

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    md = outdir / "bench.md"
    js = outdir / "bench.json"
    md.write_text(bench_markdown(report, command=command, outdir=outdir))
    doc = _doc(report, command)
    js.write_text(json.dumps(to_jsonable(doc), indent=2, allow_nan=False) + "\n")
    return md, js
