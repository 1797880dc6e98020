"""The plain architecture checks of the code base (issue 9), kept as tests so they stay true.

* no module under ``synth/`` over 450 lines, no function over 80 lines of code (docstring,
  blank and comment lines not counted);
* (``synth.problems`` importing nothing from ``synth.design`` is checked in test_problems.py);
* the comparison words ("reproduced", "differs", "beaten", "erratum") occur only under ``synth/report/``;
* no ``verified``/``certified``/``success`` flag written as a literal ``True`` in ``synth/``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "synth").rglob("*.py"))


def _code_lines(node, text: str) -> int:
    """Lines of a function without its docstring, blank lines and comment lines."""
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
            and isinstance(body[0].value.value, str):
        body = body[1:]
    if not body:
        return 1
    lines = text.splitlines()[body[0].lineno - 1:node.end_lineno]
    return 1 + sum(1 for ln in lines if ln.strip() and not ln.strip().startswith("#"))


def test_sources_found():
    assert len(SOURCES) > 40


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_module_and_function_sizes(path):
    text = path.read_text()
    assert text.count("\n") <= 450, f"{path.name}: {text.count(chr(10))} lines > 450"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = _code_lines(node, text)
            assert length <= 80, f"{path.name}:{node.lineno} {node.name} has {length} lines of code > 80"


_WORDS = re.compile(r"\b(reproduced|differs|beaten|erratum)\b")


@pytest.mark.parametrize("path", [p for p in SOURCES if "report" not in p.relative_to(ROOT).parts],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_status_words_only_in_report(path):
    hits = [f"{path.name}:{i}: {line.strip()}" for i, line in enumerate(path.read_text().splitlines(), 1)
            if _WORDS.search(line)]
    assert not hits, "status words outside synth/report:\n" + "\n".join(hits)


_LITERAL = re.compile(r"""\b(verified|certified|success|ok)["']?\s*[:=]\s*True\b""")


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_literal_verification_flags(path):
    hits = [f"{path.name}:{i}: {line.strip()}" for i, line in enumerate(path.read_text().splitlines(), 1)
            if _LITERAL.search(line) and ">>>" not in line]
    assert not hits, "a verification flag written as a literal True:\n" + "\n".join(hits)
