"""The chapters' code listings show code, not docstrings.

A listing of a package function in a chapter is ``{literalinclude}`` with ``:pyobject:``; when
the function has a docstring of more than a few lines, the listing selects with ``:lines:`` the
signature and the body without the docstring.  This test recomputes that selection from the
package's source, so a listing cannot silently drift when a function changes.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
LISTING = re.compile(r"```\{literalinclude\} (?P<path>\S+)\n(?P<options>(?::[^\n]*\n)*)```")
LONGEST_DOCSTRING = 3     # lines a listing may show of a docstring


def code_lines(source: str, qualname: str) -> tuple[int, str]:
    """(number of lines of the object, ``:lines:`` value that skips its docstring)."""
    node: ast.AST = ast.parse(source)
    for part in qualname.split("."):
        node = next(n for n in ast.iter_child_nodes(node)
                    if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and n.name == part)
    start = min([node.lineno] + [d.lineno for d in node.decorator_list])
    total = node.end_lineno - start + 1
    first = node.body[0]
    if not (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        return total, ""
    doc_from, doc_to = first.lineno - start + 1, first.end_lineno - start + 1
    if doc_to - doc_from + 1 <= LONGEST_DOCSTRING:
        return total, ""
    return total, f"1-{doc_from - 1}, {doc_to + 1}-{total}"


def listings():
    for chapter in sorted(BOOK.glob("*.md")):
        for match in LISTING.finditer(chapter.read_text()):
            options = dict(re.findall(r":(\S+):\s*(.*)", match["options"]))
            if "pyobject" in options:
                yield pytest.param(chapter, match["path"], options,
                                   id=f"{chapter.stem}:{options['pyobject']}")


@pytest.mark.parametrize("chapter, path, options", list(listings()))
def test_listing_skips_a_long_docstring(chapter, path, options):
    source = (chapter.parent / path).resolve().read_text()
    _, expected = code_lines(source, options["pyobject"])
    assert options.get("lines", "") == expected, (
        f"{chapter.name}: listing of {options['pyobject']} should use :lines: {expected!r}")


def test_there_are_listings():
    assert len(list(listings())) >= 10


# ------------------------------------------------------------------- code cells' line length
CODE_CELL = re.compile(r"```\{code-cell\} ipython3\n(?P<body>.*?)```", re.S)
#: the book's code blocks show 88 characters of 11.8 px monospace in the 752 px column
LONGEST_LINE = 88
#: chapters whose visible code is held to LONGEST_LINE
CHECKED = ("intro", "01_introduction", "02_tabular_q", "03_ngnet", "04_argmax",
           "05_chase_task", "06_learning", "07_q_function", "08_reproduction_notes")


def visible_code_lines(text: str):
    """(line, text) of every line of a code cell the page shows (not ``remove-cell`` or
    ``remove-input``), options and YAML header excluded."""
    for match in CODE_CELL.finditer(text):
        lines = match["body"].split("\n")
        header = []
        if lines and lines[0] == "---":
            end = lines.index("---", 1)
            header, lines = lines[1:end], lines[end + 1:]
        while lines and lines[0].startswith(":"):
            header.append(lines.pop(0))
        if any("remove-cell" in h or "remove-input" in h for h in header):
            continue
        first = text[:match.start()].count("\n") + 2
        for k, line in enumerate(lines):
            yield first + k, line


@pytest.mark.parametrize("chapter", CHECKED)
def test_code_lines_fit_the_code_block(chapter):
    text = (BOOK / f"{chapter}.md").read_text()
    long = [(n, len(line)) for n, line in visible_code_lines(text) if len(line) > LONGEST_LINE]
    assert not long, f"{chapter}.md: lines longer than {LONGEST_LINE} characters: {long}"
