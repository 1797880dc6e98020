"""The ``synth`` command line.

::

    synth solve PROBLEM.toml [--method M] [--json] [--workers N] [--scheduler ADDR]
    synth reproduce [--only NAME ...] [--workers N] [--scheduler ADDR] [--problems DIR] [--out DIR]
    synth sweep fig3_10|fig3_11|fig3_11_swap|fig3_14 [--grid KEY=START:STOP:NUM | KEY=V1,V2,...] [--workers N] [--json]
    synth bench [--quick] [--repeats N] [--only PIECE ...] [--out DIR]
    synth options [KIND]
    synth analyze PROBLEM.toml [--json] [--figure FILE.png]

Exit codes: 0 success; 1 bad input (one line on stderr naming the file and
field); 2 a synthesis or verification failed (the failed result is printed);
64 bad command-line usage; 70 internal error (``--debug`` shows the
traceback); 130 interrupted.  ``reproduce`` keeps going past an example that
raises: it is listed under ``crashed`` in results.json and the report, and
the exit code is 70.  ``sweep`` exits 2 when a point has no certified
design.  Progress is a bar on a terminal and one line per finished step
(with the elapsed time) otherwise; ``--no-progress`` silences both.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import shlex
import sys
import traceback
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import InvalidValueError, SynthError

__all__ = ["main", "parse_grid", "EXIT_OK", "EXIT_INPUT", "EXIT_FAILED", "EXIT_USAGE", "EXIT_INTERNAL"]

from ._cli_common import EXIT_FAILED, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from ._cli_common import _err as _err
from ._cli_common import _progress as _progress

SWEEPS = ("fig3_10", "fig3_11", "fig3_11_swap", "fig3_14")
GRID_KEYS = ("a", "tau_a", "tau_s", "tau_c")


class UsageError(SynthError, ValueError):
    """Bad command-line usage."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 64, no usage dump
        raise UsageError(f"{message} (see '{self.prog} --help')")



def parse_grid(specs: Sequence[str] | None) -> dict[str, list[float]] | None:
    """Parse ``--grid`` options: ``KEY=START:STOP:NUM`` (inclusive linspace) or ``KEY=V1,V2,...``.

    Raises
    ------
    UsageError
        Unknown key, malformed value, ``NUM < 1``, a non-finite value or a negative delay.

    Examples
    --------
    >>> parse_grid(["a=1:2:3", "tau_s=0.1,0.2"])
    {'a': [1.0, 1.5, 2.0], 'tau_s': [0.1, 0.2]}
    >>> parse_grid(["tau_x=1,2"])
    Traceback (most recent call last):
    ...
    synth.cli.UsageError: --grid tau_x=1,2: unknown key 'tau_x'; expected one of ('a', 'tau_a', 'tau_s', 'tau_c')
    """
    if not specs:
        return None
    grid: dict[str, list[float]] = {}
    for spec in specs:
        key, sep, val = spec.partition("=")
        key = key.strip()
        if not sep:
            raise UsageError(f"--grid {spec}: expected KEY=START:STOP:NUM or KEY=V1,V2,...")
        if key not in GRID_KEYS:
            raise UsageError(f"--grid {spec}: unknown key {key!r}; expected one of {GRID_KEYS}")
        try:
            if ":" in val:
                start, stop, num = val.split(":")
                if int(num) < 1 or str(int(num)) != num.strip():
                    raise ValueError
                values = np.linspace(float(start), float(stop), int(num)).tolist()
            else:
                values = [float(v) for v in val.split(",")]
        except ValueError:
            raise UsageError(
                f"--grid {spec}: expected KEY=START:STOP:NUM (NUM a positive integer) or KEY=V1,V2,..."
            ) from None
        if not all(np.isfinite(values)):
            raise UsageError(f"--grid {spec}: values must be finite")
        if key.startswith("tau") and min(values) < 0:
            raise UsageError(f"--grid {spec}: delays must be non-negative")
        grid[key] = values
    return grid


# ----------------------------------------------------------------------------- output helpers


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return str(x)


