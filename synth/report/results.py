"""results.json: conversion to JSON, the machine record, schema validation, merging.

Layout (schema: ``results.schema.json`` beside this module)::

    {"version", "command", "generated", "git_commit", "machine",
     "examples": {name: {"title", "kind", "designs", "sweeps", "comparisons", "timings"}}}

Every document is validated against the schema before it is written; a
violation is a bug of whoever produced the entry and raises
:class:`ResultsSchemaError` naming the offending path.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import shutil
import subprocess
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import SynthError
from .._json import to_jsonable as to_jsonable  # re-exported: synth.report.to_jsonable

__all__ = [
    "SCHEMA_PATH", "ResultsSchemaError", "to_jsonable", "machine_info", "git_commit", "example_entry",
    "build_results", "merge_results", "validate_results", "validate_example", "write_results", "read_results", "WrittenResults",
]

#: The JSON Schema (draft 2020-12) of results.json.
SCHEMA_PATH = Path(__file__).with_name("results.schema.json")

_PACKAGES = ("numpy", "scipy", "casadi", "cvxpy", "clarabel", "scs", "matplotlib", "control", "dask")


class ResultsSchemaError(SynthError, RuntimeError):
    """A results document violates ``results.schema.json`` (a bug, not bad input)."""


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _blas() -> dict:
    out: dict[str, Any] = {}
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        out[var] = os.environ.get(var)
    try:
        cfg = np.show_config(mode="dicts")
        out["library"] = cfg.get("Build Dependencies", {}).get("blas", {}).get("name")
    except Exception:  # pragma: no cover - older numpy
        out["library"] = None
    return out


def machine_info() -> dict:
    """CPU model, core counts, Python, platform, package versions, BLAS threads.

    Examples
    --------
    >>> m = machine_info()
    >>> m["cores"] >= 1 and "numpy" in m["packages"]
    True
    """
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count() or 1
    packages = {}
    for name in _PACKAGES:
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count() or 1,
        "usable_cores": usable,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "packages": packages,
        "blas": _blas(),
    }


def git_commit(cwd: str | Path | None = None) -> str | None:
    """The current git commit (with ``+dirty`` if modified), or ``None``."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, timeout=5)
        if out.returncode != 0:
            return None
        sha = out.stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
                               capture_output=True, text=True, timeout=5)
        return sha + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def example_entry(result: Any, problem: Any = None) -> dict:
    """The results.json entry of one :class:`~synth.design.base.ExampleResult`."""
    problem = problem if problem is not None else result.problem
    return to_jsonable({
        "title": getattr(problem, "title", result.name),
        "kind": getattr(problem, "kind", None),
        "designs": list(result.designs),
        "sweeps": dict(result.sweeps),
        "comparisons": list(result.comparisons),
        "timings": dict(result.timings),
    })


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def build_results(examples: Mapping[str, dict], *, command: str, machine: dict | None = None,
                  commit: str | None = None) -> dict:
    """A complete results document from ``{name: example_entry(...)}``."""
    from .. import __version__

    return {
        "version": __version__,
        "command": command,
        "generated": _now(),
        "git_commit": commit,
        "machine": machine if machine is not None else machine_info(),
        "examples": dict(sorted(examples.items())),
    }


def merge_results(old: Mapping | None, new: dict) -> dict:
    """``new`` with the examples of ``old`` that ``new`` neither replaces nor lists as crashed.

    ``crashed`` (name -> error) entries of ``old`` are kept for examples that
    ``new`` did not rerun.

    Examples
    --------
    >>> old = {"examples": {"a": 1, "b": 2}, "crashed": {"c": "E"}}
    >>> merge_results(old, {"examples": {"a": 3}, "crashed": {"b": "F"}})
    {'examples': {'a': 3}, 'crashed': {'c': 'E', 'b': 'F'}}
    """
    old = old or {}
    new_crashed = new.get("crashed", {})
    examples = {**old.get("examples", {}), **new["examples"]}
    examples = {k: v for k, v in sorted(examples.items()) if k not in new_crashed}
    crashed = {k: v for k, v in old.get("crashed", {}).items() if k not in new["examples"]}
    crashed.update(new_crashed)
    out = {**new, "examples": examples}
    out.pop("crashed", None)
    if crashed:
        out["crashed"] = crashed
    return out


def _schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text())


def _raise_first(errors: list, what: str) -> None:
    if errors:
        # the most specific violation: deepest path, then document order
        err = max(errors, key=lambda e: len(e.absolute_path))
        where = "/".join(str(p) for p in err.absolute_path) or "<root>"
        msg = err.message if len(err.message) <= 300 else err.message[:300] + "..."
        raise ResultsSchemaError(
            f"{what} violates its schema at {where}: {msg} ({len(errors)} violation(s) in all)"
        )


def validate_example(name: str, entry: Any) -> None:
    """Validate one ``examples[name]`` entry (see :func:`example_entry`).

    Raises
    ------
    ResultsSchemaError
        The first violation, with its JSON path below ``examples/<name>``.
    """
    import jsonschema

    schema = _schema()
    sub = {"$schema": schema["$schema"], "$defs": schema["$defs"],
           "type": "object",
           "properties": {"examples": {"type": "object", "additionalProperties": {"$ref": "#/$defs/example"}}}}
    _raise_first(list(jsonschema.Draft202012Validator(sub).iter_errors({"examples": {name: entry}})),
                 f"results of {name}")


def validate_results(doc: Any) -> None:
    """Validate ``doc`` against ``results.schema.json``.

    Raises
    ------
    ResultsSchemaError
        The first violation, with its JSON path.
    """
    import jsonschema

    validator = jsonschema.Draft202012Validator(_schema())
    _raise_first(list(validator.iter_errors(doc)), "results.json")


@dataclass(frozen=True)
class WrittenResults:
    """Paths written by :func:`write_results`."""

    results: Path
    schema: Path


def write_results(doc: dict, outdir: str | Path) -> WrittenResults:
    """Validate ``doc``, write ``outdir/results.json`` and copy the schema beside it."""
    doc = to_jsonable(doc)
    validate_results(doc)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / "results.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    tmp.replace(path)
    schema = outdir / "results.schema.json"
    shutil.copyfile(SCHEMA_PATH, schema)
    return WrittenResults(path, schema)


def read_results(path: str | Path) -> dict | None:
    """An existing results.json (``None`` if absent).

    Raises
    ------
    ResultsSchemaError
        The file is not valid JSON or violates the schema.
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ResultsSchemaError(f"{path}: not valid JSON ({exc})") from None
    validate_results(doc)
    return doc
