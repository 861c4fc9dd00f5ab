"""``chasebook verify``: a committed trial regenerated and compared byte for byte, a planted
difference found and named, the sample chosen by its rule, and bad arguments refused.

The trial regenerated for real is the cheapest of the headline cell of the annealing map (by
the committed learning curves), the rule of the default sample's first check -- picked by the
rule, not by a stored seed, so the test keeps its meaning when the tables are regenerated.
"""

from __future__ import annotations

import argparse
import json
import shutil

import numpy as np
import pytest

from chasebook import ChaseConfig, load_agents, save_agents
from chasebook.cli import build_parser, main
from chasebook.study import annealing as study
from chasebook.study import verify

HEADLINE = ChaseConfig.headline()
HEADLINE_GAMMA = HEADLINE.gamma if HEADLINE.anneal else 1.0
HEADLINE_CELL = f"annealing_map:eta={HEADLINE.eta!r},gamma={HEADLINE_GAMMA!r}"
"""the headline cell of the map (constant step: gamma = 1)"""


def _cheapest_headline_seed() -> int:
    """The rule, computed here independently: the fewest training steps in the committed
    curves among the headline cell's trials."""
    table = study.load_table("annealing_map")
    cell = int(table[(table["eta"] == HEADLINE.eta)
                     & (table["gamma"] == HEADLINE_GAMMA)]["cell"].iloc[0])
    curves = study.load_curves_table("annealing_map")[cell]
    seeds = sorted(table[table["cell"] == cell]["seed"])
    return int(seeds[int(np.argmin(curves.sum(axis=1)))])


