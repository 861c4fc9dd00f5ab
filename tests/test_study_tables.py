"""The committed tables of the annealing study: regenerated in part byte for byte, and the
claims the book makes about them.

Chapters 6 and 8 compute every sentence about annealing from these tables; the tests below
assert the same statements, so a regenerated table that changes the story fails here (and in
the book's own cells) instead of silently changing the text.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from chasebook import ChaseConfig
from chasebook.study import annealing as study
from chasebook.study.sweep import Grid, run_sweep
from chasebook.study.verdicts import verdicts

HEADLINE = ChaseConfig.headline()
HEADLINE_GAMMA = HEADLINE.gamma if HEADLINE.anneal else 1.0


@pytest.fixture(scope="module")
def map_table():
    return study.load_table("annealing_map")


@pytest.fixture(scope="module")
def rho_table():
    return study.load_table("annealing_map_rho0.1")


@pytest.fixture(scope="module")
def cells(map_table):
    return study.map_summary(map_table)


@pytest.fixture(scope="module")
def pooled():
    return study.pooled_map()


@pytest.fixture(scope="module")
def effects(pooled):
    return study.annealing_effects(pooled)


def _committed_line(name: str, **values) -> str:
    """The committed CSV line of one trial, without its leading ``cell`` index."""
    table = study.load_table(name)
    mask = np.ones(len(table), dtype=bool)
    for k, v in values.items():
        mask &= table[k].to_numpy() == v
    (index,) = np.flatnonzero(mask)
    lines = study.table_path(name).read_text().splitlines()
    return lines[1 + index].split(",", 1)[1]


REGENERATED = {"eta": 0.1, "gamma": 1.0, "seed": 4}
"""the trial regenerated from scratch: one of the headline cell, among the cheapest of the map
(about 21,000 steps in its 1000 episodes), so it takes seconds"""


@pytest.mark.slow
def test_one_committed_trial_regenerates_byte_for_byte(tmp_path):
    grid = Grid.product(HEADLINE, anneal=[True], eta=[REGENERATED["eta"]],
                        gamma=[REGENERATED["gamma"]])
    run_sweep(grid, [REGENERATED["seed"]], store=tmp_path / "store", workers=1)
    fresh = (tmp_path / "store" / "trials.csv").read_text().splitlines()
    assert fresh[0] == study.table_path("annealing_map").read_text().splitlines()[0]
    assert fresh[1].split(",", 1)[1] == _committed_line("annealing_map", **REGENERATED)
    curves = study.curves_table(tmp_path / "store")
    committed = study.load_curves_table("annealing_map")
    cell = int(study.load_table("annealing_map").query(
        f"eta == {REGENERATED['eta']} and gamma == {REGENERATED['gamma']}")["cell"].iloc[0])
    row = committed[cell][REGENERATED["seed"]]
    assert np.array_equal(curves.iloc[0, 2:].to_numpy(dtype=float), row)


@pytest.mark.slow
def test_a_trial_of_a_new_open_choice_regenerates_byte_for_byte(tmp_path):
    """The sensitivity tables follow the same rule: seed 4 of the executed-action flip."""
    grid = Grid.product(HEADLINE, update_action=["executed"])
    run_sweep(grid, [REGENERATED["seed"]], store=tmp_path / "store", workers=1)
    fresh = (tmp_path / "store" / "trials.csv").read_text().splitlines()
    committed = study.table_path("sensitivity_update_action").read_text().splitlines()
    assert fresh[0] == committed[0]
    assert fresh[1] == committed[1 + REGENERATED["seed"]]


def test_tables_have_ten_trials_per_cell_and_every_cell(map_table, rho_table):
    for table, etas, gammas in ((map_table, study.MAP_ETAS, study.MAP_GAMMAS),
                                (rho_table, study.RHO_ROW_ETAS, study.RHO_ROW_GAMMAS)):
        counts = table.groupby(["eta", "gamma"])["seed"].apply(sorted)
        assert len(counts) == len(etas) * len(gammas)
        assert all(list(s) == list(range(10)) for s in counts)


def test_curves_agree_with_the_tables(map_table):
    """The committed curves give back each trial's final and best window and relapses."""
    from chasebook.study.experiments import relapse_count

    curves = study.load_curves_table("annealing_map")
    for _, row in map_table.iterrows():
        curve = curves[int(row["cell"])][int(row["seed"])]
        assert curve[-1] == pytest.approx(row["final_window_steps"], abs=1e-9)
        assert curve.min() == pytest.approx(row["best_window_steps"], abs=1e-9)
        assert relapse_count(curve, 3.0) == row["relapses_3x"]


def test_headline_is_the_rule_s_choice(cells):
    choice = study.choose_headline(cells, HEADLINE.eta, HEADLINE_GAMMA)
    assert (choice["eta"], choice["gamma"]) == (HEADLINE.eta, HEADLINE_GAMMA)


# ------------------------------------------------------- the claims of chapters 6 and 8
def test_constant_step_collapses_only_when_large(cells):
    """'With the constant step, no trial collapsed at' the small steps; it collapses at large."""
    const = cells[cells["gamma"] == 1.0].set_index("eta")
    assert (const.loc[[0.05, 0.1, 0.2], "collapses"] == 0).all()
    assert const.loc[0.5, "collapses"] >= 5


