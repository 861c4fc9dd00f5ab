"""Sphinx glue for the chasebook book (loaded by ``_config.yml`` -> ``sphinx.local_extensions``).

Three small jobs that no configuration value of Jupyter Book 1 does:

1. **Offer the notebook for download.**  sphinx-book-theme puts a ``.ipynb`` entry in its
   download menu only when a launch button (Binder, JupyterHub, Colab, ...) is configured;
   launch services are unreachable for this book, so none is.  This extension does what the
   theme does in that case (``sphinx_book_theme.header_buttons.launch``): it writes the
   notebook as MyST-NB executed it, outputs included, to ``_build/html/_sources/<page>.ipynb``
   and sets ``ipynb_source`` in the page context, so the theme's own download menu lists
   ``.ipynb`` beside ``.md`` and ``.pdf``.
2. **Refuse to build without the vendored JavaScript.**  The pages load MathJax, RequireJS
   and the ipywidgets HTML manager from ``book/_static/vendor/`` (no CDN).  If that directory
   has not been made (``make install`` runs ``tools/vendor_static.py``), the build stops with
   a message saying so, instead of producing pages whose maths never renders.
3. **Drop matplotlib's CDN stylesheet from JS-HTML animations.**  ``Animation.to_jshtml()``
   starts with ``<link rel="stylesheet" href="https://maxcdn.bootstrapcdn.com/font-awesome/
   4.4.0/css/font-awesome.min.css">`` for its button icons.  The chapters embed animations
   with ``chasebook.plotting.animation_html``, which removes that link and draws the icons as
   inline SVG, so the pages work offline in the built book and live alike.  This step is the
   safety net for a plain ``to_jshtml()`` output: the link is removed from HTML outputs of
   the notebooks (its buttons then rely on the theme's own icon font); any other external
   resource is left alone for the browser test to report.
4. **Load the widget manager only where a widget is shown.**  MyST-NB adds the notebook's
   whole saved widget state, RequireJS and the ipywidgets HTML manager (about 3.6 MB) to a
   page whenever the notebook metadata holds widget state, even when every widget output was
   removed (``remove-output``).  After a page is read, the state is cut down to the models
   that the page's remaining widget views reach; with no view left, state and scripts go.
5. **No icon font as JavaScript.**  pydata-sphinx-theme puts ``scripts/fontawesome.js``
   (1.5 MB, turns ``<i class="fa-...">`` into inline SVG) on every page, although its own
   stylesheet already draws the same icons from the Font Awesome web fonts, which the
   browser fetches only when an icon is on screen.  The script tag is removed from the
   written pages (and the build warns if the theme stops writing it the way this expects).
6. **Bibliography labels in the citations' style.**  The citations are author-year
   (``bibtex_reference_style: author_year``); the bibliography uses the same labels
   (``chasebook_author_year``: pybtex's ``plain`` entries, labelled ``Author and Author, year``).
7. **Downloads and the live form render.**  The ``.ipynb`` offered for download is the
   executed notebook converted by ``tools/live_chapters.py`` (glued numbers written in,
   exercises, solutions, listings and citations in forms that JupyterLab shows).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.errors import ExtensionError
from sphinx.util import logging

logger = logging.getLogger(__name__)

VENDOR_MANIFEST = Path("book", "_static", "vendor", "MANIFEST.json")


MATPLOTLIB_FONT_AWESOME_LINK = re.compile(
    r'<link\s+rel="stylesheet"\s+href="https://maxcdn\.bootstrapcdn\.com/font-awesome/[^"]*"\s*/?>\s*'
)


def drop_animation_cdn_stylesheet(app: Sphinx, doctree: nodes.document, docname: str) -> None:
    """Remove matplotlib's Font Awesome CDN ``<link>`` from raw HTML outputs."""
    for raw in list(doctree.findall(nodes.raw)):
        if "html" not in raw.get("format", "").split():
            continue
        text = raw.astext()
        if "maxcdn.bootstrapcdn.com/font-awesome" not in text:
            continue
        stripped = MATPLOTLIB_FONT_AWESOME_LINK.sub("", text)
        raw.replace_self(nodes.raw(stripped, stripped, format=raw["format"], classes=raw.get("classes", [])))


def check_vendored_files(app: Sphinx) -> None:
    """Stop the build when ``book/_static/vendor`` is missing or incomplete."""
    if app.builder.format != "html":
        return
    manifest = Path(app.confdir, VENDOR_MANIFEST)
    hint = "run `make install` or `python3 tools/vendor_static.py` first"
    if not manifest.is_file():
        raise ExtensionError(f"{VENDOR_MANIFEST} not found: the vendored JavaScript is missing; {hint}")
    files = json.loads(manifest.read_text()).get("files", {})
    missing = [rel for rel in files if not (manifest.parent / rel).is_file()]
    if missing:
        raise ExtensionError(f"vendored files missing ({', '.join(missing[:3])}, ...); {hint}")


