"""``synth reproduce``: run every problem file, write results.json, timings.json and the report.

Examples run one after the other (the executor then runs each example's
sweep points) or, with ``--workers N > 1`` (the default is 2 on a machine
with 2 cores), as whole examples in N local processes, longest first.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from pathlib import Path

from .cli import EXIT_FAILED, EXIT_INTERNAL, EXIT_OK, _err, _progress

__all__ = ["cmd_reproduce", "run_examples"]


def _solve_one(problem, executor, progress, debug=False):
    """``(result, entry, error, seconds)`` of one example; an exception becomes ``error`` (one line)."""
    from .api import solve
    from .report.results import example_entry, validate_example

    t0 = time.perf_counter()
    try:
        result = solve(problem, executor=executor, progress=progress)
        entry = example_entry(result, problem)
        validate_example(problem.name, entry)  # a schema violation is a bug of this example
    except Exception as exc:
        if debug:
            traceback.print_exc()
        return None, None, f"{type(exc).__name__}: {' '.join(str(exc).split())}", time.perf_counter() - t0
    return result, entry, None, time.perf_counter() - t0


def _solve_path(path: str):
    """Worker of a parallel reproduce: load and solve one file (a Problem itself does not pickle)."""
    import dataclasses

    from .problems import load_problem

    result, entry, error, seconds = _solve_one(load_problem(path), None, False)
    return (None if result is None else dataclasses.replace(result, problem=None)), entry, error, seconds


def run_examples(problems, args, old_timings):
    """Yield ``(problem, result, entry, error, seconds)`` in ``problems`` order.

    With ``--workers N > 1`` (and no Dask scheduler) whole examples run in N
    local processes, longest first by the previous ``timings.json`` (one BLAS
    thread each); otherwise they run one after the other and the executor
    runs each example's sweep points.
    """
    import dataclasses
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from .executors import _one_blas_thread, get_executor

    if not (args.workers and args.workers > 1 and not args.scheduler):
        with get_executor(args.workers, args.scheduler) as ex:
            for problem in problems:
                print(f"{problem.name}: {problem.title} ...", file=sys.stderr, flush=True)
                yield (problem, *_solve_one(problem, ex, _progress(args), args.debug))
        return
    walls = {k: v.get("wall", 0.0) for k, v in ((old_timings or {}).get("examples") or {}).items()}
    # longest first: the previous wall times, else examples with a sweep, then chapter 2
    order = sorted(problems, key=lambda p: (-walls.get(p.name, 0.0), not p.synthesis.get("sweep"), p.kind != "uncertain"))
    done = {}
    with ProcessPoolExecutor(max_workers=args.workers, initializer=_one_blas_thread) as pool:
        futures = {pool.submit(_solve_path, str(p.path)): p for p in order}
        for fut in as_completed(futures):
            p = futures[fut]
            done[p.name] = fut.result()
            print(f"{p.name}: finished in {done[p.name][3]:.1f} s", file=sys.stderr, flush=True)
    for problem in problems:
        result, entry, error, seconds = done[problem.name]
        yield problem, (None if result is None else dataclasses.replace(result, problem=problem)), entry, error, seconds


def cmd_reproduce(args, command: str) -> int:
    from .api import result_failed, uncertified_designs, uncertified_points
    from .problems import load_problems
    from .report.markdown import write_report
    from .report.results import build_results, build_timings, inputs_commit, merge_results, read_results, \
        timings_entry, write_results, write_timings

    out = Path(args.out)
    problems = load_problems(args.problems, only=args.only)  # every file validated before anything runs
    old = read_results(out / "results.json") if args.only else None
    old_t = json.loads((out / "timings.json").read_text()) if args.only and (out / "timings.json").exists() else None
    entries, times, results, failed, crashed = {}, {}, [], [], {}
    t_all = time.perf_counter()
    if args.workers is None and not args.scheduler:  # whole examples on every core by default
        args.workers = min(2, os.cpu_count() or 1)
    tpath = out / "timings.json"
    order_t = json.loads(tpath.read_text()) if tpath.exists() else None
    for i, (problem, result, entry, error, seconds) in enumerate(run_examples(problems, args, order_t), start=1):
        tag = f"[{i}/{len(problems)}] {problem.name}"
        if error is not None:  # one broken example must not discard the others' work
            crashed[problem.name] = error
            print(f"{tag}: CRASHED after {seconds:.1f} s ({error})", file=sys.stderr, flush=True)
            continue
        entries[problem.name] = entry
        times[problem.name] = {**timings_entry(result), "wall": seconds}
        results.append(result)
        if result_failed(result):
            failed.append(problem.name)
        notes = "".join(f"; sweep {k}: {v} point(s) not certified" for k, v in uncertified_points(result).items())
        if uncertified_designs(result) and not result_failed(result):
            notes += f"; {uncertified_designs(result)} uncertified design(s) kept as findings (see the report)"
        print(f"{tag}: {'FAILED' if result_failed(result) else 'ok'} in {seconds:.1f} s "
              f"(total {time.perf_counter() - t_all:.1f} s){notes}", file=sys.stderr, flush=True)
    new = build_results(entries, command=command, commit=inputs_commit(Path(args.problems).resolve()))
    if crashed:
        new["crashed"] = crashed
    doc = merge_results(old, new)  # an example that crashed now keeps no stale entry from an earlier run
    written = write_results(doc, out)
    timings = write_timings(build_timings(times, command=command, old=old_t), out)
    report = write_report(doc, results, out)
    print(f"wrote {written.results}, {written.schema}, {timings}, {report} and figures under {out / 'figures'}")
    if crashed:
        names = ", ".join(f"{k} ({v})" for k, v in crashed.items())
        print(f"synth: internal error: {len(crashed)} example(s) crashed: {names}"
              + ("" if args.debug else " (run with --debug for the traceback)"), file=sys.stderr)
        return EXIT_INTERNAL
    if failed:
        _err(f"synthesis or verification failed for {failed}; see {report}")
        return EXIT_FAILED
    return EXIT_OK
