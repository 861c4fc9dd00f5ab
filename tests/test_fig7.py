"""chasebook.study.fig7: Fig. 7 against pursuit, and the dense maximum beside the mesh search's."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from chasebook import ChaseConfig, NGnet, QAgent
from chasebook.study import annealing as study
from chasebook.study import fig7
from chasebook.study.stats import clopper_pearson_interval, holm
from chasebook.task.situations import PAPER_DIRECTIONS, SITUATIONS, situation_observation

OFF = math.degrees(math.atan2(0.6, 0.7))       # 40.601...: B-1 and B-3, pursuit vs the paper


# --------------------------------------------------------------------------------- baselines
def test_pursuit_directions_are_the_geometry_of_fig6():
    pursuit = fig7.pursuit_directions()
    assert set(pursuit) == set(SITUATIONS)
    assert pursuit["B-2"] == PAPER_DIRECTIONS["B-2"] == -math.pi / 2        # exactly south
    assert pursuit["B-1"] == pytest.approx(-math.pi + math.atan2(0.6, 0.7), abs=1e-12)
    assert pursuit["B-3"] == pytest.approx(-math.atan2(0.6, 0.7), abs=1e-12)
    table = fig7.baseline_directions().set_index("situation")
    assert table.loc["B-1", "pursuit_error_deg"] == pytest.approx(40.6013, abs=1e-4)
    assert table.loc["B-3", "pursuit_error_deg"] == pytest.approx(OFF, abs=1e-9)
    assert table.loc["B-2", "pursuit_error_deg"] == 0.0
    # the referee's point: pursuit passes every +-45 degree test
    assert table["pursuit_within"].all()


def test_heuristic_directions_aim_beyond_the_prey_on_the_far_side_from_a():
    heur = fig7.heuristic_directions()
    # B heads for (0, 0.3) relative to the prey: from (0.7, 0.6) that is (-0.7, -0.3)
    assert heur["B-1"] == pytest.approx(math.atan2(-0.3, -0.7), abs=1e-12)
    assert heur["B-2"] == pytest.approx(-math.pi / 2, abs=1e-12)
    assert heur["B-3"] == pytest.approx(math.atan2(-0.3, 0.7), abs=1e-12)
    table = fig7.baseline_directions().set_index("situation")
    assert table.loc["B-1", "heuristic_error_deg"] == pytest.approx(23.1986, abs=1e-4)
    shorter = ChaseConfig(max_move=0.5, search_radius=0.45)
    assert fig7.heuristic_directions(shorter) == pytest.approx(heur)


# ------------------------------------------------------------------------------- dense grid
@pytest.mark.parametrize("points", [2, 11, 101])
def test_dense_disc_covers_the_disc_with_the_stated_spacing(points):
    pts = fig7.dense_disc(points)
    h = 1.0 / (points - 1)
    radii = np.hypot(pts[:, 0], pts[:, 1])
    assert np.all(radii <= 1.0 + 1e-12) and np.any(radii == 0.0)
    assert np.sum(np.isclose(radii, 1.0)) == math.ceil(2 * math.pi * (points - 1))
    for i in range(1, points):        # neighbours along each ring at most h apart
        n = math.ceil(2 * math.pi * i)
        assert 2 * (i * h) * math.sin(math.pi / n) <= h + 1e-12
    assert len(pts) == 1 + sum(math.ceil(2 * math.pi * i) for i in range(1, points))


def _agent(centres, alphas, weights, config=None) -> QAgent:
    config = ChaseConfig() if config is None else config
    return QAgent(config, NGnet(np.asarray(centres, float), np.asarray(alphas, float),
                                np.asarray(weights, float)[:, None]))


def _state(situation, config=None):
    config = ChaseConfig() if config is None else config
    return situation_observation(SITUATIONS[situation]) * config.input_scale


def test_dense_greedy_finds_a_known_maximum_on_the_rim():
    # two units of equal width at +-a*: Q = sigmoid(2 alpha a.a*), largest at the rim along a*
    angle = math.radians(100.0)
    a_star = 0.5 * np.array([math.cos(angle), math.sin(angle)])
    state = _state("B-1")
    agent = _agent([np.r_[state, a_star], np.r_[state, -a_star]], [4.0, 4.0], [1.0, 0.0])
    found = fig7.dense_greedy(agent, "B-1")
    assert found.direction == pytest.approx(angle, abs=1e-4)
    assert np.hypot(*found.action) == pytest.approx(1.0, abs=1e-12)
    expected = 1.0 / (1.0 + math.exp(-2 * 4.0 * 0.5))
    assert found.value == pytest.approx(expected, abs=1e-8)
    assert found.value >= found.mesh_value
    assert found.spacing == 0.01 and found.candidates > len(fig7.dense_disc())


def test_dense_greedy_finds_a_known_maximum_inside_the_disc():
    # a narrow unit of weight 1 inside a wide one of weight 0, same centre: the peak is a*
    a_star = np.array([0.3, -0.45])
    state = _state("B-3")
    agent = _agent([np.r_[state, a_star], np.r_[state, a_star]], [25.0, 1.0], [1.0, 0.0])
    found = fig7.dense_greedy(agent, "B-3", points=51)
    assert np.allclose(found.action, a_star, atol=2e-4)
    assert found.direction == pytest.approx(math.atan2(-0.45, 0.3), abs=1e-3)
    assert found.value == pytest.approx(1.0 / (1.0 + 25.0 ** -3), abs=1e-7)
    assert found.value >= found.mesh_value


# ------------------------------------------------------------------- the committed agents
@pytest.fixture(scope="module")
def agents_b():
    return fig7.committed_agents_b("headline")


@pytest.fixture(scope="module")
def table(agents_b):
    return fig7.fig7_table(agents_b)


@pytest.mark.slow
def test_fig7_table_has_one_row_per_situation_and_trial(table, agents_b):
    assert len(table) == len(SITUATIONS) * len(agents_b) == 30
    assert list(table.groupby("situation").size()) == [10, 10, 10]
    assert sorted(set(table["trial"])) == list(range(10))
    assert (table["mesh_missed"] == (table["q_gap"] > fig7.MISS_TOLERANCE)).all()
    for use in ("mesh", "dense"):
        for col in ("paper", "pursuit"):
            values = table[f"{use}_error_{col}_deg"]
            assert ((values >= 0) & (values <= 180)).all()
    # in B-2 pursuit is the paper's direction: both errors are the same numbers
    b2 = table[table["situation"] == "B-2"]
    assert (b2["dense_error_paper_deg"] == b2["dense_error_pursuit_deg"]).all()


@pytest.mark.slow
def test_dense_maximum_is_at_least_the_mesh_on_the_committed_agents(table):
    assert (table["dense_q"] >= table["mesh_q"]).all()
    assert (table["q_gap"] >= 0).all()


@pytest.mark.slow
def test_mesh_columns_are_the_errors_of_study_fig7_errors(table, agents_b):
    errors = study.fig7_errors(agents_b)
    for name, e in errors.items():
        mine = table[table["situation"] == name].sort_values("trial")["mesh_error_paper_deg"]
        assert np.allclose(mine.to_numpy(), e, atol=1e-9)


@pytest.mark.slow
def test_fig7_against_pursuit_excludes_b2_and_holm_over_two(table):
    for use in ("dense", "mesh"):
        out = fig7.fig7_against_pursuit(table, use).set_index("situation")
        b2 = out.loc["B-2"]
        assert not b2["in_family"] and b2["excluded_because"]
        assert math.isnan(b2["p"]) and math.isnan(b2["p_holm"]) and pd.isna(b2["family_size"])
        assert b2["mean_difference_deg"] == 0.0
        assert b2["verdict"] == fig7.VERDICTS[2] == \
            "indistinguishable from pursuit by construction"
        fam = out.loc[["B-1", "B-3"]]
        assert fam["in_family"].all() and (fam["family_size"] == 2).all()
        assert np.allclose(fam["p_holm"], holm(fam["p"].to_numpy()))
        assert (fam["low"] <= fam["mean_difference_deg"]).all()
        assert (fam["mean_difference_deg"] <= fam["high"]).all()
        assert (fam[["low", "high"]].abs() <= OFF + 1e-6).all().all()
        assert set(out["verdict"]) <= set(fig7.VERDICTS)
        assert (out["trials"] == 10).all()
        # the +-45 degree counts are the ones of study.fig7_counts
        if use == "mesh":
            counts = study.fig7_counts({n: table[table["situation"] == n]["mesh_error_paper_deg"]
                                        .to_numpy() for n in SITUATIONS})
            for name in SITUATIONS:
                assert out.loc[name, "within_paper"] == counts[name]["within"]
    again = fig7.fig7_against_pursuit(table, "dense")
    pd.testing.assert_frame_equal(again, fig7.fig7_against_pursuit(table, "dense"))


def _hand_table(paper_errors: dict, pursuit_errors: dict) -> pd.DataFrame:
    rows = []
    for name in paper_errors:
        for trial, (ep, eu) in enumerate(zip(paper_errors[name], pursuit_errors[name])):
            rows.append({"situation": name, "trial": trial, "mesh_missed": False,
                         **{f"{use}_error_paper_deg": ep for use in ("mesh", "dense")},
                         **{f"{use}_error_pursuit_deg": eu for use in ("mesh", "dense")}})
    return pd.DataFrame(rows)


def test_fig7_against_pursuit_verdicts_on_hand_made_trials():
    n = 10
    flank = [0.0 + k for k in range(n)]                  # near the paper, far from pursuit
    table = _hand_table({"B-1": flank, "B-2": [5.0] * n, "B-3": [OFF] * n},
                        {"B-1": [OFF - k for k in range(n)], "B-2": [5.0] * n,
                         "B-3": [0.0] * n})              # B-3: exactly pursuit
    out = fig7.fig7_against_pursuit(table).set_index("situation")
    assert out.loc["B-1", "p"] == pytest.approx(2 / 2 ** n)
    assert out.loc["B-1", "p_holm"] == pytest.approx(2 * 2 / 2 ** n)
    assert out.loc["B-1", "verdict"] == "towards the paper's side, beyond pursuit"
    assert out.loc["B-3", "mean_difference_deg"] == pytest.approx(-OFF)
    assert out.loc["B-3", "verdict"] == "no clearer than pursuit"
    assert out.loc["B-2", "verdict"] == "indistinguishable from pursuit by construction"
    assert out.loc["B-1", "within_paper"] == n and out.loc["B-3", "within_paper"] == n


@pytest.mark.slow
def test_fig7_mesh_misses_counts_and_exact_interval(table):
    out = fig7.fig7_mesh_misses(table).set_index("situation")
    for name in SITUATIONS:
        part = table[table["situation"] == name]
        k = int(part["mesh_missed"].sum())
        assert out.loc[name, "misses"] == k and out.loc[name, "trials"] == 10
        assert (out.loc[name, "miss_low"], out.loc[name, "miss_high"]) == \
            clopper_pearson_interval(k, 10)
        assert out.loc[name, "within_mesh"] == int((part["mesh_error_paper_deg"] <= 45).sum())
        assert out.loc[name, "within_dense"] == int((part["dense_error_paper_deg"] <= 45).sum())


# ------------------------------------------------------------------------------- bad input
@pytest.mark.slow
def test_bad_input_raises_clear_errors(agents_b, table):
    agent = agents_b[0]
    with pytest.raises(ValueError, match="situation must be one of"):
        fig7.dense_greedy(agent, "B-4")
    for bad in (1, 0):
        with pytest.raises(ValueError, match="points"):
            fig7.dense_greedy(agent, "B-1", points=bad)
    for bad in (2.5, True, "101"):                           # not integers: a wrong type
        with pytest.raises(TypeError, match="points"):
            fig7.dense_greedy(agent, "B-1", points=bad)
    with pytest.raises(ValueError, match="points"):
        fig7.dense_disc(1)
    with pytest.raises(ValueError, match="agents_b must hold at least one"):
        fig7.fig7_table([])
    with pytest.raises(TypeError, match="QAgent"):
        fig7.fig7_table([agent, "not an agent"])
    with pytest.raises(ValueError, match="tolerance"):
        fig7.fig7_table([agent], tolerance=-1.0)
    with pytest.raises(ValueError, match="use must be"):
        fig7.fig7_against_pursuit(table, use="heatmap")
    with pytest.raises(ValueError, match="lacks the column"):
        fig7.fig7_against_pursuit(table.drop(columns=["dense_error_paper_deg"]))
    with pytest.raises(ValueError, match="unknown situation"):
        fig7.fig7_mesh_misses(table.assign(situation="B-9"))
    with pytest.raises(ValueError, match="at least 2"):
        fig7.fig7_against_pursuit(table[table["trial"] == 0])