def _executed_notebook(app: Sphinx, pagename: str) -> str | None:
    """The page's notebook as MyST-NB executed it, as ipynb JSON (None if not found).

    In ``cache`` mode the notebook MyST-NB writes to ``_build/jupyter_execute`` has no
    outputs when they came from the cache (MyST-NB merges them into a copy), so the
    outputs are merged here from the same jupyter-cache, for the notebook read by
    MyST-NB's own reader.  In the other modes that file is the executed notebook.
    """
    import nbformat
    from myst_nb.core.read import create_nb_reader
    from myst_nb.sphinx_ import NbMetadataCollector

    nb_config = app.env.mystnb_config
    executed = Path(app.outdir).parent / "jupyter_execute" / f"{pagename}.ipynb"
    ran = NbMetadataCollector.get_exec_data(app.env, pagename) is not None
    if nb_config.execution_mode != "cache" or not ran:
        # executed in place, or not executed at all (mode off, or excluded from execution)
        return executed.read_text(encoding="utf8") if executed.is_file() else None

    from jupyter_cache import get_cache

    source = Path(app.env.doc2path(pagename))
    # the text MyST-NB parsed (and so hashed for the cache), not the file as it is now
    text = getattr(app.env, "chasebook_sources", {}).get(pagename)
    if text is None:
        text = source.read_text(encoding="utf8")
    reader = create_nb_reader(str(source), app.env.myst_config, nb_config, text)
    if reader is None:
        return None
    notebook = reader.read(text)
    try:
        _, notebook = get_cache(nb_config.execution_cache_path).merge_match_into_notebook(notebook)
    except KeyError:
        return None
    notebook.metadata.pop("source_map", None)  # MyST-NB's line numbers of the cells
    return nbformat.writes(notebook)


def remember_source(app: Sphinx, docname: str, source: list[str]) -> None:
    """Keep the source text as parsed, to find the page's notebook in the cache later."""
    if not hasattr(app.env, "chasebook_sources"):
        app.env.chasebook_sources = {}
    app.env.chasebook_sources[docname] = source[0]


def forget_source(app: Sphinx, env: Any, docname: str) -> None:
    getattr(env, "chasebook_sources", {}).pop(docname, None)


def merge_sources(app: Sphinx, env: Any, docnames: set[str], other: Any) -> None:
    if not hasattr(env, "chasebook_sources"):
        env.chasebook_sources = {}
    env.chasebook_sources.update(
        {d: t for d, t in getattr(other, "chasebook_sources", {}).items() if d in docnames}
    )


