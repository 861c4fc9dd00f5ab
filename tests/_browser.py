"""What the browser tests share: Debian's Chromium and its flags, the skip-or-fail rule, and
loading a script of ``tools/`` as a module."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = Path(os.environ.get("CHASEBOOK_CHROMIUM", "/usr/bin/chromium"))
# headless, and none of Chromium's own background connections (the machine has no network)
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# set by the Makefile: a missing book or browser fails the test instead of skipping it
REQUIRE = os.environ.get("CHASEBOOK_REQUIRE_BOOK") == "1"


def unavailable(reason: str) -> None:
    """Skip for ``reason`` -- or fail, when the Makefile requires the browser tests to run."""
    if REQUIRE:
        pytest.fail(reason)
    pytest.skip(reason)


def load_tool(name: str) -> ModuleType:
    """Import ``tools/<name>.py`` (not a package) as the module ``chasebook_<name>``."""
    path = ROOT / "tools" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"chasebook_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module