def test_annealing_is_more_stable_only_at_large_steps(effects):
    more = effects[effects["stability"] == "more stable"]
    assert len(more) >= 2
    assert (more["eta"] >= 0.3).all()
    # chapters 6 and 8, README: twenty trials per pair, Holm over the pairs, none less stable
    assert (effects["n"] == 20).all() and effects.attrs["family_size"] == len(effects) == 21
    assert not (effects["stability"] == "less stable").any()


def test_annealing_is_worse_only_where_the_constant_step_never_collapsed(cells, effects):
    worse = effects[effects["performance"] == "worse"]
    assert len(worse) >= 2
    const = cells[cells["gamma"] == 1.0].set_index("eta")["collapses"]
    assert (const.loc[sorted(set(worse["eta"]))] == 0).all()
    # chapter 6: the fastest schedule, at small steps
    assert (worse["eta"] <= 0.2).all() and (worse["gamma"] == 0.99).all()
    better = effects[effects["performance"] == "better"]
    assert len(better) and (better["eta"] >= 0.3).all()


def test_low_thresholds_count_window_noise(cells):
    """Chapter 6: relapses at 1.5x count mostly noise -- the headline cell, with no collapse
    and every evaluation episode captured, still has many of them."""
    head = study.cell_of(cells, eta=HEADLINE.eta, gamma=HEADLINE_GAMMA)
    assert head["collapses"] == 0 and head["capture_rate"] >= 0.99
    assert head["relapses_1_5x_per_trial"] >= 5
    assert head["relapses_3x_per_trial"] < head["relapses_1_5x_per_trial"] / 5


def test_paper_annealing_holds_back_the_printed_configuration(rho_table):
    """Chapter 6: at rho = 0.1, eta = 0.1 the paper's annealing is what holds learning back."""
    effects = study.annealing_effects(rho_table)
    paper = effects[(effects["eta"] == 0.1) & (effects["gamma"] == 0.996)].iloc[0]
    assert paper["performance"] == "worse" and paper["steps_diff_low"] > 50
    assert (effects["performance"] != "better").all()


@pytest.mark.slow
def test_verdicts_as_the_book_and_readme_state(pooled, rho_table, effects):
    """Chapter 8's verdicts (and the README's summary of them): the headline on the held-out
    seeds, the comparisons on twenty trials, cooperation and Fig. 7 against the baselines a
    capture and a random direction do not rule out."""
    from chasebook import load_agents
    from chasebook.study import cooperation
    from chasebook.study import fig7 as fig7_check
    from chasebook.study.experiments import baselines

    rand, heur = baselines(HEADLINE, 200, 2002)
    agents_b = [load_agents(p)[0][1] for p in study.committed_agent_paths("headline")]
    fig7 = study.fig7_counts(study.fig7_errors(agents_b))
    against = fig7_check.fig7_against_pursuit(fig7_check.fig7_table(agents_b))
    held = study.map_summary(study.load_table("annealing_map_heldout"))
    found = verdicts(pooled, study.map_summary(pooled), study.map_summary(rho_table),
                     effects, heuristic=heur.mean_steps, random_steps=rand.mean_steps,
                     fig7=fig7, headline_eta=HEADLINE.eta,
                     headline_gamma=HEADLINE_GAMMA, heldout_cells=held,
                     cooperation=cooperation.cooperation_tables().comparisons,
                     fig7_pursuit=against)
    assert [v["verdict"] for v in found] == ["partly", "not reproduced", "partly",
                                             "not reproduced"]
    assert found[0]["headline_ok"] and not found[0]["paper_ok"]
    assert found[3]["situations_above"] == ["B-2", "B-3"]
    assert found[3]["situations_beyond_pursuit"] == []
    # the landing page states the same verdicts
    intro = (Path(__file__).resolve().parents[1] / "book" / "intro.md").read_text()
    words = {"partly": "partly reproduced", "not reproduced": "not reproduced",
             "reproduced": "reproduced"}
    for claim, v in zip(("Learning to capture", "Cooperation from both sides",
                         "Annealing stabilises learning", "Fig. 7's directions"), found):
        assert f"**{claim}: {words[v['verdict']]}" in intro, claim


def test_sensitivity_table(map_table):
    """Chapter 8: the input scale is by far the choice that matters most (chapter 6: scaled
    inputs do not learn); every flip is measured on the headline cell's seeds."""
    reference = map_table[(map_table["eta"] == HEADLINE.eta)
                          & (map_table["gamma"] == HEADLINE_GAMMA)]
    flipped = {f: study.load_table(f"sensitivity_{f}") for f in study.SENSITIVITY}
    table = study.sensitivity_summary(reference, flipped).set_index("field")
    assert table.loc["state_scale", "matters"] and table.loc["state_scale", "diff_low"] > 50
    # one family of ten flips, Holm-adjusted: only the input scale survives; the printed
    # shrink factor only when read alone (chapter 8)
    assert len(table) == 10 and (table["family_size"] == 10).all()
    assert list(table.index[table["matters"]]) == ["state_scale"]
    assert set(table.index[table["matters_unadjusted"]]) == {"state_scale", "search_shrink"}
    assert table["diff"].abs().idxmax() == "state_scale"
    assert (table.drop(index="state_scale")["diff"].abs() < 10).all()
    # the two readings of the text (chapter 8): both still capture in every evaluation
    # episode of every trial, and no trial collapsed
    for field in ("update_action", "decision_order"):
        assert table.loc[field, "n"] == 10
        assert table.loc[field, "capture_rate"] == 1.0 and table.loc[field, "collapses"] == 0