def _live_chapters():
    """tools/live_chapters.py, which converts the chapters' Sphinx markup for notebooks."""
    import importlib.util

    if "live_chapters" not in globals():
        path = Path(__file__).resolve().parent.parent / "live_chapters.py"
        spec = importlib.util.spec_from_file_location("chasebook_live_chapters", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
        globals()["live_chapters"] = module
    return globals()["live_chapters"]


def offer_notebook_download(
    app: Sphinx, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    """Write the executed notebook into ``_sources`` and announce it to the theme."""
    if app.builder.format != "html" or doctree is None:
        return
    if "kernelspec" not in app.env.metadata.get(pagename, {}):
        return  # a plain Markdown page, not a notebook
    content = _executed_notebook(app, pagename)
    if content is None:
        logger.warning(
            "no executed notebook found for %s; its .ipynb download is not offered",
            pagename, type="chasebook", subtype="download",
        )
        return
    import nbformat

    live_chapters = _live_chapters()
    try:
        notebook = live_chapters.download_notebook(
            nbformat.reads(content, as_version=4), Path(app.env.doc2path(pagename))
        )
    except Exception as err:  # a glue name or citation key the chapter does not define
        logger.warning(
            "%s: its .ipynb download could not be rendered (%s)", pagename, err,
            type="chasebook", subtype="download",
        )
        return
    content = nbformat.writes(notebook)
    target = Path(app.outdir) / "_sources" / f"{pagename}.ipynb"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(content, encoding="utf8")
    context["ipynb_source"] = f"{pagename}.ipynb"


WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
_VIEW_SCRIPT = re.compile(
    r'<script type="' + re.escape(WIDGET_VIEW) + r'">(.*?)</script>', re.S
)
_MODEL_REFERENCE = re.compile(r"IPY_MODEL_([0-9a-f]+)")


def _reachable_models(state: dict[str, Any], roots: set[str]) -> set[str]:
    """Model ids reachable from ``roots`` through ``IPY_MODEL_<id>`` references."""
    seen: set[str] = set()
    todo = [r for r in roots if r in state]
    while todo:
        model = todo.pop()
        if model in seen:
            continue
        seen.add(model)
        todo += [m for m in _MODEL_REFERENCE.findall(json.dumps(state[model])) if m in state and m not in seen]
    return seen


def prune_widget_state(app: Sphinx, doctree: nodes.document) -> None:
    """Keep only the widget state (and scripts) that the page's remaining views need."""
    from myst_nb.sphinx_ import NbMetadataCollector

    docname = app.env.docname
    js_files = NbMetadataCollector.get_doc_data(app.env).get(docname, {}).get("js_files", {})
    state_entry = js_files.get("ipywidgets_state")
    if state_entry is None:
        return
    views: set[str] = set()
    for raw in doctree.findall(nodes.raw):
        for body in _VIEW_SCRIPT.findall(raw.astext()):
            try:
                views.add(json.loads(body)["model_id"])
            except (ValueError, KeyError, TypeError):
                continue
    uri, kwargs = state_entry
    bundle = json.loads(kwargs["body"])  # "<\/" is JSON for "</"
    state = bundle.get("state", {})
    keep = _reachable_models(state, views)
    if not keep:
        for key in [k for k in js_files if k.startswith("ipywidgets_")]:
            del js_files[key]
        logger.info("%s: no widget shown, widget state and manager dropped", docname)
        return
    bundle["state"] = {model: state[model] for model in keep}
    from myst_nb.core.render import sanitize_script_content

    js_files["ipywidgets_state"] = (uri, {**kwargs, "body": sanitize_script_content(json.dumps(bundle))})


FONTAWESOME_SCRIPT = re.compile(
    r'[ \t]*(<!-- So that users can add custom icons -->\s*)?'
    r'<script defer src="[^"]*_static/scripts/fontawesome\.js[^"]*"></script>\n?'
)


def drop_fontawesome_script(app: Sphinx, exception: Exception | None) -> None:
    """Remove the theme's 1.5 MB icon-font script from every written page."""
    if exception is not None or app.builder.format != "html":
        return
    pages = list(Path(app.outdir).rglob("*.html"))
    removed = 0
    for page in pages:
        text = page.read_text(encoding="utf8")
        stripped, count = FONTAWESOME_SCRIPT.subn("", text)
        if count:
            page.write_text(stripped, encoding="utf8")
            removed += 1
        elif "fontawesome.js" in text:
            logger.warning(
                "%s loads fontawesome.js in a form this extension does not recognise",
                page.name, type="chasebook", subtype="fontawesome",
            )
    logger.info("fontawesome.js script removed from %d of %d pages", removed, len(pages))


def author_year_label(entry) -> str:
    """``Tamakoshi and Ishii, 2002``: the label a citation ``[Tamakoshi and Ishii, 2002]`` of
    sphinxcontrib-bibtex's ``author_year`` reference style prints, so that the bibliography
    lists each work under the text that cites it (pybtex's ``plain`` style numbers them)."""
    people = entry.persons.get("author") or entry.persons.get("editor") or []
    last = [" ".join(p.last_names).replace("{", "").replace("}", "") for p in people]
    if len(last) > 2:
        names = f"{last[0]} et al."
    else:
        names = " and ".join(last) or entry.key
    return f"{names}, {entry.fields.get('year', 'n.d.')}"


def register_bibliography_style() -> None:
    """pybtex's ``plain`` style with author-year labels, as ``chasebook_author_year``."""
    from pybtex.plugin import register_plugin
    from pybtex.style.formatting.plain import Style as PlainStyle
    from pybtex.style.labels import BaseLabelStyle

    class AuthorYearLabels(BaseLabelStyle):
        def format_labels(self, sorted_entries):
            for entry in sorted_entries:
                yield author_year_label(entry)

    class AuthorYearStyle(PlainStyle):
        default_label_style = AuthorYearLabels

    register_plugin("pybtex.style.formatting", "chasebook_author_year", AuthorYearStyle, force=True)


def setup(app: Sphinx) -> dict[str, Any]:
    register_bibliography_style()
    app.connect("builder-inited", check_vendored_files)
    app.connect("doctree-read", prune_widget_state)
    app.connect("build-finished", drop_fontawesome_script)
    app.connect("doctree-resolved", drop_animation_cdn_stylesheet)
    # after any other source-read handler: keep what the parser gets
    app.connect("source-read", remember_source, priority=900)
    app.connect("env-purge-doc", forget_source)
    app.connect("env-merge-info", merge_sources)
    # the theme builds its download menu at priority 501; run before it
    app.connect("html-page-context", offer_notebook_download, priority=400)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
