"""The bad-input table of ``tools/reliability_table.py``, run small: every category must have
zero silently accepted inputs, unrelated exceptions and hangs, and a sample of single-bit flips
of each saved file must all be detected or load identical data.  (The full table, every bit of
both files: ``make reliability``.)"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parent.parent / "tools" / "reliability_table.py"


@pytest.fixture(scope="module")
def table():
    spec = importlib.util.spec_from_file_location("reliability_table", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def assert_clean(tally):
    assert tally.tried > 0
    for outcome in ("silent", "unrelated", "hang"):
        assert tally.counts[outcome] == 0, (tally.name, outcome, tally.examples[outcome])
    assert tally.counts["clear"] == tally.tried


def test_environment_inputs(table):
    assert_clean(table.env_table())


def test_file_inputs(table, tmp_path):
    assert_clean(table.file_table(tmp_path))


def test_command_line_inputs(table, tmp_path):
    assert_clean(table.cli_table(tmp_path))


def test_api_arguments(table):
    worker = table.Worker(timeout=120)
    try:
        assert_clean(table.api_table(worker))
    finally:
        worker.close()


def test_config_values_at_and_beyond_the_bounds_of_some_fields(table):
    """A subset of the configuration rows (the full table takes about ten seconds more)."""
    tally = table.Tally("config subset")
    for name in ("action_noise", "n_units", "search_levels", "state_scale", "anneal"):
        for value in table.config_candidates(name):
            try:
                table.TINY.replace(**{name: value})
            except (ValueError, TypeError) as exc:
                assert f"ChaseConfig.{name}" in str(exc) or name in str(exc), (name, value)
                tally.add("clear", f"{name}={value!r}")
            else:
                tally.add("valid", f"{name}={value!r}")
    assert tally.counts["clear"] > 50


def test_single_bit_flips_sample(table, tmp_path):
    result, agents_path, result_path = table._saved_files(tmp_path)
    for path, loader, same in ((agents_path, table.load_agents, table._same_agents),
                               (result_path, table.load_result, table._same_result)):
        counts = table.flip_counts(path, loader, result, same, limit=400)
        assert counts["tried"] == 400
        assert counts["wrong"] == 0 and counts["unrelated"] == 0, counts
        assert counts["detected"] + counts["identical"] == 400
        assert counts["detected"] > 300
