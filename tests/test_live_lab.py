"""The live path: a chapter run in JupyterLab, in a real browser.

JupyterLab (with jupytext and jupyterlab-myst, the ``lab`` extra) is started headless on a free
port of 127.0.0.1 with a token, on a temporary folder holding the live form of chapter 7 that
``make lab`` writes (``tools/live_chapters.py``).  Headless Chromium opens the chapter through
jupytext, runs all cells (quick budget: ``CHASEBOOK_QUICK=1`` in the kernel's environment) and
checks what a student sees:

* the rendered markdown shows numbers, not roles: no ``{glue``, ``{cite``, ``{exercise``,
  ``{solution``, ``{literalinclude``, ``{ref``/``{numref``/``{doc`` text, and every inline
  expression was evaluated (none is left as its ``glued(...)`` source);
* exercises show as "Exercise 7.k" and the reference list is there;
* the Q-explorer's slider (typed into its readout) and a situation button each change its image;
* the pre-rendered explorer's player buttons show their icons, and no other host is asked.

The server is shut down at the end.  Without Chromium, playwright or the ``lab`` extra the
test skips, unless ``CHASEBOOK_REQUIRE_BOOK=1`` (set by ``make test``), when it fails.
Screenshots go to ``_build/screenshots/live-07_q_function.png`` and (the pre-rendered
explorer, whose player buttons are drawn inline) ``live-07_static_explorer.png``.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from _browser import CHROMIUM, CHROMIUM_ARGS, load_tool, unavailable

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
CHAPTER = ROOT / "book" / "07_q_function.md"
SCREENSHOTS = ROOT / "_build" / "screenshots"
HOST = "127.0.0.1"
RUN_TIMEOUT_S = 600  # run all cells of the chapter (quick budget; about a minute alone)

# text that only shows when the markup of the book was not converted or not evaluated
# Requests to other hosts that the live chapter is allowed to make (blocked like all others but
# not failed on): none.  The explorer's pre-rendered animation comes from
# chasebook.plotting.animation_html, which drops matplotlib's CDN icon stylesheet and draws
# the play buttons inline.
KNOWN_EXTERNAL: set[str] = set()

RAW_MARKUP = re.compile(r"\{(glue|glue:text|glue:figure|cite|cite:t|cite:p|exercise|solution|"
                        r"solution-start|solution-end|literalinclude|ref|numref|doc|eval)\}")




def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _write_settings(settings: Path) -> None:
    """User settings of the test's JupyterLab: .md opens with jupytext, every cell stays in
    the DOM (no windowing), no news or update checks (no request leaves the machine)."""
    values = {
        "@jupyterlab/docmanager-extension/plugin": {
            "defaultViewers": {"markdown": "Jupytext Notebook", "myst": "Jupytext Notebook"}
        },
        "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none"},
        "@jupyterlab/apputils-extension/notification": {"checkForUpdates": False, "fetchNews": "false"},
    }
    for plugin, value in values.items():
        path = settings / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(value))


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab server on a temporary root holding chapter 7's live form."""
    for module in ("jupyterlab", "jupyterlab_myst", "jupytext", "playwright"):
        if importlib.util.find_spec(module) is None:
            unavailable(f"{module} is not installed: `pip install -e .[lab,test]` (make install)")
    if not CHROMIUM.is_file():
        unavailable(f"{CHROMIUM} is missing: run `make chromium` (Debian's chromium)")
    base = tmp_path_factory.mktemp("lab")
    root = base / "root"
    # chapters/ one folder down, as book/ is: the chapter's ../_build cache stays inside root
    written = load_tool("live_chapters").write_live(root / "chapters", [CHAPTER])
    assert [p.name for p in written] == [CHAPTER.name]
    _write_settings(base / "settings")
    token = secrets.token_hex(16)
    port = _free_port()
    env = {
        **os.environ,
        "CHASEBOOK_QUICK": "1",
        "JUPYTER_CONFIG_DIR": str(base / "config"),
        "JUPYTER_RUNTIME_DIR": str(base / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(base / "settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(base / "workspaces"),
        "MPLBACKEND": "module://matplotlib_inline.backend_inline",
    }
    command = [
        sys.executable, "-m", "jupyterlab", "--no-browser",
        f"--ServerApp.ip={HOST}", f"--ServerApp.port={port}", "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
        "--LabApp.news_url=", "--LabApp.check_for_updates_class=jupyterlab.handlers.announcements.NeverCheckForUpdate",
        # window.jupyterapp: the test waits for the kernel and runs all cells through the
        # app's own command (the Run menu's "Run All Cells")
        "--LabApp.expose_app_in_browser=True",
    ]
    if hasattr(os, "getuid") and os.getuid() == 0:
        command.append("--allow-root")
    log = (base / "jupyterlab.log").open("w")
    server = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=root)
    url = f"http://{HOST}:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            if server.poll() is not None:
                pytest.fail(f"JupyterLab exited ({server.returncode}):\n{(base / 'jupyterlab.log').read_text()[-3000:]}")
            try:
                with urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("JupyterLab did not answer within 120 s")
            time.sleep(0.5)
        yield {"url": url, "token": token, "root": root, "log": base / "jupyterlab.log"}
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=30)
        log.close()
        shutil.rmtree(root / "_build", ignore_errors=True)