def _summary(result, entry: dict, failed: bool, outcomes=(), structure: str = "") -> str:
    from .report.front import summary_text

    return summary_text(result.name, entry, dict(getattr(result, "timings", {})), failed, outcomes, structure)


# ----------------------------------------------------------------------------- commands


def _cmd_solve(args) -> int:
    from .api import result_failed, solve
    from .executors import get_executor
    from .problems import load_problem
    from .report.results import example_entry, validate_example

    problem = load_problem(args.problem)
    with get_executor(args.workers, args.scheduler) as ex:
        result = solve(problem, method=args.method, executor=ex, progress=_progress(args))
    entry = example_entry(result, problem)
    validate_example(result.name, entry)
    outcomes = tuple(getattr(result, "outcomes", ()))
    unmet = [o for o in outcomes if not o.met]
    failed = result_failed(result) or bool(unmet)
    structure = _structure_text(result)
    if args.json:
        print(json.dumps({"name": result.name, "failed": failed, "structure": structure,
                          "outcomes": [o.to_json() for o in outcomes], **entry}, indent=2, allow_nan=False))
    else:
        print(_summary(result, entry, failed, outcomes, structure))
    for o in unmet:
        print(f"synth: objective {o.objective} {o.value}: {o.reason}", file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK


def _structure_text(result) -> str:
    """The controller structure the objectives used (``info["structure"]["text"]`` of their records)."""
    for d in result.designs:
        text = (d.info.get("structure") or {}).get("text") if isinstance(d.info.get("structure"), dict) else None
        if text:
            return text
    return ""


def _cmd_sweep(args) -> int:
    from .executors import get_executor
    from .report.results import validate_example

    grid = parse_grid(args.grid)
    try:
        sweeps = importlib.import_module("synth.design.delay.sweeps")
    except ModuleNotFoundError as exc:
        if exc.name not in ("synth.design.delay.sweeps", "synth.design.delay"):
            raise
        raise InvalidValueError("sweeps are not available: module synth.design.delay.sweeps is missing") from None
    if not hasattr(sweeps, "run_sweep"):
        raise InvalidValueError("sweeps are not available: synth.design.delay.sweeps defines no run_sweep()")
    with get_executor(args.workers, args.scheduler) as ex:
        params = inspect.signature(sweeps.run_sweep).parameters
        if "grid" in params:  # the contract: run_sweep(name, *, grid=None, executor, progress)
            out = sweeps.run_sweep(args.name, grid=grid, executor=ex, progress=_progress(args))
        else:  # fallback: run_sweep(items, executor) with <name>_items(values, ...) builders
            out = _sweep_from_items(sweeps, args.name, grid, ex, _progress(args))
    from .report.front import sweep_points

    points, bad = sweep_points(out)
    if points and all("certificate" in p for p in points):
        validate_example(args.name, {"title": args.name, "kind": "delay", "designs": [],
                                     "sweeps": {args.name: points}, "facts": {}, "comparisons": []})
    doc = {"sweep": args.name, "grid": grid, "points": points, "uncertified": bad}
    if args.out:
        path = Path(args.out)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    if args.json:
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        cols: list[str] = []
        for p in points:
            cols += [k for k in p if k not in cols and not isinstance(p[k], (dict, list))]
        print(f"sweep {args.name}: {len(points)} points")
        print("  ".join(cols))
        for p in points:
            print("  ".join(_fmt(p.get(c)) for c in cols))
    if bad or getattr(out, "success", True) is False:
        _err(f"sweep {args.name}: {bad} of {len(points)} point(s) have no certified design")
        return EXIT_FAILED
    return EXIT_OK


def _cmd_options(args) -> int:
    from .report.front import options_text

    print(options_text(args.kind))
    if args.kind in (None, "delay", "uncertain"):
        print(_objectives_text(args.kind))
    return EXIT_OK


def _objectives_text(kind: str | None) -> str:
    """The objectives of the registry (name, kinds, success criterion) and the controller structures."""
    from .objectives import OBJECTIVES

    lines = ["", "objectives (synthesis.objective; each run ends with an outcome: met | not met | marginal):"]
    lines += [f"  {o.name:17s} [{', '.join(o.kinds)}] met iff {o.criterion}" for o in OBJECTIVES.values()
              if kind is None or kind in o.kinds]
    if kind in (None, "delay"):
        lines += ["", "structures (synthesis.family or synthesis.structure; every entry free unless [synthesis.fixed]):",
                  "  static            u = K y, K (m x p)",
                  "  dynamic           z' = Ac z + Bc y, u = Cc z + Dc y of order `order`; biproper = false fixes Dc = 0",
                  "  artificial-delay  xc' = Ac xc(t - tau_c) + Bc y, u = Cc xc(t - tau_a); Cc = I fixed",
                  "  (synth solve prints the structure actually used: which entries are free, which fixed)"]
    return "\n".join(lines)


def _cmd_analyze(args) -> int:
    from .report.front import analyze_problem

    text, doc, ok = analyze_problem(args.problem, figure=args.figure)
    print(json.dumps(doc, indent=2, allow_nan=False) if args.json else text)
    return EXIT_OK if ok else EXIT_FAILED


#: grids used when ``--grid`` is not given (fallback path only): the swept key and its values
DEFAULT_GRIDS = {
    "fig3_10": ("a", np.linspace(1.0, 3.5, 11).tolist()),   # thesis Fig. 3.10: a from 1 to 3.5
    "fig3_11": ("tau_a", np.linspace(0.0, 0.5, 11).tolist()),
    "fig3_11_swap": ("tau_s", np.linspace(0.0, 0.5, 11).tolist()),   # tau_c = tau_a: the tau_c = tau_a claim
    "fig3_14": ("tau_c", np.linspace(0.0, 0.5, 11).tolist()),
}


def _sweep_from_items(sweeps, name: str, grid: dict | None, executor, progress: bool) -> list:
    key, values = DEFAULT_GRIDS[name]
    grid = dict(grid or {})
    values = grid.pop(key, values)
    fixed = {}
    for k, v in grid.items():
        if len(v) != 1:
            raise UsageError(f"--grid {k}: sweep {name} varies {key} only; give one value for {k}")
        fixed[k] = v[0]
    builder = getattr(sweeps, f"{name}_items")
    accepted = inspect.signature(builder).parameters
    unknown = sorted(set(fixed) - set(accepted))
    if unknown:
        raise UsageError(f"--grid {unknown[0]}: sweep {name} sweeps {key}; it takes no fixed {unknown[0]}")
    items = builder(values, **fixed)
    return executor.map(sweeps.run_point, items, progress=progress, desc=name)


def _cmd_bench(args, command: str) -> int:
    from .bench.runner import run_benchmarks, write_bench
    from .executors import blas_threads

    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 5)
    with blas_threads(1):  # both tools measured on one BLAS thread (default threads oversubscribe 2 cores)
        report = run_benchmarks(repeats=repeats, quick=args.quick, only=args.only,
                                echo=lambda s: print(s, file=sys.stderr, flush=True))
    md, js = write_bench(report, args.out, command=command)
    print(f"wrote {md} and {js} ({len(report.pieces)} piece(s) ok, {len(report.errors)} failed)")
    if report.errors:
        for name, msg in report.errors.items():
            _err(f"benchmark {name} failed: {msg}")
        return EXIT_FAILED
    return EXIT_OK


