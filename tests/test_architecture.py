"""The plain architecture checks of the code base (issue 9), kept as tests so they stay true.

* no module under ``synth/`` over 450 lines, no function over 80 lines of code (docstring,
  blank and comment lines not counted);
* (``synth.problems`` importing nothing from ``synth.design`` is checked in test_problems.py);
* the comparison words ("reproduced", "differs", "beaten", "erratum") occur only under ``synth/report/``;
* no ``verified``/``certified``/``success`` flag written as a literal ``True`` in ``synth/``;
* no import cycle among ``synth`` modules (imports anywhere in a module, ``TYPE_CHECKING`` blocks
  excepted; a package's ``__init__`` re-exporting its submodules is not counted), except :data:`KNOWN_CYCLES`.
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


# ----------------------------------------------------------------------------- import cycles


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_type_checking(node) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (getattr(test, "id", None) == "TYPE_CHECKING"
                                         or getattr(test, "attr", None) == "TYPE_CHECKING")


def _imports(path: Path, modules: set[str]) -> set[str]:
    """synth modules ``path`` imports anywhere (module level or inside functions; not under TYPE_CHECKING)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()

    def visit(node):
        if _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in modules)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target in modules:
                out.add(target)
            for a in node.names:  # `from . import stages` imports a module
                if f"{target}.{a.name}" in modules:
                    out.add(f"{target}.{a.name}")
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    out.discard(name)
    return out


def import_graph(sources=SOURCES) -> dict[str, set[str]]:
    """``{module: synth modules it imports}`` over ``sources``."""
    modules = {_module_name(p) for p in sources}
    return {_module_name(p): _imports(p, modules) for p in sources}


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return sorted(out)


def _without_packages(graph):
    """Edges into package ``__init__`` modules dropped (a package re-exporting its submodules is not a cycle)."""
    packages = {_module_name(p) for p in SOURCES if p.name == "__init__.py"}
    return {m: {t for t in deps if t not in packages} for m, deps in graph.items()}


def test_import_cycle_finder_sees_a_cycle():
    # the check must be able to fail: a two-module and a three-module cycle
    graph = {"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"e"}, "e": {"c"}, "f": {"a"}}
    assert import_cycles(graph) == [["a", "b"], ["c", "d", "e"]]
    real = import_graph()
    real["synth.systems"] = real["synth.systems"] | {"synth.controllers"}  # controllers imports systems
    assert ["synth.controllers", "synth.systems"] in import_cycles(_without_packages(real))


#: Cycles still present, each with the reason it is left: remove the entry with the cycle (the test fails
#: when an entry is stale, and on any cycle not listed).
KNOWN_CYCLES: set[tuple[str, ...]] = set()


def test_no_import_cycles_among_synth_modules():
    cycles = {tuple(c) for c in import_cycles(_without_packages(import_graph()))}
    new = sorted(cycles - KNOWN_CYCLES)
    assert not new, "import cycles among synth modules:\n" + "\n".join(" <-> ".join(c) for c in new)
    stale = sorted(KNOWN_CYCLES - cycles)
    assert not stale, "KNOWN_CYCLES lists cycles that are gone; delete them:\n" + "\n".join(map(str, stale))