@pytest.fixture(scope="module")
def page(lab):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        external: list[str] = []

        def route(r):
            url = r.request.url
            host = url.split("/")[2].split(":")[0] if "://" in url else HOST
            if url.startswith(("data:", "blob:")) or host == HOST:
                r.continue_()
            else:
                if url not in KNOWN_EXTERNAL:
                    external.append(url)
                r.abort("blockedbyclient")

        context.route("**/*", route)
        p = context.new_page()
        p.set_default_timeout(120_000)
        errors: list[str] = []
        p.on("pageerror", lambda e: errors.append(str(e)))
        p.goto(f"{lab['url']}/lab/tree/chapters/{CHAPTER.name}?token={lab['token']}")
        p.wait_for_selector(".jp-Notebook .jp-Cell", timeout=120_000)
        _wait_kernel_idle(p)
        _run_all(p)
        try:
            yield p
        finally:
            SCREENSHOTS.mkdir(parents=True, exist_ok=True)
            p.screenshot(path=str(SCREENSHOTS / "live-07_q_function.png"))
            context.close()
            browser.close()
        assert not external, f"JupyterLab requested other hosts: {sorted(set(external))}"


def _wait_kernel_idle(p, timeout_ms: int = 120_000) -> None:
    p.wait_for_function(
        """() => { const s = document.querySelector('.jp-Notebook-ExecutionIndicator');
                   return s && s.getAttribute('data-status') === 'idle'; }""",
        timeout=timeout_ms,
    )


RUN_ALL = """async () => {
  const panel = window.jupyterapp.shell.currentWidget;
  await panel.context.ready;
  await panel.sessionContext.ready;
  const kernel = panel.sessionContext.session.kernel;
  for (let i = 0; i < 1200 && kernel.connectionStatus !== 'connected'; i++) {
    await new Promise(r => setTimeout(r, 100));
  }
  await kernel.requestKernelInfo();
  return await window.jupyterapp.commands.execute('notebook:run-all-cells');
}"""

ALL_EXECUTED = """() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const code = panel.content.widgets.filter(c => c.model.type === 'code');
  return code.length > 0 && code.every(c => c.model.executionCount !== null);
}"""


def _run_all(p) -> None:
    p.wait_for_function("() => window.jupyterapp && window.jupyterapp.shell.currentWidget "
                        "&& window.jupyterapp.shell.currentWidget.sessionContext", timeout=120_000)
    p.evaluate(RUN_ALL)
    p.wait_for_function(ALL_EXECUTED, timeout=RUN_TIMEOUT_S * 1000)
    _wait_kernel_idle(p)
    errors = p.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.error']")
    tracebacks = errors.all_inner_texts()
    assert not tracebacks, f"cells raised:\n{tracebacks[0][:2000]}"


