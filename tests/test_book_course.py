"""The book as a course: every chapter opens with objectives (with prerequisites and a time
estimate) and closes with takeaways, and every figure a chapter draws is numbered and captioned.

The figures are found in the chapters' code cells: a cell that calls a plotting, animation or
explorer function (``plot_*``, ``animate_*``, ``explore*``, ``*_explorer``, ``plt.show``) and
shows its output must carry MyST-NB figure metadata with a name and a caption, which makes
the output a numbered figure.
"""

from __future__ import annotations

import re
from pathlib import Path

import jupytext
import pytest

BOOK = Path(__file__).resolve().parents[1] / "book"
CHAPTERS = sorted(BOOK.glob("0*.md"))
FIGURE_CALL = re.compile(r"\b(plot_\w+|animate_\w+|explore\w*|\w+_explorer|plt\.show)\s*\(")
HIDDEN = {"remove-cell", "remove-output"}


def _admonition(text: str, cls: str) -> str | None:
    """The body of the chapter's ``:::{admonition}`` block with ``:class: cls``, or None."""
    match = re.search(r":::\{admonition\}[^\n]*\n:class: " + cls + r"\n(.*?)\n:::", text, re.S)
    return match.group(1) if match else None


def test_there_are_chapters():
    assert len(CHAPTERS) >= 8


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_opens_with_objectives_and_closes_with_takeaways(path):
    text = path.read_text()
    objectives = _admonition(text, "objectives")
    assert objectives is not None, f"{path.name}: no objectives admonition"
    for part in ("**You will learn**", "**Prerequisites:**", "**Time:**"):
        assert part in objectives, f"{path.name}: objectives without {part}"
    assert re.search(r"\d+ minutes", objectives), f"{path.name}: no time estimate in minutes"
    takeaways = _admonition(text, "takeaways")
    assert takeaways is not None, f"{path.name}: no takeaways admonition"
    assert takeaways.count("\n- ") + takeaways.startswith("- ") >= 2, path.name
    assert text.index(":class: objectives") < text.index(":class: takeaways")
    exercises = text.find("\n## Exercises")
    if exercises >= 0:
        assert text.index(":class: takeaways") < exercises, f"{path.name}: takeaways after " \
                                                             "the exercises"


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_every_figure_is_numbered_and_captioned(path):
    notebook = jupytext.read(path)
    missing, names = [], []
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type != "code" or HIDDEN & set(cell.metadata.get("tags", [])):
            continue
        calls = FIGURE_CALL.findall(cell.source)
        if not calls:
            continue
        figure = cell.metadata.get("mystnb", {}).get("figure", {})
        if not str(figure.get("caption", "")).strip() or not figure.get("name"):
            missing.append(f"cell {index} ({', '.join(sorted(set(calls)))})")
        else:
            names.append(figure["name"])
    assert not missing, f"{path.name}: figures without a name and caption: {missing}"
    assert len(names) == len(set(names)), f"{path.name}: figure names repeat: {names}"


def test_the_check_finds_an_uncaptioned_figure(tmp_path):
    page = tmp_path / "09_planted.md"
    page.write_text("---\njupytext:\n  text_representation:\n    extension: .md\n"
                    "    format_name: myst\n---\n\n# Planted\n\n```{code-cell} ipython3\n"
                    "plotting.plot_learning_curves(runs)\n```\n")
    notebook = jupytext.read(page)
    (cell,) = [c for c in notebook.cells if c.cell_type == "code"]
    assert FIGURE_CALL.search(cell.source)
    assert "mystnb" not in cell.metadata
