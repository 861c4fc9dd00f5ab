"""tools/live_chapters.py: the chapters converted for JupyterLab (live) and for download."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import nbformat
import pytest
from _browser import load_tool

ROOT = Path(__file__).resolve().parents[1]

pytest.importorskip("jupytext")
pytest.importorskip("myst_nb")
pytest.importorskip("pybtex")


live = load_tool("live_chapters")
INDEX = live.BookIndex.build()
WORKS = live.read_bibliography()
CHAPTERS = [ROOT / f"{doc}.md" for doc, number in live.toc_documents() if number is not None]
SPHINX_MARKUP = re.compile(
    r"\{(glue(?::\w+)?|cite(?::\w+)?|exercise|solution(?:-start|-end)?|literalinclude|ref|numref|doc)\}"
)


def _markdown(notebook) -> str:
    return "\n".join(c.source for c in notebook.cells if c.cell_type == "markdown")


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda p: p.stem)
def test_live_form_has_no_sphinx_markup_and_every_expression_names_a_glue(chapter):
    notebook = live.live_notebook(chapter, INDEX, WORKS)
    text = _markdown(notebook)
    assert not SPHINX_MARKUP.findall(text), f"left in {chapter.name}: {set(SPHINX_MARKUP.findall(text))}"
    code = "\n".join(c.source for c in notebook.cells if c.cell_type == "code")
    names = re.findall(r'\{eval\}`glued\("([^"]+)", "[^"]*"\)`', text)
    source = chapter.read_text(encoding="utf8")
    assert len(names) == len(re.findall(r"\{glue(?::text)?\}`", source))
    # glued under a literal name (also in a loop over names), or under an f-string pattern
    patterns = [re.compile(re.sub(r"\\\{[^}]*\\\}", ".+", re.escape(f)) + "$")
                for f in re.findall(r"glue\(\s*f[\"']([^\"']+)[\"']", code)]
    unknown = sorted({n for n in names if f'"{n}"' not in code and f"'{n}'" not in code
                      and not any(p.match(n) for p in patterns)})
    assert not unknown, f"inline expressions name values no cell glues: {unknown}"
    assert notebook.cells[0].cell_type == "code" and "myst_nb.glue = _recording_glue" in notebook.cells[0].source


def test_exercises_and_solutions_are_numbered_as_in_the_book():
    chapter = ROOT / "book" / "02_tabular_q.md"
    text = _markdown(live.live_notebook(chapter, INDEX, WORKS))
    exercises = re.findall(r"\{admonition\} (Exercise 2\.\d+)", text)
    solutions = re.findall(r"\{admonition\} Solution to (Exercise 2\.\d+)", text)
    n = len(re.findall(r"\{exercise\}", chapter.read_text(encoding="utf8")))
    assert exercises == [f"Exercise 2.{k}" for k in range(1, n + 1)]
    assert solutions == exercises  # every exercise of this chapter has its worked solution


def test_citations_are_author_year_and_listed():
    converter = live.Converter("x", INDEX, WORKS, ROOT / "book", lambda n, s: n, lambda n: n)
    text = converter.markdown("As {cite:t}`tamakoshi2002` show, and others {cite}`watkins1992,tan1993`.")
    assert text == ("As Tamakoshi and Ishii [2002] show, and others "
                    "[Watkins and Dayan, 1992; Tan, 1993].")
    references = converter.references()
    assert references.startswith("## References")
    order = [references.index(label) for label in
             ("[Tamakoshi and Ishii, 2002]", "[Tan, 1993]", "[Watkins and Dayan, 1992]")]
    assert order == sorted(order)  # by author, as the bibliography
    with pytest.raises(KeyError, match="nosuchkey"):
        converter.markdown("{cite}`nosuchkey`")


def test_literalinclude_becomes_the_included_code():
    converter = live.Converter("x", INDEX, WORKS, ROOT / "book", lambda n, s: n, lambda n: n)
    text = converter.markdown("```{literalinclude} ../chasebook/model/ngnet.py\n:language: python\n"
                              ":pyobject: log_gaussians\n```")
    assert text.startswith("```python\ndef log_gaussians(")
    assert text.rstrip().endswith("```") and "{literalinclude}" not in text


def test_download_form_writes_glued_values_and_attaches_glued_figures(tmp_path):
    source = tmp_path / "chapter.md"
    source.write_text("")
    png = base64.b64encode(b"\x89PNG fake").decode()
    notebook = nbformat.v4.new_notebook()
    code = nbformat.v4.new_code_cell("glue('steps', 14.912)\nglue('fig', fig)")
    code.outputs = [
        nbformat.v4.new_output("display_data", data={"application/papermill.record/text/plain": "14.912"},
                               metadata={"scrapbook": {"name": "steps", "mime_prefix": "application/papermill.record/"}}),
        nbformat.v4.new_output("display_data", data={"application/papermill.record/image/png": png,
                                                     "application/papermill.record/text/plain": "<Figure>"},
                               metadata={"scrapbook": {"name": "fig", "mime_prefix": "application/papermill.record/"}}),
    ]
    notebook.cells = [
        code,
        nbformat.v4.new_markdown_cell("It takes {glue:text}`steps:.1f` steps ({glue:text}`steps`)."),
        nbformat.v4.new_markdown_cell("```{glue:figure} fig\n:name: fig-x\n\nThe caption.\n```"),
    ]
    out = live.download_notebook(notebook, source, live.BookIndex(), WORKS)
    assert out.cells[1].source == "It takes 14.9 steps (14.912)."
    assert out.cells[2].source.startswith("![fig](attachment:fig.png)")
    assert "The caption." in out.cells[2].source
    assert out.cells[2].attachments == {"fig.png": {"image/png": png}}
    assert notebook.cells[1].source.startswith("It takes {glue:text}")  # the input is not changed
    nbformat.validate(out)
    bad = nbformat.v4.new_markdown_cell("{glue:text}`missing`")
    notebook.cells.append(bad)
    with pytest.raises(KeyError, match="missing"):
        live.download_notebook(notebook, source, live.BookIndex(), WORKS)


def test_write_live_keeps_a_copy_newer_than_its_chapter(tmp_path):
    chapter = ROOT / "book" / "07_q_function.md"
    [written] = live.write_live(tmp_path, [chapter])
    written.write_text(written.read_text() + "\nmy notes\n")
    assert live.write_live(tmp_path, [chapter]) == []
    assert written.read_text().endswith("my notes\n")


def test_download_form_is_plain_markdown():
    chapter = ROOT / "book" / "02_tabular_q.md"
    import jupytext

    notebook = jupytext.read(chapter)  # not executed: no glued values, so drop the roles
    converter = live.Converter(chapter.stem, INDEX, WORKS, chapter.parent,
                               lambda n, s: "1", lambda n: "", plain=True)
    text = "\n".join(converter.markdown(c.source) for c in notebook.cells if c.cell_type == "markdown")
    # an exercise's title keeps its difficulty label, as in the built book
    assert re.search(r"^> \*\*Exercise 2\.1 \(★+ [a-z-]+\)\*\*", text, re.M), text[:2000]
    assert "> **Solution to Exercise 2.1**" in text
    assert not re.search(r"^(```|:::)\{(admonition|exercise|solution)", text, re.M)
