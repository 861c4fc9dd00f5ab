"""Build the package's wheel and source archive into ``book/_extra/downloads/`` (``make book``
runs this before the book), so that the built site serves them at ``downloads/`` beside its
pages (``html_extra_path`` in ``_config.yml``); the landing page links them.

Offline: the installed setuptools builds both (no build isolation, nothing downloaded).  The
build runs in a temporary copy of the sources, so the working tree stays clean.

    python tools/site_downloads.py            # into book/_extra/downloads/
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "book" / "_extra" / "downloads"
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "chasebook")
"""what the package's build needs (the wheel and the source archive hold the package)"""


def build(out: Path = OUT) -> list[Path]:
    """Build the wheel and the sdist into ``out`` (emptied first); return their paths."""
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    with tempfile.TemporaryDirectory(prefix="chasebook-dist-") as tmp:
        src = Path(tmp) / "src"
        src.mkdir()
        for name in SOURCES:
            path = ROOT / name
            if path.is_dir():
                shutil.copytree(path, src / name,
                                ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi",
                                                              "*.nbc"))
            elif path.is_file():
                shutil.copy2(path, src / name)
        for command in ([sys.executable, "-m", "pip", "wheel", "--no-deps",
                         "--no-build-isolation", "--quiet", "-w", str(out), str(src)],
                        [sys.executable, "-c", "import sys; from setuptools import build_meta;"
                         " build_meta.build_sdist(sys.argv[1])", str(out)]):
            subprocess.run(command, cwd=src, check=True, stdout=subprocess.DEVNULL)
    files = sorted(out.iterdir())
    if not any(f.suffix == ".whl" for f in files) or not any(f.name.endswith(".tar.gz")
                                                              for f in files):
        raise SystemExit(f"site_downloads: expected a wheel and a .tar.gz in {out}, got "
                         f"{[f.name for f in files]}")
    return files


def main() -> int:
    for path in build():
        print(f"site_downloads: {path.relative_to(ROOT)} ({path.stat().st_size // 1024} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