# ----------------------------------------------------------------------------- parser and main


def _positive_int(text: str) -> int:
    try:
        val = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer; got {text!r}") from None
    if val < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer; got {text!r}")
    return val


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``synth``."""
    from . import __version__

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of internal errors")
    def parallel(workers_default: str) -> argparse.ArgumentParser:
        par = argparse.ArgumentParser(add_help=False)
        par.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                         help=f"local worker processes (default: {workers_default})")
        par.add_argument("--scheduler", default=None, metavar="ADDR",
                         help="Dask scheduler tcp://host:port, or 'local' for a new LocalCluster")
        par.add_argument("--no-progress", action="store_true", help="no progress bars")
        return par

    par = parallel("serial")

    p = _Parser(prog="synth", description="Robust controller synthesis: static vs dynamic state feedback "
                "under uncertainty and feedback delay (problem -> synthesis -> verification -> report).",
                parents=[common])
    p.set_defaults(debug=False)
    p.add_argument("--version", action="version", version=f"synth {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    s = sub.add_parser("solve", parents=[common, par], help="synthesize and verify one problem file")
    s.add_argument("problem", metavar="PROBLEM.toml")
    s.add_argument("--method", default=None, help="override synthesis.method (where the runner declares it)")
    s.add_argument("--json", action="store_true", help="print the result as JSON")

    r = sub.add_parser("reproduce", parents=[common, parallel("min(2, CPU count), see synth.reproduce.default_workers; "
                                                              "1 runs serially")],
                       help="run every problem; write reports/")
    r.add_argument("--only", nargs="+", metavar="NAME", help="run only these examples (merged into results.json); "
                   "the name robust runs the robust section (synth.report.robust)")
    r.add_argument("--problems", default="problems", metavar="DIR", help="problem files (default: problems)")
    r.add_argument("--out", default="reports", metavar="DIR", help="output directory (default: reports)")

    w = sub.add_parser("sweep", parents=[common, par], help="a parameter sweep of chapter 3")
    w.add_argument("name", choices=SWEEPS)
    w.add_argument("--grid", action="append", metavar="KEY=START:STOP:NUM",
                   help=f"grid of one of {', '.join(GRID_KEYS)}; or KEY=V1,V2,...; repeatable")
    w.add_argument("--json", action="store_true", help="print the points as JSON")
    w.add_argument("--out", default=None, metavar="FILE.json", help="also write the points to this file")

    b = sub.add_parser("bench", parents=[common], help="run the benchmark suite; write reports/bench.md")
    b.add_argument("--quick", action="store_true", help="small cases, 1 repeat unless --repeats")
    b.add_argument("--repeats", type=_positive_int, default=None, metavar="N", help="repeats (default 5)")
    b.add_argument("--only", nargs="+", metavar="PIECE", help="run only these pieces")
    b.add_argument("--out", default="reports", metavar="DIR", help="output directory (default: reports)")

    o = sub.add_parser("options", parents=[common], help="list every [synthesis] option: type, default, meaning")
    o.add_argument("kind", nargs="?", default=None, metavar="KIND", help="problem kind (default: all kinds)")

    z = sub.add_parser("analyze", parents=[common], help="analyse a delay system (problem kind 'dde')")
    z.add_argument("problem", metavar="PROBLEM.toml")
    z.add_argument("--json", action="store_true", help="print the analysis as JSON")
    z.add_argument("--figure", default=None, metavar="FILE.png",
                   help="chapter-2 / max-robust-region files: draw the certified region tau_bar(r) there")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``synth`` command; return the exit code (never raises)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = "synth " + " ".join(shlex.quote(a) for a in argv)
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        debug = args.debug
        if args.command is None:
            build_parser().print_help()
            return EXIT_USAGE
        if args.command == "solve":
            return _cmd_solve(args)
        if args.command == "reproduce":
            from .reproduce import cmd_reproduce

            return cmd_reproduce(args, command)
        if args.command == "sweep":
            return _cmd_sweep(args)
        if args.command == "options":
            return _cmd_options(args)
        if args.command == "analyze":
            return _cmd_analyze(args)
        return _cmd_bench(args, command)
    except UsageError as exc:
        _err(exc)
        return EXIT_USAGE
    except KeyboardInterrupt:
        _err("interrupted")
        return EXIT_INTERRUPTED
    except Exception as exc:
        from .report.results import ResultsSchemaError

        if isinstance(exc, (SynthError, ValueError, OSError)) and not isinstance(exc, ResultsSchemaError):
            if debug:
                traceback.print_exc()
            _err(exc)
            return EXIT_INPUT
        if debug:
            traceback.print_exc()
        print(f"synth: internal error: {type(exc).__name__}: {' '.join(str(exc).split())}"
              + ("" if debug else " (run with --debug for the traceback)"), file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
