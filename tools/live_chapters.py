"""The chapters in forms that JupyterLab (with jupyterlab-myst) and notebook viewers render.

    python tools/live_chapters.py OUTDIR [CHAPTER.md ...]

The chapters are written for Jupyter Book: their prose uses Sphinx roles and directives
(``{glue:text}``, ``{exercise}``, ``{solution-start}``, ``{literalinclude}``, ``{cite:t}``,
``{ref}``, ``{numref}``, ``{doc}``) that only a Sphinx build resolves.  Opened as they are in
JupyterLab, a reader sees that markup instead of numbers, exercises and citations.  The
sources stay as they are (the book needs them); this module converts them:

* **live form** (:func:`live_notebook`, what ``make lab`` opens, one jupytext MyST ``.md`` per
  chapter in OUTDIR).  Each ``{glue:text}`name:fmt``` becomes an inline expression
  ``{eval}`glued("name", "fmt")```, which jupyterlab-myst evaluates in the kernel when the
  markdown cell is run (after the code cells that glue the value); a first, collapsed cell
  records every glued value (and shows glued figures where they are drawn).
* **download form** (:func:`download_notebook`, the ``.ipynb`` of the book's download menu):
  the executed notebook, with every glued number written into the text as the book shows it,
  every glued figure attached to its markdown cell as a picture, and plain Markdown only
  (boxes as block quotes), so that any notebook viewer renders it.

In both, exercises and solutions get their titles (``Exercise 2.1``, ``Solution to Exercise
2.1``, numbered as in the book; MyST admonitions in the live form), listings become code blocks
holding the included code (read by Sphinx's own ``literalinclude`` reader), citations become
author-year text with a reference list at the end of the chapter, and cross-references become their
text (links for whole chapters).  Everything else (maths, tables, admonitions, dropdowns) is MyST
that jupyterlab-myst renders itself.

A live copy that is newer than its chapter is kept (it may hold a reader's edits); delete it
to get a fresh one.
"""

from __future__ import annotations

import argparse
import copy
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import jupytext
import nbformat
import yaml

ROOT = Path(__file__).resolve().parent.parent
BIBLIOGRAPHY = ROOT / "book" / "references.bib"

# --------------------------------------------------------------------------------------
# the book's structure: chapter numbers, labels, titles


def toc_documents(root: Path = ROOT) -> list[tuple[str, int | None]]:
    """(document, chapter number or None) in _toc.yml order, e.g. ("book/02_tabular_q", 2)."""
    toc = yaml.safe_load((root / "_toc.yml").read_text())
    docs: list[tuple[str, int | None]] = [(toc["root"], None)]
    for part in toc.get("parts", []):
        numbered = part.get("numbered", False)
        for i, chapter in enumerate(part.get("chapters", []), start=1):
            docs.append((chapter["file"], i if numbered else None))
    return docs


@dataclass
class Target:
    kind: str  # "section", "exercise", "figure", "document"
    doc: str  # stem of the chapter file, e.g. "02_tabular_q"
    text: str  # what a reference to it reads as


@dataclass
class BookIndex:
    """Labels of every chapter, with what a reference to each reads as."""

    targets: dict[str, Target] = field(default_factory=dict)
    titles: dict[str, str] = field(default_factory=dict)  # chapter stem -> title

    @classmethod
    def build(cls, root: Path = ROOT) -> "BookIndex":
        index = cls()
        for doc, number in toc_documents(root):
            path = root / f"{doc}.md"
            if not path.is_file():
                continue
            index.add_chapter(path.stem, number, path.read_text(encoding="utf8"))
        return index

    def add_chapter(self, stem: str, number: int | None, text: str) -> None:
        lines = text.splitlines()
        prefix = f"{number}." if number is not None else ""
        n_exercises = n_figures = 0
        pending_label = None
        current: str | None = None  # the directive being read (code cells included)
        figure_meta = False  # inside a code cell's ``mystnb: figure:`` metadata
        for line in lines:
            opener = DIRECTIVE_OPEN.match(line)
            if opener:
                current = opener.group("name")
                figure_meta = False
                if current == "exercise":
                    n_exercises += 1
                continue
            if re.fullmatch(r"[`:]{3,}\s*", line):
                current = None
                continue
            if current == "code-cell":
                # a code cell's output made a numbered figure by its MyST-NB metadata
                if re.fullmatch(r"\s+figure:\s*", line):
                    figure_meta = True
                    continue
                named = re.match(r"^\s+name:\s*(\S+)\s*$", line)
                if figure_meta and named:
                    n_figures += 1
                    self.targets[named.group(1)] = Target("figure", stem,
                                                          f"Fig. {prefix}{n_figures}")
                    figure_meta = False
                    continue
            option = re.match(r"^:(label|name):\s*(\S+)", line)
            if current and option:
                if current == "exercise" and option.group(1) == "label":
                    self.targets[option.group(2)] = Target("exercise", stem, f"Exercise {prefix}{n_exercises}")
                elif current in ("figure", "glue:figure") and option.group(1) == "name":
                    n_figures += 1
                    self.targets[option.group(2)] = Target("figure", stem, f"Fig. {prefix}{n_figures}")
                continue
            if current is not None:
                continue
            heading = re.match(r"^(#+)\s+(.*)$", line)
            if heading:
                if stem not in self.titles and len(heading.group(1)) == 1:
                    self.titles[stem] = heading.group(2).strip()
                if pending_label:
                    self.targets[pending_label] = Target("section", stem, heading.group(2).strip())
                    pending_label = None
                continue
            label = re.match(r"^\(([\w-]+)\)=\s*$", line)
            if label:
                pending_label = label.group(1)
        self.titles.setdefault(stem, stem)


