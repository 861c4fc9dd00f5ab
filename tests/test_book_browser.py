"""The built book, opened page by page in headless Chromium.

``make test`` (and ``make test-browser``) builds the book strictly first, then runs this file
against ``_build/html`` served on 127.0.0.1.  For every page of ``_toc.yml`` (plus the
index redirect, the search page and the general index) it asserts that

* no request failed (network error or HTTP status >= 400);
* no request went to any host other than 127.0.0.1 (such requests are also blocked, so the
  test never reaches the network);
* the console shows no error and no script threw;
* the theme's stylesheet is in use;
* every maths element was typeset by MathJax (an ``mjx-container`` in each, no TeX error);
* every ``<img>`` loaded (``naturalWidth > 0``), and the page shows at least
  ``MIN_FIGURES[page]`` images in its article;
* every saved ipywidget was rendered by the vendored HTML manager;
* a notebook page offers its ``.ipynb`` (executed, with outputs) and ``.md`` for download;
* the page transfers at most ``MAX_PAGE_BYTES`` (everything it requested, images included);
* its widget manager (RequireJS + the ipywidgets HTML manager) loads only if a widget view is
  on the page, and no page loads the theme's icon-font script (``fontawesome.js``).

``test_figures_are_not_shrunk`` checks, at a 1280 px window, that every figure in the article
(dropdowns opened) is drawn at no less than ``MIN_FIGURE_SCALE`` of its natural width: a
figure made wider than the text column is scaled down, and its lettering with it.

``test_q_explorer_slider_changes_frame`` checks the Q-explorer fallback of chapter 7.
Screenshots of the landing page, chapter 6 and chapter 7 go to ``_build/screenshots/`` for a person to
look at.

The browser is Debian's ``/usr/bin/chromium`` (``make chromium`` installs it); playwright
never downloads one.  Without the built book or Chromium the tests skip, unless
``CHASEBOOK_REQUIRE_BOOK=1`` (set by the Makefile), when they fail instead.
"""

from __future__ import annotations

import functools
import json
import re
import threading
import urllib.request
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import urljoin, urlsplit

import pytest
from _browser import CHROMIUM, CHROMIUM_ARGS, unavailable

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
HTML = ROOT / "_build" / "html"
SCREENSHOTS = ROOT / "_build" / "screenshots"
LOCAL_HOST = "127.0.0.1"

# Minimum number of images (figures, animation frames) each page must show in its article.
# Chapter authors: raise your chapter's number when you add figures; a chapter of _toc.yml
# missing from this table fails test_every_chapter_has_a_figure_minimum.
MIN_FIGURES = {
    "book/intro": 0,
    "book/01_introduction": 1,
    "book/02_tabular_q": 4,
    "book/03_ngnet": 7,
    "book/04_argmax": 5,
    "book/05_chase_task": 9,
    "book/06_learning": 13,
    "book/06_appendix": 0,
    "book/07_q_function": 4,
    "book/08_reproduction_notes": 1,
    "book/09_deep_rl": 0,
    "book/notation": 0,
    "book/bibliography": 0,
}

# No page may transfer more than this (HTML, scripts, styles, fonts, images: all requests).
MAX_PAGE_BYTES = 5_000_000
# A figure is drawn at no less than this fraction of its natural width (its own pixels, or
# the width its <img> asks for); smaller, and its fonts shrink below what was designed.
MIN_FIGURE_SCALE = 0.90
# scripts a page loads only when a widget view is on it
WIDGET_MANAGER_SCRIPTS = ("require.js", "embed-amd.js")

# Pages written to _build/screenshots/<name>.png
SCREENSHOT_PAGES = {
    "book/intro": "intro",
    "book/06_learning": "06_learning",
    "book/07_q_function": "07_q_function",
}
# what each page requested, for a person to read: _build/screenshots/browser-report.json
REPORT: dict[str, dict] = {}

EXPLORER_PAGE = "book/07_q_function"


