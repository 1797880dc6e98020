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

_NOT_PIECES = {"runner"}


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


def _fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, list):
        return f"[{len(x)} values]" if len(x) > 4 else "[" + ", ".join(_fmt(v) for v in x) + "]"
    return str(x).replace("|", "\\|")


#: what one "iteration" counts, per method (the benchmark tables' ``iterations`` column)
ITERATIONS = {
    "casadi (chapter 3)": "outer trust-region iterations, one NLP solve each, per start",
    "nelder-mead": "evaluations of the spectral abscissa (function evaluations, not simplex steps)",
    "bfgs": "BFGS iterations (one line search each) plus gradient-sampling iterations",
    "hybrid": "Nelder-Mead evaluations (<= 2 free parameters) or BFGS + gradient-sampling iterations",
    "cpp": "continuous pole placement steps (one gain update from the root sensitivities, Algorithm 3.1)",
    "LMI (chapter 2)": "conic-solver iterations summed over the bisection's SDP solves (`solves` counts the solves)",
}


def bench_markdown(report: BenchReport, *, command: str = "synth bench") -> str:
    """``bench.md``: machine, then one table per piece (columns = union of row keys)."""
    m = report.machine
    pk = ", ".join(f"{k} {v}" for k, v in m.get("packages", {}).items() if v)
    blas = m.get("blas", {})
    lines = [
        "# synth benchmarks",
        "",
        f"- command: `{command}`; repeats: {report.repeats}{' (quick)' if report.quick else ''}; "
        "times are medians over the repeats",
        f"- machine: {m.get('cpu')}, {m.get('cores')} cores ({m.get('usable_cores')} usable), "
        f"Python {m.get('python')}, {m.get('platform')}",
        f"- BLAS: {blas.get('library')}; threads: "
        + ", ".join(f"{k}={blas.get(k)}" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")),
        f"- packages: {pk}",
        "- the machine is shared (2 cores, several jobs): absolute times are noisy; compare ratios of rows "
        "measured side by side in one run",
        "",
        "**Definitions.** `repeats`: how many times each case was run (median_s / min_s over them). "
        + " ".join(f"`iterations` ({k}): {v}." for k, v in ITERATIONS.items()),
        "",
    ]
    for name, rows in report.pieces.items():
        lines += [f"## {name}", "", f"({report.seconds.get(name, 0.0):.1f} s wall clock)", ""]
        cols: list[str] = []
        for r in rows:
            cols += [k for k in r if k not in cols and k != "times"]
        first = [c for c in ("case", "method", "n", "median_s", "min_s", "repeats") if c in cols]
        cols = first + [c for c in cols if c not in first]
        if not rows:
            lines += ["No rows.", ""]
            continue
        lines.append("| " + " | ".join(cols) + " |")
        lines.append("|" + "---|" * len(cols))
        lines += ["| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows]
        lines.append("")
    if report.errors:
        lines += ["## Failed pieces", ""]
        lines += [f"- `{n}`: {e}" for n, e in report.errors.items()]
        lines.append("")
    if not report.pieces and not report.errors:
        lines += ["No benchmark pieces found in synth/bench/.", ""]
    return "\n".join(lines)


def write_bench(report: BenchReport, outdir: str | Path, *, command: str = "synth bench") -> tuple[Path, Path]:
    """Write ``outdir/bench.md`` and ``outdir/bench.json``; return their paths."""
    from ..report.results import to_jsonable

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    md = outdir / "bench.md"
    js = outdir / "bench.json"
    md.write_text(bench_markdown(report, command=command))
    doc = {"command": command, "repeats": report.repeats, "quick": report.quick, "machine": report.machine,
           "pieces": report.pieces, "errors": report.errors, "seconds": report.seconds}
    js.write_text(json.dumps(to_jsonable(doc), indent=2, allow_nan=False) + "\n")
    return md, js
