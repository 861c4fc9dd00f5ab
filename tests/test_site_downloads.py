"""The built site serves the package: the landing page links a wheel and a source archive that
exist beside the pages, carry the package's version, and install with pip into a fresh virtual
environment (without dependencies: the test needs no network), where the package's files and
its committed data are present."""

from __future__ import annotations

import re
import subprocess
import tarfile
import venv
from importlib.metadata import version
from pathlib import Path

from _browser import ROOT, unavailable

SITE = ROOT / "_build" / "html"
INTRO = SITE / "book" / "intro.html"


def _links() -> dict[str, Path]:
    if not INTRO.is_file():
        unavailable(f"the built book is missing ({INTRO}); run make book")
    html = INTRO.read_text()
    hrefs = re.findall(r'<a class="package-download" href="([^"]+)"', html)
    return {h: (INTRO.parent / h).resolve() for h in hrefs}


def test_landing_page_links_a_wheel_and_an_sdist_of_this_version():
    links = _links()
    names = sorted(p.name for p in links.values())
    v = version("chasebook")
    assert names == sorted([f"chasebook-{v}-py3-none-any.whl", f"chasebook-{v}.tar.gz"]), names
    for href, path in links.items():
        assert path.is_file(), f"{href} does not exist in the built site"
        assert SITE.resolve() in path.parents, href        # served by the site itself


SHIPPED = ("data/annealing_map.csv", "study/stats.py", "study/sweep/runner.py",
           *(f"{folder}/__init__.py" for folder in ("base", "model", "task", "kernels",
                                                     "learner", "envs", "learning", "study",
                                                     "study/sweep", "plotting")))
"""files the wheel must hold: the data, a module and a package inside a folder, every folder"""


def test_the_wheel_installs_into_a_fresh_venv(tmp_path):
    wheel = next(p for p in _links().values() if p.suffix == ".whl")
    env = tmp_path / "env"
    venv.create(env, with_pip=True)
    python = env / "bin" / "python"
    done = subprocess.run([python, "-m", "pip", "install", "--no-deps", "--no-index", "--quiet",
                           str(wheel)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    probe = ("import importlib.metadata as m, importlib.util as u, pathlib;"
             "spec = u.find_spec('chasebook');"
             "root = pathlib.Path(spec.origin).parent;"
             "print(m.version('chasebook'));"
             f"print(*((root / f).is_file() for f in {SHIPPED!r}))")
    # run outside the source tree, so that only the installed copy can be imported
    out = subprocess.run([python, "-c", probe], capture_output=True, text=True, check=True,
                         cwd=tmp_path)
    assert out.stdout.split() == [version("chasebook")] + ["True"] * len(SHIPPED)
    assert str(env) in subprocess.run(
        [python, "-c", "import importlib.util as u; print(u.find_spec('chasebook').origin)"],
        capture_output=True, text=True, check=True, cwd=tmp_path).stdout


def test_the_sdist_holds_the_package_and_its_data():
    sdist = next(p for p in _links().values() if p.name.endswith(".tar.gz"))
    with tarfile.open(sdist) as tar:
        names = tar.getnames()
    top = f"chasebook-{version('chasebook')}"
    for member in ("pyproject.toml", "chasebook/__init__.py",
                   *(f"chasebook/{f}" for f in SHIPPED)):
        assert f"{top}/{member}" in names, member
    assert not any("__pycache__" in n for n in names)
