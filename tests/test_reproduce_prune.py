"""A full ``synth reproduce`` leaves no page of a problem it no longer runs; an ``--only`` run touches none."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(tmp_path: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "synth", "reproduce", "--problems", str(tmp_path / "problems"),
                           "--out", str(tmp_path / "out"), "--workers", "1", "--no-progress", *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)


def _setup(tmp_path: Path) -> None:
    (tmp_path / "problems").mkdir()
    shutil.copy(ROOT / "problems" / "dde_window.toml", tmp_path / "problems")
    for d in ("sections", "figures"):
        (tmp_path / "out" / d).mkdir(parents=True)
    (tmp_path / "out" / "sections" / "old.md").write_text("![z](figures/old.png)\n")
    (tmp_path / "out" / "figures" / "old.png").write_bytes(b"")


def test_full_run_removes_pages_of_problems_no_longer_run(tmp_path):
    _setup(tmp_path)
    out = _run(tmp_path)
    assert out.returncode == 0, out.stderr
    assert not (tmp_path / "out" / "sections" / "old.md").exists()
    assert not (tmp_path / "out" / "figures" / "old.png").exists()
    assert (tmp_path / "out" / "sections" / "dde_window.md").exists()
    assert (tmp_path / "out" / "figures" / "dde_window_windows.png").exists()  # linked: kept


def test_only_run_removes_nothing(tmp_path):
    _setup(tmp_path)
    out = _run(tmp_path, "--only", "dde_window")
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "out" / "sections" / "old.md").exists()
    assert (tmp_path / "out" / "figures" / "old.png").exists()
