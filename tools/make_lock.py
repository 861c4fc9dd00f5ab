"""Write the lock file of exact versions that ``make install`` installs with (``make lock``).

A fresh virtual environment in a temporary folder, ``pip install -e ".[EXTRAS]"`` from the ranges of
``pyproject.toml`` (no constraints), then ``pip freeze --exclude chasebook``: every package the
book's environment holds, at the version pip chose today, under a header saying how the file was
made.  The file is written only when every step succeeded; the temporary environment is removed.

    python tools/make_lock.py [--extras book,test,...] [--out constraints.txt]

The Python that runs this script makes the environment, so run it with the interpreter that
``make install`` uses (the Makefile's ``$(PYTHON)``).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = "book,test,lab,pettingzoo,progress,sweep,dask"
"""the extras ``make install`` installs (the Makefile passes its own list)"""


def header(extras: str) -> list[str]:
    """The comment lines at the top of the lock file."""
    spec = f'".[{extras}]"'
    return [
        "# Exact versions of every package that 'make install' puts into .venv beside chasebook:",
        f"# the Makefile installs with 'pip install -c constraints.txt -e {spec}',",
        "# so the book is rebuilt with these versions; pyproject.toml keeps the ranges for users.",
        f"# Made by 'make lock' (tools/make_lock.py: a fresh temporary venv, pip install -e {spec}",
        "# from pyproject.toml's ranges, then 'pip freeze --exclude chasebook'), with Python "
        f"{platform.python_version()} on {platform.system()} {platform.machine()}.",
    ]


def freeze(extras: str) -> list[str]:
    """The ``pip freeze`` lines of a fresh environment with chasebook[extras] installed."""
    with tempfile.TemporaryDirectory(prefix="chasebook-lock-") as tmp:
        env_dir = Path(tmp) / "venv"
        print(f"make_lock: fresh environment in {env_dir}", flush=True)
        venv.create(env_dir, with_pip=True)
        python = env_dir / ("Scripts" if os.name == "nt" else "bin") / "python"
        run = dict(check=True, cwd=ROOT)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--upgrade", "pip"],
                       **run)
        print(f"make_lock: pip install -e .[{extras}] from pyproject.toml's ranges", flush=True)
        # editable, as make install does (a plain install would leave build/ in the tree)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "-e", f".[{extras}]"],
                       **run)
        out = subprocess.run([str(python), "-m", "pip", "freeze", "--exclude", "chasebook"],
                             capture_output=True, text=True, **run).stdout
    lines = [line for line in out.splitlines() if line.strip()]
    odd = [line for line in lines if "==" not in line or line.startswith("-e")]
    if odd:
        raise SystemExit(f"make_lock: error: pip freeze gave lines that are not NAME==VERSION "
                         f"(a local or editable install?): {odd}")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--extras", default=EXTRAS,
                        help=f"extras of chasebook to install (default: {EXTRAS})")
    parser.add_argument("--out", default=str(ROOT / "constraints.txt"),
                        help="the lock file to write (default: constraints.txt at the top of "
                             "the repository)")
    args = parser.parse_args(argv)
    if not args.extras or any(not e.strip() for e in args.extras.split(",")):
        parser.error(f"--extras must be a comma-separated list of extras, got {args.extras!r}")
    lines = header(args.extras) + freeze(args.extras)
    out = Path(args.out)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, out)
    print(f"make_lock: {len(lines) - len(header(args.extras))} pinned packages -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
