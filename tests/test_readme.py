"""The README's API examples run as doctests."""

from __future__ import annotations

import doctest
import re
import subprocess
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_doctests():
    pytest.importorskip("control")
    result = doctest.testfile(str(README), module_relative=False, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 10
    assert result.failed == 0


def test_readme_opens_with_the_two_commands_and_ci_runs_the_second():
    text = README.read_text()
    blocks = re.findall(r"```bash\n(.*?)\n```", text, flags=re.S)
    assert blocks[:2] == [
        'python3 -m venv .venv && . .venv/bin/activate && pip install . && synth reproduce',
        'python3 -m venv .venv && . .venv/bin/activate && pip install ".[test]" && python -m pytest -q',
    ]
    assert text.index("```bash") < text.index("## ")  # before any section
    ci = README.parent / ".ci" / "run"
    printed = subprocess.run(["bash", str(ci), "--print"], capture_output=True, text=True, timeout=30)
    assert printed.returncode == 0, printed.stderr
    assert printed.stdout.strip() == blocks[1]  # CI runs the README's test command verbatim