# --------------------------------------------------------------------------------------
# citations

CITE_ROLES = ("cite", "cite:p", "cite:t", "cite:ps", "cite:ts", "cite:author", "cite:year")


@dataclass
class Work:
    key: str
    authors: list[str]  # last names
    year: str
    reference: str  # one line of Markdown for the reference list


def _authors(names) -> str:
    if len(names) == 1:
        return names[0]
    if len(names) == 2:
        return f"{names[0]} and {names[1]}"
    return f"{names[0]} et al."


def read_bibliography(path: Path = BIBLIOGRAPHY) -> dict[str, Work]:
    """The works of references.bib (pybtex, which sphinxcontrib-bibtex brings)."""
    from pybtex.database import parse_file

    works = {}
    for key, entry in parse_file(str(path)).entries.items():
        people = entry.persons.get("author") or entry.persons.get("editor") or []
        last = [" ".join(p.last_names) for p in people]
        full = [f"{' '.join(p.last_names)}, {' '.join(n[0] + '.' for n in p.first_names + p.middle_names)}".strip(", ")
                for p in people]
        f = {k: v.replace("{", "").replace("}", "") for k, v in entry.fields.items()}
        year = f.get("year", "n.d.")
        names = ", ".join(full[:-1]) + (" and " if len(full) > 1 else "") + full[-1] if full else ""
        venue = f.get("journal") or f.get("booktitle") or f.get("publisher") or ""
        details = ", ".join(x.replace("--", "–") for x in (f.get("volume"), f.get("pages")) if x)
        reference = f"{names} ({year}). {f.get('title', key)}." + (f" *{venue}*" if venue else "")
        reference += (f", {details}." if details else ("." if venue else ""))
        works[key] = Work(key, last, year, reference)
    return works


def cite_text(role: str, keys: list[str], works: dict[str, Work]) -> str:
    """Author-year text of a citation, as the book prints it (sphinxcontrib-bibtex's
    ``author_year`` style: ``[Tamakoshi and Ishii, 2002]``, ``Tamakoshi and Ishii [2002]``)."""
    missing = [k for k in keys if k not in works]
    if missing:
        raise KeyError(f"citation key(s) not in {BIBLIOGRAPHY.name}: {missing}")
    cited = [works[k] for k in keys]
    if role in ("cite:t", "cite:ts"):
        return "; ".join(f"{_authors(w.authors)} [{w.year}]" for w in cited)
    if role == "cite:author":
        return "; ".join(_authors(w.authors) for w in cited)
    if role == "cite:year":
        return "; ".join(w.year for w in cited)
    return "[" + "; ".join(f"{_authors(w.authors)}, {w.year}" for w in cited) + "]"


# --------------------------------------------------------------------------------------
# markdown conversion

# directives shown as a titled box in plain Markdown (title: the argument, or this)
ADMONITIONS = {"admonition": "Note", "note": "Note", "tip": "Tip", "hint": "Hint", "important": "Important",
               "warning": "Warning", "caution": "Caution", "attention": "Attention", "danger": "Danger",
               "error": "Error", "seealso": "See also", "dropdown": "Details", "topic": "Topic"}