def _copy_map(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    for name in ("annealing_map.csv", "annealing_map_curves.csv"):
        shutil.copy(study.DATA_DIR / name, data / name)
    return data


# ---------------------------------------------------------------------------- the sample
def test_default_sample_follows_its_rule(capsys):
    checks = verify.plan()
    assert [c.name for c in checks] == ["annealing_map"] * 3 + ["sensitivity_update_action",
                                                                "headline_agents"]
    assert checks[0].seed == _cheapest_headline_seed()
    table = study.load_table("annealing_map")
    first = table.iloc[checks[0].row]
    assert (first["eta"], first["gamma"], first["seed"]) == (HEADLINE.eta, HEADLINE_GAMMA,
                                                             checks[0].seed)
    assert [table.iloc[c.row]["gamma"] for c in checks[1:3]] == [0.996, 0.996]
    assert table.iloc[checks[2].row]["eta"] == 0.5
    # each is the cheapest of its cell by the committed curves
    for c in checks[:3]:
        row = table.iloc[c.row]
        same = verify.plan([f"annealing_map:eta={float(row['eta'])!r},"
                            f"gamma={float(row['gamma'])!r}"], sample=10)
        assert c == same[0] and all(c.cost <= other.cost for other in same)
    # the agents check does not repeat the headline cell's trial
    assert checks[4].kind == "agents" and checks[4].seed != checks[0].seed
    assert main(["verify", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(checks) and "training steps" in lines[0]


def test_all_tables_names_every_committed_artefact():
    checks = verify.plan(all_tables=True)
    assert {c.name for c in checks} == set(study.TABLES) | set(study.AGENTS)


# ------------------------------------------------------------------------- regenerating
@pytest.mark.slow
def test_the_cheapest_headline_trial_regenerates_equal(capsys):
    from chasebook.base.provenance import machine_record

    code = main(["verify", "--table", HEADLINE_CELL, "--workers", "1"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert f"seed {_cheapest_headline_seed()}" in out
    trial = [line for line in out.splitlines() if line.startswith("  annealing_map")]
    assert len(trial) == 1 and " equal " in trial[0] and trial[0].rstrip().endswith(" s")
    assert out.splitlines()[1].startswith("this machine:")
    assert machine_record()["cpu"]["model"] in out
    assert "committed data:" in out
    assert "1 equal, 0 differ" in out


@pytest.mark.slow
def test_a_planted_difference_is_found_and_named(tmp_path, capsys):
    """One digit of the trial's first measure changed in a copy of the table: exit 1, the
    trial reported as differing at that field (the first one compared after the axes)."""
    data = _copy_map(tmp_path)
    (check,) = verify.plan([HEADLINE_CELL], data_dir=data)
    lines = (data / "annealing_map.csv").read_text().splitlines()
    header = lines[0].split(",")
    fields = lines[1 + check.row].split(",")
    k = header.index("final_window_steps")
    digit = next(i for i, ch in enumerate(fields[k]) if ch.isdigit())
    planted = fields[k][:digit] + str((int(fields[k][digit]) + 1) % 10) + fields[k][digit + 1:]
    fields[k] = planted
    lines[1 + check.row] = ",".join(fields)
    (data / "annealing_map.csv").write_text("\n".join(lines) + "\n")

    code = main(["verify", "--table", HEADLINE_CELL, "--data-dir", str(data),
                 "--workers", "1"])
    out = capsys.readouterr().out
    assert code == 1, out
    (trial,) = [line for line in out.splitlines() if line.startswith("  annealing_map")]
    assert " differs " in trial
    assert f"final_window_steps: committed {planted}, here " in trial
    assert "1 differs" in out


def test_npz_comparison_names_the_first_differing_element(tmp_path):
    path = study.committed_agent_paths("headline")[0]
    (a, b), meta = load_agents(path)
    assert verify.compare_npz(path.read_bytes(), path.read_bytes()) == ""
    weights = a.net.weights
    weights.flat[3] = np.nextafter(weights.flat[3], np.inf)      # one unit in the last place
    changed = save_agents(tmp_path / "changed.npz", (a, b), meta["config"], seed=meta["seed"])
    detail = verify.compare_npz(path.read_bytes(), changed.read_bytes())
    index = ", ".join(map(str, np.unravel_index(3, weights.shape)))
    assert detail.startswith(f"A_weights[{index}]: committed ")
    assert "1 of" in detail


def test_provenance_of_the_committed_data_is_shown(tmp_path):
    """The header lists the machine of each sampled artefact's provenance file, and says
    when a record describes another version of the file."""
    from chasebook.base.provenance import write_provenance

    data = _copy_map(tmp_path)
    write_provenance(data / "annealing_map.csv", study.TABLES["annealing_map"])
    checks = verify.plan([HEADLINE_CELL], data_dir=data)
    ((line, names, note),) = verify.committed_records(checks, data)
    assert names == ["annealing_map"] and "numba target" in line and note == ""
    with open(data / "annealing_map.csv", "a") as fh:
        fh.write("\n")
    ((line, names, note),) = verify.committed_records(checks, data)
    assert "describes other versions of annealing_map.csv" in note


# ----------------------------------------------------------------------------- arguments
@pytest.mark.parametrize("argv, words", [
    (["--table", "nope"], "no committed table or agents 'nope'"),
    (["--table", "annealing_map:rho=1"], "has no axis 'rho'"),
    (["--table", "annealing_map:eta=0.123"], "no trial of annealing_map has eta=0.123"),
    (["--table", "annealing_map:eta=abc"], "is not a finite number"),
    (["--table", "annealing_map:eta"], "expected NAME:FIELD=VALUE"),
    (["--table", "headline_agents:eta=0.1"], "no cells to select"),
    (["--table", "sensitivity_max_steps", "--seeds", "99"], "no committed trial of seed(s) [99]"),
    (["--table", "sensitivity_max_steps", "--sample", "11"], "--sample 11 but it has 10"),
    (["--sample", "2", "--seeds", "1"], "exclude each other"),
    (["--all-tables", "--table", "annealing_map"], "exclude each other"),
    (["--seeds", "3-1"], "is empty"),
    (["--sample", "0"], "sample must be a positive integer"),
    (["--workers", "two"], "workers must be an integer"),
    (["--data-dir", "MISSING"], "no such directory"),
    (["--data-dir", "EMPTY"], "no committed table annealing_map.csv"),
])
def test_bad_arguments_exit_2_with_one_line(argv, words, tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    argv = [str(tmp_path / "missing") if a == "MISSING" else
            str(tmp_path / "empty") if a == "EMPTY" else a for a in argv]
    try:
        code = main(["verify", *argv])
    except SystemExit as exc:                   # argparse's own errors
        code = exc.code
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "error:" in lines[0] and words in lines[0], captured.err


def test_every_option_states_its_default():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    options = [a for a in sub.choices["verify"]._actions if a.option_strings
               and a.dest != "help"]
    assert {a.dest for a in options} >= {"table", "all_tables", "sample", "seeds", "workers",
                                         "data_dir", "list"}
    for action in options:
        assert "(default:" in action.help, action.dest


def test_checks_travel_to_worker_processes_as_plain_data():
    """The pool sends each check as a dict (JSON-like), and gets it back intact."""
    from dataclasses import asdict

    for check in verify.plan():
        assert verify.Check(**json.loads(json.dumps(asdict(check)))) == check