def _toc_documents() -> list[str]:
    """Documents of _toc.yml (root first), without suffix, e.g. ``book/06_learning``."""
    text = (ROOT / "_toc.yml").read_text()
    root = re.search(r"^root:\s*(\S+)", text, re.M)
    files = re.findall(r"^\s*-?\s*file:\s*(\S+)", text, re.M)
    docs = ([root.group(1)] if root else []) + files
    return [re.sub(r"\.(md|ipynb)$", "", d) for d in docs]


def _is_notebook(doc: str) -> bool:
    """A MyST notebook page (jupytext header with a kernelspec), as opposed to plain Markdown."""
    for suffix in (".md", ".ipynb"):
        source = ROOT / f"{doc}{suffix}"
        if source.is_file():
            return "kernelspec" in source.read_text()[:2000]
    return False


DOCUMENTS = _toc_documents()
PAGES = [f"{doc}.html" for doc in DOCUMENTS] + ["index.html", "search.html", "genindex.html"]


# --------------------------------------------------------------------------------------
# fixtures: a local server for _build/html and one headless Chromium


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 (signature of the base class)
        pass


@pytest.fixture(scope="module")
def site() -> str:
    if not (HTML / "index.html").is_file():
        unavailable(f"{HTML} is not built: run `make book` first")
    handler = functools.partial(_QuietHandler, directory=str(HTML))
    server = ThreadingHTTPServer((LOCAL_HOST, 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://{LOCAL_HOST}:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.is_file():
        unavailable(f"{CHROMIUM} is missing: run `make chromium` (Debian's chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        unavailable("playwright (python) is not installed: `pip install -e .[test]`")
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(
            executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
        )
        try:
            yield chromium
        finally:
            chromium.close()


class PageVisit:
    """One page opened in a fresh browser context, with everything it requested and logged."""

    def __init__(self, browser, url: str):
        self.url = url
        self.requests: list[str] = []
        self.external: list[str] = []
        self.failed: list[str] = []
        self.console_errors: list[str] = []
        self.transferred: dict[str, int] = {}  # url -> bytes (headers + body as sent)
        self.context = browser.new_context(viewport={"width": 1280, "height": 900})
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.set_default_timeout(60_000)
        self.page.on("request", lambda request: self.requests.append(request.url))
        self.page.on("requestfailed", self._on_failed)
        self.page.on("response", self._on_response)
        self.page.on("console", self._on_console)
        self.page.on("requestfinished", self._on_finished)
        self.page.on("pageerror", lambda error: self.console_errors.append(f"uncaught: {error}"))

    @staticmethod
    def is_external(url: str) -> bool:
        parts = urlsplit(url)
        if parts.scheme in ("data", "blob", "about", "javascript"):
            return False
        return parts.hostname != LOCAL_HOST

    def _route(self, route):
        url = route.request.url
        if self.is_external(url):
            self.external.append(url)
            route.abort("blockedbyclient")
        else:
            route.continue_()

    def _on_failed(self, request):
        if not self.is_external(request.url):  # external ones are reported on their own
            self.failed.append(f"{request.url}: {request.failure}")

    def _on_response(self, response):
        if response.status >= 400:
            self.failed.append(f"{response.url}: HTTP {response.status}")

    def _on_finished(self, request):
        try:
            sizes = request.sizes()
        except Exception:  # the page or context went away meanwhile
            return
        self.transferred[request.url] = max(0, sizes.get("responseBodySize", 0)) + max(
            0, sizes.get("responseHeadersSize", 0))

    @property
    def transferred_bytes(self) -> int:
        return sum(self.transferred.values())

    def _on_console(self, message):
        if message.type == "error":
            where = message.location or {}
            self.console_errors.append(f"{message.text} ({where.get('url', '?')}:{where.get('lineNumber', '?')})")

    def open(self) -> None:
        self.page.goto(self.url, wait_until="load")
        self.page.wait_for_load_state("networkidle")

    def close(self) -> None:
        self.context.close()


@pytest.fixture(scope="module", autouse=True)
def _write_report():
    yield
    if REPORT:
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        (SCREENSHOTS / "browser-report.json").write_text(json.dumps(REPORT, indent=1, sort_keys=True))


@pytest.fixture
def visit(browser):
    visits: list[PageVisit] = []

    def _open(url: str) -> PageVisit:
        v = PageVisit(browser, url)
        visits.append(v)
        v.open()
        return v

    yield _open
    for v in visits:
        v.close()


# --------------------------------------------------------------------------------------
# browser-side probes (JavaScript evaluated in the page)

MATHS_PROBE = """async () => {
  const maths = [...document.querySelectorAll('.math')];
  if (maths.length && window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  return {
    count: maths.length,
    mathjax: !!(window.MathJax && MathJax.version),
    untypeset: maths.filter(m => !m.querySelector('mjx-container')).map(m => m.textContent.slice(0, 80)),
    errors: [...document.querySelectorAll('mjx-merror')].map(e => e.getAttribute('data-mjx-error') || e.textContent.slice(0, 80)),
  };
}"""

IMAGES_PROBE = """async () => {
  const imgs = [...document.images];
  for (const img of imgs) { img.loading = 'eager'; img.scrollIntoView(); }
  await Promise.all(imgs.map(img => img.decode().catch(() => null)));
  window.scrollTo(0, 0);
  return imgs.map(img => ({
    src: (img.currentSrc || img.src || '(no src)').slice(0, 100),
    width: img.naturalWidth,
    inArticle: !!img.closest('article'),
  }));
}"""

# open every dropdown (solutions, hidden cells), then measure each visible image in the
# article: its rendered width against its natural width (or the width its <img> asks for)
FIGURE_SIZES_PROBE = """async () => {
  document.querySelectorAll('details').forEach(d => { d.open = true; });
  document.querySelectorAll('button.toggle-button').forEach(b => {
    if (b.getAttribute('aria-expanded') === 'false') b.click();
  });
  await new Promise(r => setTimeout(r, 300));
  const imgs = [...document.querySelectorAll('article img')];
  for (const img of imgs) { img.loading = 'eager'; }
  await Promise.all(imgs.map(img => img.decode().catch(() => null)));
  return imgs.map(img => {
    const rect = img.getBoundingClientRect();
    const asked = parseFloat(img.getAttribute('width') || '');
    const caption = img.closest('figure')?.querySelector('figcaption')?.innerText;
    const section = img.closest('section')?.querySelector('h1, h2, h3, h4')?.textContent;
    return {
      where: ((caption || '').trim().slice(0, 70) || `in "${(section || '?').replace('#', '').trim()}"`),
      src: (img.getAttribute('src') || '').slice(0, 80),
      alt: (img.getAttribute('alt') || '').slice(0, 60),
      natural: img.naturalWidth,
      intended: asked > 0 ? asked : img.naturalWidth,
      rendered: rect.width,
      visible: rect.width > 0 && rect.height > 0,
    };
  });
}"""

STYLESHEETS_PROBE = """() => [...document.styleSheets]
  .filter(s => s.href)
  .map(s => { let rules = -1; try { rules = s.cssRules.length; } catch (e) {} return [s.href, rules]; })"""

WIDGET_VIEWS = 'script[type="application/vnd.jupyter.widget-view+json"]'
# the HTML manager renders each saved view into a <div class="widget-subarea"> before it
WIDGETS_RENDERED = """n => document.querySelectorAll('.widget-subarea > .jupyter-widgets').length >= n"""


# --------------------------------------------------------------------------------------
# tests


def test_site_has_a_favicon_ico():
    """/favicon.ico, which a browser asks for on the landing redirect (index.html, written by
    Jupyter Book without a <link rel="icon">), is an icon, not a 404."""
    icon = HTML / "favicon.ico"
    if not (HTML / "index.html").is_file():
        unavailable(f"{HTML} is not built: run `make book` first")
    assert icon.is_file(), "no favicon.ico at the top of the built site"
    data = icon.read_bytes()
    assert data[:4] == b"\x00\x00\x01\x00" and data[22:26] == b"\x89PNG", "favicon.ico is not a PNG icon"


def test_every_chapter_has_a_figure_minimum():
    missing = [doc for doc in DOCUMENTS if doc not in MIN_FIGURES]
    assert not missing, f"add these _toc.yml documents to MIN_FIGURES: {missing}"


@pytest.mark.parametrize("page_path", PAGES)
def test_page(site, visit, page_path):
    doc = page_path.removesuffix(".html")
    assert (HTML / page_path).is_file(), f"{page_path} was not built"
    v = visit(urljoin(site, page_path))
    page = v.page
    problems: list[str] = []  # every problem of the page, reported together

    maths = {"count": 0, "mathjax": False, "untypeset": [], "errors": []}
    if doc in DOCUMENTS:
        maths = page.evaluate(MATHS_PROBE)
        if maths["count"] and not maths["mathjax"]:
            problems.append("the page has maths but MathJax did not load")
        elif maths["untypeset"]:
            problems.append(f"maths not typeset by MathJax: {maths['untypeset']}")
        if maths["errors"]:
            problems.append(f"TeX errors in the maths: {maths['errors']}")

        sheets = page.evaluate(STYLESHEETS_PROBE)
        theme = [rules for href, rules in sheets if "sphinx-book-theme" in href]
        if not (theme and theme[0] > 0):
            problems.append(f"sphinx-book-theme CSS not in use; stylesheets: {sheets}")

    images = page.evaluate(IMAGES_PROBE)
    broken = [img["src"] for img in images if img["width"] == 0]
    if broken:
        problems.append(f"images that did not load: {broken}")
    shown = sum(1 for img in images if img["inArticle"] and img["width"] > 0)
    if shown < MIN_FIGURES.get(doc, 0):
        problems.append(
            f"{shown} image(s) shown in the article; MIN_FIGURES[{doc!r}] asks for {MIN_FIGURES[doc]}"
        )

    views = page.locator(WIDGET_VIEWS).count()
    if views:
        try:
            page.wait_for_function(WIDGETS_RENDERED, arg=views, timeout=30_000)
        except Exception:  # playwright's TimeoutError
            problems.append(f"{views} saved widget view(s) were not rendered by the HTML manager")

    if doc in DOCUMENTS and _is_notebook(doc):
        problems += _check_downloads(page, doc)

    if doc in SCREENSHOT_PAGES:
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SCREENSHOTS / f"{SCREENSHOT_PAGES[doc]}.png"), full_page=True)

    page.wait_for_load_state("networkidle")
    if v.transferred_bytes > MAX_PAGE_BYTES:
        biggest = sorted(v.transferred.items(), key=lambda kv: -kv[1])[:5]
        problems.append(
            f"the page transferred {v.transferred_bytes / 1e6:.2f} MB (limit {MAX_PAGE_BYTES / 1e6:.1f} MB); "
            f"largest: {[(urlsplit(u).path.rsplit('/', 1)[-1], n) for u, n in biggest]}"
        )
    manager = [u for u in v.requests if urlsplit(u).path.endswith(WIDGET_MANAGER_SCRIPTS)]
    if manager and not views:
        problems.append(f"the widget manager is loaded but no widget is on the page: {manager}")
    if any(urlsplit(u).path.endswith("fontawesome.js") for u in v.requests):
        problems.append("the page loads the theme's 1.5 MB icon-font script fontawesome.js")
    # (the landing redirect has no icon link of its own: test_site_has_a_favicon_ico)
    icon = None if doc == "index" else page.evaluate(
        "() => { const l = document.querySelector('link[rel~=\"icon\"]'); return l ? l.href : ''; }")
    if icon == "":
        problems.append("no <link rel=\"icon\">: the browser asks for /favicon.ico, a 404")
    elif icon:
        try:
            with urllib.request.urlopen(icon, timeout=30) as response:
                if response.status != 200:
                    problems.append(f"the favicon {icon} answers HTTP {response.status}")
        except OSError as err:
            problems.append(f"the favicon {icon} does not load: {err}")
    if v.external:
        problems.append(f"requests to other hosts than {LOCAL_HOST} (blocked): {sorted(set(v.external))}")
    if v.failed:
        problems.append(f"failed requests: {v.failed}")
    if v.console_errors:
        problems.append(f"console errors: {v.console_errors}")
    REPORT[page_path] = {
        "requests": len(v.requests),
        "external": sorted(set(v.external)),
        "maths": maths["count"],
        "images_in_article": shown,
        "widget_views": views,
        "transferred_bytes": v.transferred_bytes,
        "problems": problems,
    }
    assert not problems, f"{page_path}:\n  " + "\n  ".join(problems)


FIGURE_REPORT: dict[str, list[dict]] = {}


@pytest.mark.parametrize("doc", [d for d in DOCUMENTS if MIN_FIGURES.get(d, 0) > 0])
def test_figures_are_not_shrunk(site, visit, doc):
    """Every figure of the page is drawn at >= MIN_FIGURE_SCALE of its natural width."""
    v = visit(urljoin(site, f"{doc}.html"))
    figures = v.page.evaluate(FIGURE_SIZES_PROBE)
    measured = []
    for fig in figures:
        if not fig["visible"] or fig["intended"] <= 0:
            continue
        fig["scale"] = round(fig["rendered"] / fig["intended"], 3)
        measured.append(fig)
    FIGURE_REPORT[doc] = measured
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    (SCREENSHOTS / "figure-sizes.json").write_text(json.dumps(FIGURE_REPORT, indent=1, sort_keys=True))
    assert measured, f"{doc}: no visible figure measured"
    shrunk = [f for f in measured if f["scale"] < MIN_FIGURE_SCALE]
    assert not shrunk, (
        f"{doc}: {len(shrunk)} of {len(measured)} figures drawn below {MIN_FIGURE_SCALE:.0%} of their "
        "natural width (make them for the text column):\n  " + "\n  ".join(
            f"{f['where']} ({f['src'].rsplit('/', 1)[-1][:12]}): {f['intended']:.0f} px shown at "
            f"{f['rendered']:.0f} px ({f['scale']:.0%})"
            for f in shrunk)
    )


def _check_downloads(page, doc: str) -> list[str]:
    """The download menu offers the executed notebook and the MyST source, and both load."""
    links = page.eval_on_selector_all(
        ".dropdown-download-buttons a[href], a.btn-download-notebook-button, a.btn-download-source-button",
        "els => els.map(e => e.href)",
    )
    ipynb = [href for href in links if href.endswith(f"{doc}.ipynb")]
    source = [href for href in links if href.endswith(f"{doc}.md")]
    problems = []
    if not ipynb:
        problems.append(f"no .ipynb download offered; download links: {links}")
    else:
        with urllib.request.urlopen(ipynb[0], timeout=30) as response:
            raw = response.read().decode("utf-8")
        notebook = json.loads(raw)
        try:
            import nbformat

            nbformat.validate(nbformat.reads(raw, as_version=4))
        except ImportError:
            pass
        except Exception as err:  # nbformat.ValidationError
            problems.append(f"the downloaded .ipynb is not a valid notebook: {err}")
        code = [cell for cell in notebook.get("cells", []) if cell.get("cell_type") == "code"]
        if notebook.get("nbformat") != 4 or not code:
            problems.append("the downloaded .ipynb is not a notebook with code cells")
        elif not any(cell.get("outputs") for cell in code):
            problems.append("the downloaded .ipynb has no outputs: it is not the executed notebook")
        markdown = "\n".join("".join(c.get("source", "")) for c in notebook.get("cells", [])
                             if c.get("cell_type") == "markdown")
        raw = sorted(set(re.findall(r"\{(glue(?::\w+)?|cite(?::\w+)?|exercise|solution(?:-start|-end)?|"
                                    r"literalinclude|ref|numref|doc)\}", markdown)))
        if raw:
            problems.append(f"the downloaded .ipynb's markdown still has Sphinx markup: {raw}")
        if notebook.get("metadata", {}).get("kernelspec", {}).get("name") != "python3":
            problems.append("the downloaded .ipynb has no python3 kernelspec")
    if not source:
        problems.append(f"no .md download offered; download links: {links}")
    else:
        with urllib.request.urlopen(source[0], timeout=30) as response:
            text = response.read().decode("utf-8")
        if not (text.startswith("---") and "format_name: myst" in text):
            problems.append("the .md download is not the MyST notebook source")
    return problems


def test_q_explorer_slider_changes_frame(site, visit):
    """Chapter 7's Q-explorer fallback (a matplotlib JS-HTML animation in a
    ``.chasebook-explorer``): moving its slider shows another frame."""
    if not (HTML / f"{EXPLORER_PAGE}.html").is_file():
        unavailable(f"{EXPLORER_PAGE}.html was not built")
    v = visit(urljoin(site, f"{EXPLORER_PAGE}.html"))
    explorers = v.page.locator(".chasebook-explorer")
    if explorers.count() == 0:
        pytest.skip(f"{EXPLORER_PAGE} has no .chasebook-explorer yet")
    for i in range(explorers.count()):
        explorer = explorers.nth(i)
        slider = explorer.locator("input[type=range]").first
        frame = explorer.locator("img").first
        assert slider.count() and frame.count(), "an explorer needs a range slider and an <img> frame"
        minimum, maximum = (float(slider.get_attribute(a) or d) for a, d in (("min", "0"), ("max", "100")))
        assert maximum > minimum, "the explorer's slider has a single position"
        slider.scroll_into_view_if_needed()
        slider.focus()
        slider.press("Home")
        before = frame.get_attribute("src")
        assert before, "the explorer shows no frame"
        slider.press("End")  # a keyboard move, as a reader would make; fires `input`
        v.page.wait_for_function(
            "([img, old]) => img.getAttribute('src') !== old",
            arg=[frame.element_handle(), before],
            timeout=10_000,
        )
        assert frame.evaluate("img => img.naturalWidth") > 0
    assert not v.console_errors, f"console errors: {v.console_errors}"
    assert not v.external, f"requests to other hosts: {v.external}"


def _plain(text: str, markup: bool = True) -> str:
    """Text as a reader sees it (of HTML if ``markup``), to compare docstrings with table cells."""
    import html as html_module

    if markup:
        text = html_module.unescape(re.sub(r"<[^>]+>", "", text))
    for a, b in (("’", "'"), ("‘", "'"), ("“", '"'), ("”", '"'), ("`", ""), ("*", ""), ("\\|", "|")):
        text = text.replace(a, b)
    return " ".join(text.split())


def test_open_choice_table_shows_every_docstring_in_full():
    """Chapter 8's table of open choices shows each field's whole docstring (a `|` in it,
    as in |a|, must not end the cell and cut the rest of the row)."""
    page = HTML / "book" / "08_reproduction_notes.html"
    if not page.is_file():
        unavailable(f"{page} was not built")
    from chasebook import ChaseConfig

    docs = ChaseConfig.field_docs()
    rows = {}
    for row in re.findall(r"<tr[^>]*>(.*?)</tr>", page.read_text(encoding="utf8"), re.S):
        cells = re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row, re.S)
        if len(cells) >= 4 and _plain(cells[1]) in docs:
            rows[_plain(cells[1])] = _plain(cells[3])
    assert rows, "chapter 8 shows no table of ChaseConfig fields"
    cut = [name for name, shown in rows.items() if _plain(docs[name], markup=False) not in shown]
    assert not cut, f"rows whose docstring is not shown in full: {cut}"