ROLE = re.compile(r"\{(?P<role>[a-z][\w:+-]*)\}`(?P<content>[^`]*)`")
DIRECTIVE_OPEN = re.compile(r"^(?P<fence>`{3,}|:{3,})\{(?P<name>[\w:-]+)\}\s*(?P<argument>.*)$")


@dataclass
class Converter:
    """Converts one chapter's markdown cells. ``glue_role(name, spec)`` gives the text for
    a ``{glue:text}`` (live: an inline expression; download: the value);
    ``glue_figure(name)`` the Markdown for a glued figure (download: an attached image)."""

    stem: str
    index: BookIndex
    works: dict[str, Work]
    source_dir: Path
    glue_role: Callable[[str, str], str]
    glue_figure: Callable[[str], str]
    plain: bool = False  # plain Markdown boxes (any notebook viewer) instead of MyST admonitions
    cited: list[str] = field(default_factory=list)

    def box(self, fence: str, title: str, body: str, kind: str = "note", dropdown: bool = False) -> str:
        """A titled box: a MyST admonition, or (plain) a block quote with a bold title."""
        if self.plain:
            lines = [f"**{title}**", ""] + (body.split("\n") if body else [])
            return "\n".join(("> " + line).rstrip() for line in lines)
        outer = "`" * max(4, len(fence)) if fence.startswith("`") else fence
        classes = f"{kind} dropdown" if dropdown else kind
        return f"{outer}{{admonition}} {title}\n:class: {classes}\n{body}\n{outer}"

    # roles ---------------------------------------------------------------------------
    def role(self, match: re.Match) -> str:
        role, content = match.group("role"), match.group("content")
        if role in ("glue:text", "glue"):
            name, _, spec = content.rpartition(":") if ":" in content else (content, "", "")
            return self.glue_role(name.strip(), spec.strip())
        if role in CITE_ROLES:
            keys = [k.strip() for k in content.split(",") if k.strip()]
            self.cited += [k for k in keys if k not in self.cited]
            return cite_text(role, keys, self.works)
        explicit = re.match(r"^(?P<text>.*?)\s*<(?P<target>[^>]+)>$", content, re.S)
        text, target = (explicit.group("text"), explicit.group("target")) if explicit else (None, content)
        if role == "doc":
            stem = Path(target).stem
            return f"[{text or self.index.titles.get(stem, stem)}]({stem}.md)"
        if role in ("ref", "numref"):
            found = self.index.targets.get(target)
            label = found.text if found else target
            if text and "%s" in text:
                label = text.replace("%s", label.split(" ", 1)[-1])
            elif text:
                label = text
            if found and found.doc != self.stem and found.kind != "document":
                title = self.index.titles.get(found.doc, found.doc)
                return f"{label} (in [{title}]({found.doc}.md))"
            return label
        if role == "math":
            return f"${content}$"
        return match.group(0)

    def roles(self, text: str) -> str:
        return ROLE.sub(self.role, text)

    # directives ----------------------------------------------------------------------
    def directive(self, name: str, argument: str, options: dict[str, str], body: str, fence: str) -> str:
        if name == "exercise":
            label = options.get("label")
            title = self.index.targets[label].text if label in self.index.targets else "Exercise"
            if argument:
                title += f" ({self.roles(argument)})"
            return self.box(fence, title, self.markdown(body))
        if name in ("solution", "solution-start"):
            target = self.index.targets.get(argument.strip())
            title = f"Solution to {target.text}" if target else "Solution"
            if name == "solution":
                return self.box(fence, title, self.markdown(body), "tip", dropdown=True)
            return self.box(fence, title, "The cells below, down to the next exercise or section, work it out.", "tip")
        if self.plain and name in ADMONITIONS:
            title = self.roles(argument) if argument else ADMONITIONS[name]
            return self.box(fence, title, self.markdown(body))
        if name == "solution-end":
            return ""
        if name == "literalinclude":
            return self.literalinclude(argument.strip(), options)
        if name == "glue:figure":
            figure = self.glue_figure(argument.strip())
            caption = self.markdown(body).strip()
            target = self.index.targets.get(options.get("name", ""))
            number = target.text if target else "Figure"
            return f"{figure}\n\n**{number}.** {caption}".strip()
        if name == "bibliography":
            return ""
        # any other directive (admonitions, dropdown, figure, math, ...) is MyST that
        # jupyterlab-myst renders; only its roles and nested directives are converted
        option_lines = "".join(f":{k}: {v}\n" for k, v in options.items())
        return f"{fence}{{{name}}} {argument}".rstrip() + f"\n{option_lines}{self.markdown(body)}\n{fence}"

    def literalinclude(self, filename: str, options: dict[str, str]) -> str:
        from sphinx.config import Config
        from sphinx.directives.code import LiteralIncludeReader

        path = (self.source_dir / filename).resolve()
        reader_options = {k: (v if v != "" else True) for k, v in options.items()}
        for key in ("dedent", "lineno-start"):
            if key in reader_options and reader_options[key] is not True:
                reader_options[key] = int(reader_options[key])
        config = Config({}, {})
        text, _ = LiteralIncludeReader(str(path), reader_options, config).read()
        language = options.get("language", "python" if path.suffix == ".py" else "")
        caption = options.get("caption")
        fence = "````" if "```" in text else "```"
        block = f"{fence}{language}\n{text.rstrip()}\n{fence}"
        return (f"**{caption}**\n\n" if caption else "") + block

    def markdown(self, text: str) -> str:
        """Convert one markdown cell (or directive body): directives, then roles."""
        lines = text.split("\n")
        out: list[str] = []
        i = 0
        while i < len(lines):
            opener = DIRECTIVE_OPEN.match(lines[i])
            if not opener:
                out.append(self.roles(lines[i]))
                i += 1
                continue
            fence, name, argument = opener.group("fence"), opener.group("name"), opener.group("argument")
            j = i + 1
            options: dict[str, str] = {}
            while j < len(lines) and re.match(r"^:[\w-]+:", lines[j]):
                key, _, value = lines[j][1:].partition(":")
                options[key] = value.strip()
                j += 1
            body: list[str] = []
            depth = 0
            while j < len(lines):
                line = lines[j]
                inner = DIRECTIVE_OPEN.match(line) or re.match(r"^(`{3,}|:{3,})\S+", line)
                if inner and line.startswith(fence[0]) and len(re.match(r"^[`:]+", line).group(0)) == len(fence):
                    depth += 1
                elif re.fullmatch(re.escape(fence[0]) + "{%d,}\\s*" % len(fence), line):
                    if depth == 0:
                        break
                    depth -= 1
                body.append(line)
                j += 1
            out.append(self.directive(name, argument.strip(), options, "\n".join(body).strip("\n"), fence))
            i = j + 1
        return "\n".join(out)

    def references(self) -> str | None:
        if not self.cited:
            return None
        items = "\n".join(f"- [{_authors(self.works[k].authors)}, {self.works[k].year}] {self.works[k].reference}" for k in sorted(
            self.cited, key=lambda k: (self.works[k].authors, self.works[k].year)))
        return f"## References\n\n{items}"


