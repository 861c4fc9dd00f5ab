"""``tools/regenerate_data.py`` (``make data``): every committed artefact's documented command,
run with every core and resumable, and the committed provenance files shipped with the package.

The regeneration itself takes half an hour or more, so it is checked here by its dry run; a
real run of one table goes through the same steps (``--only NAME``).
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from chasebook.study import annealing as study

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tools" / "regenerate_data.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          cwd=ROOT)


def test_dry_run_lists_every_documented_command(tmp_path):
    done = _run("--dry-run", "--workers", "2", "--data-dir", str(tmp_path / "data"))
    assert done.returncode == 0, done.stderr
    out = done.stdout
    for name, command in {**study.TABLES, **study.AGENTS}.items():
        assert f"] {name}: {command}\n" in out
    for name, command in study.CURVES.items():
        # the curves command as documented, writing into --data-dir
        store = command.split()[4]
        assert f"python -m chasebook.study.annealing curves {store} " in out
        assert f"{name}.csv" in out
    sweeps = [line for line in out.splitlines() if "chasebook.cli sweep" in line]
    assert len(sweeps) == len(study.TABLES)
    assert all(line.endswith("--workers 2 --resume") for line in sweeps)
    assert "chasebook.cli train --config headline --trials 10 --seed 0" in out
    assert not (tmp_path / "data").exists()                  # a dry run writes nothing
    assert str(ROOT) not in out                              # commands as a person types them


def test_only_selects_and_names_what_is_wrong():
    done = _run("--dry-run", "--only", "sensitivity_max_steps")
    assert done.returncode == 0 and "[1/1] sensitivity_max_steps:" in done.stdout
    for bad, words in (("annealing_map_curves", "use --only annealing_map"),
                       ("nope", "no such committed table or agents set")):
        done = _run("--dry-run", "--only", bad)
        assert done.returncode == 2 and words in done.stderr


def _script():
    spec = importlib.util.spec_from_file_location("regenerate_data", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_trial_sources_are_the_files_trials_run():
    sources = _script().trial_sources()
    for name in ("learning/engine.py", "study/sweep/runner.py", "base/config.py", "learning/io.py",
                 "cli.py", "kernels/search.py", "kernels/update.py", "kernels/world.py",
                 "task/chase.py", "task/env.py"):
        assert name in sources
    for name in ("study/verify.py", "base/provenance.py", "study/annealing.py", "bench.py",
                 "widgets.py"):
        assert name not in sources
    assert not any(name.startswith("plotting/") for name in sources)


def test_a_store_of_other_sources_is_refused_naming_the_change(tmp_path):
    work = tmp_path / "work"
    store = work / "sensitivity-max_steps"
    store.mkdir(parents=True)
    (store / "manifest.json").write_text("{}")
    sources = _script().trial_sources()
    sources["base/config.py"] = "0" * 64
    (work / "sensitivity-max_steps.sources.json").write_text(json.dumps({"files": sources}))
    done = _run("--only", "sensitivity_max_steps", "--work-dir", str(work),
                "--data-dir", str(tmp_path / "data"))
    assert done.returncode == 1
    assert "the trial sources changed since it was started: chasebook/base/config.py;" in done.stderr
    assert "--fresh" in done.stderr and "--resume-changed" in done.stderr
    assert not (tmp_path / "data").exists()


@pytest.mark.parametrize("name", sorted(study.TABLES) + sorted(study.CURVES))
def test_every_committed_table_has_its_command(name):
    assert (study.DATA_DIR / f"{name}.csv").is_file()


def test_package_data_ships_the_provenance_files():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = config["tool"]["setuptools"]["package-data"]["chasebook"]
    assert "data/*.json" in patterns          # data/<name>.provenance.json
