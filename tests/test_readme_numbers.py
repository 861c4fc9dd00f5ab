"""The numbers the README's summary quotes ('What it finds'), recomputed from the committed
tables and agents: a regenerated table that changes one of them fails here."""

from __future__ import annotations

from pathlib import Path

import pytest

from chasebook import ChaseConfig, load_agents, study
from chasebook.experiments import baselines

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()
HEADLINE = ChaseConfig.headline()


def _interval(row, mean="mean", low="ci_low", high="ci_high") -> str:
    return f"{row[mean]:.1f} [{row[low]:.1f}, {row[high]:.1f}]"


@pytest.fixture(scope="module")
def numbers():
    table, rho = study.load_table("annealing_map"), study.load_table("annealing_map_rho0.1")
    cells, rho_cells = study.map_summary(table), study.map_summary(rho)
    effects = study.annealing_effects(table).set_index(["eta", "gamma"])
    return table, cells, rho_cells, effects


def test_readme_quotes_the_cells_it_names(numbers):
    _, cells, rho_cells, _ = numbers
    quoted = [study.cell_of(cells, eta=HEADLINE.eta, gamma=1.0),
              study.cell_of(rho_cells, eta=0.1, gamma=0.996),
              study.cell_of(rho_cells, eta=0.1, gamma=1.0),
              study.cell_of(cells, eta=0.5, gamma=1.0),
              study.cell_of(cells, eta=0.5, gamma=0.996)]
    for row in quoted:
        assert _interval(row) in README, _interval(row)
    assert f"constant `eta = 0.5`, {quoted[3]['collapses']} of 10 trials" in README
    assert quoted[4]["collapses"] == 0


def test_readme_quotes_the_criterion_and_the_cells_that_meet_it(numbers):
    _, cells, _, _ = numbers
    rand, heur = baselines(HEADLINE, 200, 2002)
    assert f"against {heur.mean_steps:.1f}" in README and f"({3 * heur.mean_steps:.1f} steps)" in README
    meet = cells[(cells["ci_high"] <= 3 * heur.mean_steps)
                 & (10 * cells["ci_high"] <= rand.mean_steps)]
    assert sorted(zip(meet["eta"], meet["gamma"])) == [(0.2, 0.999), (0.3, 0.999)]
    head = study.cell_of(cells, eta=HEADLINE.eta, gamma=1.0)
    assert head["ci_high"] > 3 * heur.mean_steps and head["capture_rate"] == 1.0


def test_readme_quotes_the_pairs_where_annealing_is_worse(numbers):
    _, _, _, effects = numbers
    worse = effects[effects["performance"] == "worse"]
    assert sorted(worse.index) == [(0.05, 0.99), (0.2, 0.99)]
    for key in worse.index:
        text = _interval(effects.loc[key], "steps_diff", "steps_diff_low", "steps_diff_high")
        assert text in README, text


def test_readme_quotes_the_fig7_counts():
    agents_b = [load_agents(p)[0][1] for p in study.committed_agent_paths("headline")]
    counts = study.fig7_counts(study.fig7_errors(agents_b))
    within = ", ".join(str(c["within"]) for c in list(counts.values())[:2])
    assert f"in {within} and {counts['B-3']['within']} of 10 trials" in README
    assert [n for n, c in counts.items() if c["above_chance"]] == ["B-2", "B-3"]