# --------------------------------------------------------------------------------------
# the two forms

RECORDER = '''\
# Live form of this chapter: the numbers its text quotes are recorded here as the cells
# glue them, for the text's inline expressions {eval}`glued("name", "format")`.
import matplotlib.figure
import myst_nb
from IPython import get_ipython
from IPython.display import display
from myst_nb.core.variables import format_plain_text

GLUED = {}
_book_glue = myst_nb.glue


class _Text(str):
    def __repr__(self):  # shown as it reads, without quotes
        return str(self)


def glued(name, spec="s"):
    """The glued value `name`, formatted as the book's {glue:text} role formats it."""
    if name not in GLUED:
        return _Text(f"[{name}: run the cells above]")
    plain = get_ipython().display_formatter.format(GLUED[name])[0].get("text/plain", "")
    return _Text(format_plain_text(plain, spec or "s"))


def _recording_glue(name, variable, display=True):
    GLUED[name] = variable
    if isinstance(variable, matplotlib.figure.Figure):
        globals()["display"](variable)  # a glued figure is shown where it is drawn
        return None
    return _book_glue(name, variable, display=display)


myst_nb.glue = _recording_glue
'''


def _python_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _convert_markdown_cells(notebook, converter: Converter,
                            attachments: dict | None = None) -> None:
    """Convert every markdown cell in place (dropping cells left empty) and append the
    chapter's reference list.  With ``attachments``, the dict the converter fills while it
    converts one cell is attached to that cell."""
    kept = []
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            if attachments is not None:
                attachments.clear()
            cell.source = converter.markdown(cell.source).strip("\n")
            if attachments:
                cell["attachments"] = copy.deepcopy(attachments)
            if not cell.source.strip():
                continue
        kept.append(cell)
    notebook.cells = kept
    references = converter.references()
    if references:
        notebook.cells.append(nbformat.v4.new_markdown_cell(references))


