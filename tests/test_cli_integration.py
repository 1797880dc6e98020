"""End to end with the real chapter runners and problem files (slow: run with -m slow)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from synth.report.results import read_results, validate_example

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def _synth(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "synth.cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=900)


def test_solve_real_problem_json_validates():
    proc = _synth("solve", "problems/ex3_1.toml", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    name = doc.pop("name")
    assert doc.pop("failed") is False
    validate_example(name, doc)
    assert any(d["source"] == "synth" and d["verified"] for d in doc["designs"])


def test_solve_identical_serial_processes_dask():
    outs = []
    for extra in ([], ["--workers", "2"], ["--scheduler", "local", "--workers", "1"]):
        proc = _synth("solve", "problems/ex3_1.toml", "--json", *extra)
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(proc.stdout)
        doc.pop("timings")
        for d in doc["designs"]:
            d.pop("seconds", None)
        outs.append(doc)
    assert outs[0] == outs[1] == outs[2]


def test_reproduce_only_real(tmp_path):
    proc = _synth("reproduce", "--only", "ex3_1", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    doc = read_results(tmp_path / "results.json")
    assert list(doc["examples"]) == ["ex3_1"]
    assert "ex3_1" in (tmp_path / "README.md").read_text()
