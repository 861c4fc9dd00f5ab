"""The numbers the README's summary quotes ('What it finds'), recomputed from the committed
tables and agents: a regenerated table that changes one of them fails here."""

from __future__ import annotations

from pathlib import Path

import pytest

from chasebook import ChaseConfig, load_agents
from chasebook.study import annealing as study
from chasebook.study.experiments import baselines

pytestmark = pytest.mark.slow  # recomputes the README's numbers from the committed tables

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()
HEADLINE = ChaseConfig.headline()


def _interval(row, mean="mean", low="ci_low", high="ci_high") -> str:
    return f"{row[mean]:.1f} [{row[low]:.1f}, {row[high]:.1f}]"


@pytest.fixture(scope="module")
def numbers():
    pooled, rho = study.pooled_map(), study.load_table("annealing_map_rho0.1")
    cells, rho_cells = study.map_summary(pooled), study.map_summary(rho)
    held = study.map_summary(study.load_table("annealing_map_heldout"))
    choice = study.map_summary(study.load_table("annealing_map"))
    effects = study.annealing_effects(pooled).set_index(["eta", "gamma"])
    return cells, rho_cells, held, choice, effects


def test_readme_quotes_the_cells_it_names(numbers):
    cells, rho_cells, held, choice, _ = numbers
    quoted = [study.cell_of(held, eta=HEADLINE.eta, gamma=1.0),
              study.cell_of(choice, eta=HEADLINE.eta, gamma=1.0),
              study.cell_of(rho_cells, eta=0.1, gamma=1.0),
              study.cell_of(cells, eta=0.5, gamma=0.996)]
    for row in quoted:
        assert _interval(row) in README, _interval(row)
    paper = study.cell_of(rho_cells, eta=0.1, gamma=0.996)
    assert paper["class"] == "bimodal" and f"{paper['failed']} of its 10 trials end above" in README
    const = study.cell_of(cells, eta=0.5, gamma=1.0)
    assert f"constant `eta = 0.5`,\n  {const['collapses']} of {const['n']} trials" in README
    assert quoted[3]["collapses"] == 0 and quoted[0]["capture_rate"] == 1.0


def test_readme_quotes_the_criterion(numbers):
    cells, _, held, choice, _ = numbers
    rand, heur = baselines(HEADLINE, 200, 2002)
    assert f"against {heur.mean_steps:.1f}" in README and f"({3 * heur.mean_steps:.1f} steps)" in README
    assert study.cell_of(held, eta=HEADLINE.eta, gamma=1.0)["ci_high"] <= 3 * heur.mean_steps
    assert study.cell_of(choice, eta=HEADLINE.eta, gamma=1.0)["ci_high"] > 3 * heur.mean_steps


def test_readme_quotes_the_annealing_pairs(numbers):
    *_, effects = numbers
    worse = effects[effects["performance"] == "worse"]
    assert sorted(worse.index) == [(0.05, 0.99), (0.2, 0.99)]
    for key in worse.index:
        r = effects.loc[key]
        text = f"{r['steps_diff']:+.1f} [{r['steps_diff_low']:+.1f}, {r['steps_diff_high']:+.1f}]"
        assert text in README, text
    more = sorted(effects[effects["stability"] == "more stable"].index)
    assert more == [(0.5, 0.99), (0.5, 0.996), (0.8, 0.99), (0.8, 0.996)]
    assert not (effects["stability"] == "less stable").any()
    assert f"Over the {len(effects)} pairs" in README and "more stable in 4" in README


def test_readme_quotes_the_fig7_counts():
    agents_b = [load_agents(p)[0][1] for p in study.committed_agent_paths("headline")]
    counts = study.fig7_counts(study.fig7_errors(agents_b))
    within = ", ".join(str(c["within"]) for c in list(counts.values())[:2])
    assert f"in {within} and {counts['B-3']['within']} of 10 trials" in README
    from chasebook.study import fig7
    against = fig7.fig7_against_pursuit(fig7.fig7_table(agents_b)).set_index("situation")
    for name in ("B-1", "B-3"):
        r = against.loc[name]
        assert f"{r['mean_difference_deg']:.1f}° [{r['low']:.1f}, {r['high']:+.1f}]".replace(
            "-", "−") in README, name
        assert r["verdict"] == "no clearer than pursuit"


def test_readme_quotes_the_cooperation_measure():
    from chasebook.study import cooperation

    tables = cooperation.cooperation_tables()
    s = tables.summary.set_index(["kind", "measure"])
    for kind in ("learned", "independent pursuers"):
        r = s.loc[(kind, "time_to_surround")]
        assert f"{r['mean']:.1f} [{r['low']:.1f}, {r['high']:.1f}]" in README, kind
    assert f"capture in {s.loc[('independent pursuers', 'mean_steps'), 'mean']:.1f}" in README
    c = tables.comparisons.set_index(["measure", "comparison"]).loc[
        ("time_to_surround", "learned - independent pursuers")]
    assert f"Holm p {c['p_holm']:.1g}" in README and c["verdict"].startswith("less")