def live_notebook(path: Path, index: BookIndex | None = None, works: dict[str, Work] | None = None):
    """The chapter at ``path`` as a notebook that renders live in JupyterLab + jupyterlab-myst."""
    notebook = jupytext.read(path)
    index = index or BookIndex.build()
    works = works if works is not None else read_bibliography()

    def glue_role(name: str, spec: str) -> str:
        return "{eval}`glued(%s, %s)`" % (_python_string(name), _python_string(spec or "s"))

    def glue_figure(name: str) -> str:
        return "*(The figure is drawn above, by the cell that computes it.)*"

    converter = Converter(path.stem, index, works, path.parent, glue_role, glue_figure)
    _convert_markdown_cells(notebook, converter)
    if any(c.cell_type == "code" for c in notebook.cells):
        recorder = nbformat.v4.new_code_cell(RECORDER)
        recorder.metadata = {"tags": ["remove-cell"], "jupyter": {"source_hidden": True}}
        notebook.cells.insert(0, recorder)
    return notebook


GLUE_PREFIX = "application/papermill.record/"


def glued_outputs(notebook) -> dict[str, dict]:
    """name -> mime bundle of every value the executed notebook glued."""
    found = {}
    for cell in notebook.cells:
        for output in cell.get("outputs", []) if cell.cell_type == "code" else []:
            name = output.get("metadata", {}).get("scrapbook", {}).get("name")
            if name:
                found[name] = {k.removeprefix(GLUE_PREFIX): v for k, v in output.get("data", {}).items()}
    return found


def download_notebook(executed, source: Path, index: BookIndex | None = None,
                      works: dict[str, Work] | None = None):
    """The executed notebook with its numbers, figures and markup rendered into the text."""
    from myst_nb.core.variables import format_plain_text

    notebook = copy.deepcopy(executed)
    index = index or BookIndex.build()
    works = works if works is not None else read_bibliography()
    values = glued_outputs(notebook)
    attachments: dict[str, dict] = {}

    def glue_role(name: str, spec: str) -> str:
        if name not in values or "text/plain" not in values[name]:
            raise KeyError(f"{source.name}: nothing glued as {name!r} with a text/plain value")
        return format_plain_text(values[name]["text/plain"], spec or "s")

    def glue_figure(name: str) -> str:
        bundle = values.get(name, {})
        for mime, suffix in (("image/png", "png"), ("image/jpeg", "jpg"), ("image/svg+xml", "svg")):
            if mime in bundle:
                attachments[f"{name}.{suffix}"] = {mime: bundle[mime]}
                return f"![{name}](attachment:{name}.{suffix})"
        raise KeyError(f"{source.name}: nothing glued as {name!r} with an image")

    converter = Converter(source.stem, index, works, source.parent, glue_role, glue_figure, plain=True)
    _convert_markdown_cells(notebook, converter, attachments)
    return notebook


def write_live(outdir: Path, chapters: list[Path] | None = None) -> list[Path]:
    """Write the live form of each chapter (default: every notebook chapter of _toc.yml)."""
    outdir.mkdir(parents=True, exist_ok=True)
    if not chapters:
        chapters = [ROOT / f"{doc}.md" for doc, _ in toc_documents()]
    index, works = BookIndex.build(), read_bibliography()
    written = []
    for path in chapters:
        if "kernelspec" not in path.read_text(encoding="utf8")[:2000]:
            continue  # a plain Markdown page
        target = outdir / path.name
        if target.is_file() and target.stat().st_mtime > path.stat().st_mtime:
            print(f"kept {target} (newer than {path.name}; delete it for a fresh copy)")
            continue
        jupytext.write(live_notebook(path, index, works), target, fmt="md:myst")
        written.append(target)
    return written


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="python tools/live_chapters.py",
        description="Write the live copies of the chapters (jupytext MyST .md for JupyterLab "
                    "with jupyterlab-myst) into OUTDIR.")
    parser.add_argument("outdir", type=Path, help="folder of the live copies, created if "
                        "needed (make lab uses live/)")
    parser.add_argument("chapters", type=Path, nargs="*", default=[], metavar="CHAPTER.md",
                        help="chapters to convert (default: every chapter of _toc.yml)")
    args = parser.parse_args(argv)
    written = write_live(args.outdir, args.chapters)
    print(f"{len(written)} live chapter(s) written to {args.outdir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