def test_markdown_renders_numbers_not_roles(page):
    # jupyterlab-myst renders each markdown cell into a .myst widget
    texts = page.locator(".jp-MarkdownCell .myst").all_inner_texts()
    assert len(texts) > 10, f"only {len(texts)} rendered markdown cells"
    text = "\n".join(texts)
    raw = sorted(set(RAW_MARKUP.findall(text)))
    assert not raw, f"raw MyST markup in the rendered markdown: {raw}"
    # an inline expression that was never evaluated shows its source
    assert "glued(" not in text, "inline expressions left unevaluated: " + \
        ", ".join(re.findall(r"glued\([^)]*\)", text)[:5])
    frames = re.search(r"The (\d+) frames of Fig\. 7\.\d+ take (\d+) kB", text)
    assert frames, "the explorer's frame count and size are not rendered as numbers"
    assert re.search(r"Exercise 7\.1", text), "exercises are not shown as 'Exercise 7.k'"
    assert "Tamakoshi and Ishii [2002]" in text, "the citation is not rendered as author-year text"
    assert re.search(r"References.{0,40}?\[Tamakoshi and Ishii, 2002\] Tamakoshi, H\.", text, re.S), \
        "no reference list"


def _explorer_image_src(p) -> str:
    image = p.locator(".widget-image, .jupyter-widget-image, img.jupyter-widgets").first
    image.wait_for(state="attached", timeout=60_000)
    return image.get_attribute("src") or ""


def _wait_image_change(p, before: str) -> str:
    p.wait_for_function(
        """old => { const img = document.querySelector('.widget-image, .jupyter-widget-image, img.jupyter-widgets');
                    return img && img.getAttribute('src') && img.getAttribute('src') !== old
                           && img.naturalWidth > 0; }""",
        arg=before, timeout=60_000,
    )
    return _explorer_image_src(p)


def test_q_explorer_slider_and_button_change_the_image(page):
    before = _explorer_image_src(page)
    assert before, "the Q-explorer shows no image"
    sliders = page.locator(".widget-slider")
    assert sliders.count() >= 5, f"expected the explorer's five sliders, found {sliders.count()}"
    # B's x slider (the third: A x, A y, B x, B y, snapshot): type a value into its readout
    readout = sliders.nth(2).locator(".widget-readout")
    readout.scroll_into_view_if_needed()
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("1.50")
    page.keyboard.press("Enter")
    after_slider = _wait_image_change(page, before)
    button = page.locator(".jupyter-button", has_text="situation B-1").first
    button.scroll_into_view_if_needed()
    button.click()
    after_button = _wait_image_change(page, after_slider)
    assert len({before, after_slider, after_button}) == 3


BUTTON_ICONS = """el => Array.from(el.querySelectorAll('button')).map(b => {
  const svg = b.querySelector('svg');
  const box = svg ? svg.getBoundingClientRect() : null;
  const drawn = svg ? svg.querySelectorAll('path, rect').length : 0;
  return {title: b.title, width: box ? box.width : 0, height: box ? box.height : 0, drawn};
})"""


def test_static_explorer_player_buttons_show_icons_offline(page):
    # the pre-rendered explorer (matplotlib's JS player) draws its buttons inline, with no
    # icon font from the web (every other host is blocked; the fixture fails on any request)
    controls = page.locator(".chasebook-explorer .anim-buttons").first
    controls.scroll_into_view_if_needed()
    icons = controls.evaluate(BUTTON_ICONS)
    assert [i["title"] for i in icons] == [
        "Decrease speed", "First frame", "Previous frame", "Play backwards", "Pause", "Play",
        "Next frame", "Last frame", "Increase speed"]
    blank = [i["title"] for i in icons
             if not (i["drawn"] and i["width"] >= 8 and i["height"] >= 8)]
    assert not blank, f"player buttons without a visible icon: {blank}"
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.locator(".chasebook-explorer").first.screenshot(
        path=str(SCREENSHOTS / "live-07_static_explorer.png"))
