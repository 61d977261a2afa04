"""One docstring dialect: Google style with reST markup, as the docs build (napoleon, warnings
as errors) reads it, with no shim in between. These checks catch, without building the docs,
the four habits from elsewhere that do not parse (``docs/CONTRIBUTING.md``)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(
    p for pkg in ("auv_gym", "controllers", "benchmarks") for p in (ROOT / pkg).rglob("*.py")
)

# inline literals, roles and interpreted text: where a bar or a colon is markup, not prose
_PROTECTED = re.compile(r"``.+?``|:[\w:+.-]+:`[^`]*`|`[^`]*`_{0,2}")
_HEADING = re.compile(r"^\s*#{1,6}\s+\S")
_PIPE_RULE = re.compile(r"^\s*\|?\s*:?-{3,}:?\s*\|")
_BAR = re.compile(r"(?:^|(?<=[\s(\[{'\"-]))\|(?=\S)")


def _docstrings(tree: ast.AST) -> list[tuple[int, str]]:
    """``(line, text)`` of every module, class and function docstring."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=True)
            if doc is not None:
                out.append((node.body[0].lineno, doc))
    return out


def _public(target: ast.expr) -> bool:
    name = target.id if isinstance(target, ast.Name) else getattr(target, "attr", "_")
    return not name.startswith("_")


def _attribute_first_lines(tree: ast.AST, source: list[str]) -> list[tuple[int, str]]:
    """First lines of the docstrings Sphinx reads for public attributes: a ``#:`` comment
    block above an assignment, a string right after one, and a property's docstring."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and any(
            isinstance(d, ast.Name) and d.id in ("property", "cached_property")
            for d in node.decorator_list
        ):
            doc = ast.get_docstring(node, clean=True)
            if doc and not node.name.startswith("_"):
                out.append((node.lineno, doc.splitlines()[0]))
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        for k, stmt in enumerate(body):
            if not isinstance(stmt, ast.Assign | ast.AnnAssign):
                continue
            targets = stmt.targets if isinstance(stmt, ast.Assign) else [stmt.target]
            if not any(_public(t) for t in targets):
                continue
            i = stmt.lineno - 2  # the line above, 0-based
            first = None
            while i >= 0 and source[i].strip().startswith("#:"):
                first, i = source[i].strip()[2:].strip(), i - 1
            if first is not None:
                out.append((i + 2, first))
            after = body[k + 1] if k + 1 < len(body) else None
            if (
                isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)
            ):
                out.append((after.lineno, after.value.value.strip().splitlines()[0]))
    return out


def _problems(path: Path) -> list[str]:
    text = path.read_text()
    where = path.relative_to(ROOT)
    tree = ast.parse(text)
    found = []
    for line, doc in _docstrings(tree):
        in_literal = False
        for k, raw in enumerate(doc.splitlines()):
            if raw.rstrip().endswith("::"):
                in_literal = True
                continue
            if in_literal and (not raw.strip() or raw.startswith(" ")):
                continue
            in_literal = False
            if _HEADING.match(raw) or _PIPE_RULE.match(raw):
                found.append(f"{where}:{line + k}: Markdown heading or table: {raw.strip()}")
            if _BAR.search(_PROTECTED.sub("", raw)):
                found.append(f"{where}:{line + k}: bare |...| (write ``|x|``): {raw.strip()}")
    for line, first in _attribute_first_lines(tree, text.splitlines()):
        if ":" in _PROTECTED.sub("", first):
            found.append(f"{where}:{line}: napoleon reads 'words:' as a type: {first}")
    return found


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_docstrings_are_one_dialect(path):
    assert _problems(path) == []


def test_the_checks_catch_each_habit(tmp_path):
    """Each habit, written on purpose, is reported (the checks can fail)."""
    bad = tmp_path / "bad.py"
    bad.write_text(
        '"""Module.\n\n## Description\n| a | b |\n|---|---|\n\nmax |roll| here.\n"""\n\n'
        "#: Allocation matrix (6, 8): column i.\nA = 1\n"
    )
    found = "\n".join(_problems_at(bad))
    assert "bad.py:3: Markdown heading" in found and "bad.py:5: Markdown heading" in found
    assert "bad.py:7: bare |...|" in found
    assert "bad.py:10: napoleon reads 'words:' as a type" in found
    good = tmp_path / "good.py"
    good.write_text(
        '"""Module.\n\n.. rubric:: Description\n\nmax ``|roll|`` here.\n\nUsage::\n\n'
        '    auv-bench run X\n        --out Y\n"""\n\n'
        "#: Allocation matrix (6, 8) -- column i.\nA = 1\n"
    )
    assert _problems_at(good) == []


def _problems_at(path: Path) -> list[str]:
    global ROOT
    saved, ROOT = ROOT, path.parent
    try:
        return _problems(path)
    finally:
        ROOT = saved
