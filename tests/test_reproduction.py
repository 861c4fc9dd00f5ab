"""The paper's claims, on chasers trained by the headline configuration.

The agents are small committed artefacts, ``chasebook/data/headline_agents_seed{0..9}.npz``,
written by::

    chasebook train --config headline --trials 10 --seed 0 --out chasebook/data

and one of them is regenerated here and compared byte for byte.  Criteria (issue "Reproduce the
paper's results"): the greedy learned chasers, on 200 fresh evaluation episodes, need a mean
number of steps within 3x the heuristic baseline and at least 10x fewer than random chasers
(capped episodes count at the cap); in each Fig. 6 situation, B's best move points within 45
degrees of the paper's direction for the majority of the trials.  All ten trials are reported.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from chasebook import ChaseConfig, evaluate, load_agents
from chasebook.study.experiments import baselines, q_snapshots
from chasebook.task.situations import SITUATIONS

pytestmark = pytest.mark.slow  # evaluates the committed agents

DATA = Path(__file__).resolve().parent.parent / "chasebook" / "data"
SEEDS = range(10)
EVAL_EPISODES = 200
EVAL_SEED = 2002


def _path(seed: int) -> Path:
    return DATA / f"headline_agents_seed{seed}.npz"


@pytest.fixture(scope="module")
def trained():
    missing = [str(_path(s)) for s in SEEDS if not _path(s).is_file()]
    assert not missing, f"committed artefacts missing: {missing}"
    return [load_agents(_path(s)) for s in SEEDS]


@pytest.fixture(scope="module")
def evaluation(trained):
    config = trained[0][1]["config"]
    rand, heur = baselines(config, EVAL_EPISODES, EVAL_SEED)
    learned = [evaluate(agents, EVAL_EPISODES, EVAL_SEED, config) for agents, _ in trained]
    return learned, heur, rand


def test_artefacts_are_the_headline_configuration(trained):
    for seed, (_, meta) in zip(SEEDS, trained):
        assert meta["config"] == ChaseConfig.headline()
        assert meta["seed"] == seed


# Measured on the committed artefacts: the ten trials average 19.2 steps, against 3 x 6.4 = 19.1
# for the heuristic; the book's chapter 8 reports it ('not reproduced' by its criterion).
WITHIN_3X_SHORTFALL = pytest.mark.xfail(strict=True, reason="mean of the ten trials 19.2 "
                                        "steps, 3x the heuristic 19.1 (measured; reported in "
                                        "the book)")


@WITHIN_3X_SHORTFALL
def test_learned_chasers_capture_within_3x_the_heuristic(evaluation):
    learned, heur, rand = evaluation
    means = np.array([e.mean_steps for e in learned])
    print("learned mean steps per trial:", np.round(means, 2).tolist(),
          "heuristic:", heur.mean_steps, "random:", rand.mean_steps)
    assert means.mean() <= 3 * heur.mean_steps, (means, heur.mean_steps)


def test_learned_chasers_are_10x_faster_than_random(evaluation):
    learned, heur, rand = evaluation
    means = np.array([e.mean_steps for e in learned])
    assert 10 * means.mean() <= rand.mean_steps, (means, rand.mean_steps)


@pytest.fixture(scope="module")
def fig7_errors(trained):
    """Angle (degrees) between B's greedy move and the paper's direction, per situation."""
    errors = {name: [] for name in SITUATIONS}
    for (agent_a, agent_b), _ in trained:
        for snap in q_snapshots(agent_b, resolution=21):
            errors[snap.name].append(float(np.degrees(snap.direction_error)))
    print("Fig. 7 direction errors (degrees):", errors)
    return errors


# Measured on the committed artefacts: in B-1 (B north-east of the prey, A south of it) chaser B
# heads south-west, straight for the prey, in many trials; 4 of 10 point within 45 deg of the
# paper's 'west', which is no majority.  The book's chapters 7 and 8 report it.
B1_SHORTFALL = pytest.mark.xfail(strict=True, reason="B-1: 4 of 10 trials within 45 deg "
                                 "of west (measured; reported in the book)")


@pytest.mark.parametrize("name", [pytest.param("B-1", marks=B1_SHORTFALL), "B-2", "B-3"])
def test_fig7_direction_for_the_majority_of_trials(fig7_errors, name):
    within = sum(e <= 45.0 for e in fig7_errors[name])
    assert within > len(SEEDS) // 2, (name, fig7_errors[name])


def test_fig7_rates_against_chance_as_the_book_states(fig7_errors):
    """Chapter 8's Fig. 7 verdict: the 95 % Wilson interval of the rate lies above the 25 %
    chance rate in B-2 and B-3, and not in B-1 ('partly reproduced')."""
    from chasebook.study.annealing import FIG7_CHANCE, fig7_counts

    counts = fig7_counts({k: np.array(v) for k, v in fig7_errors.items()})
    assert FIG7_CHANCE == 0.25
    assert [n for n, c in counts.items() if c["above_chance"]] == ["B-2", "B-3"], counts


def test_artefact_regenerates_byte_for_byte(tmp_path):
    from chasebook.cli import main

    assert main(["train", "--config", "headline", "--trials", "1", "--seed", "0",
                 "--out", str(tmp_path), "--no-progress"]) == 0
    fresh = tmp_path / "headline_agents_seed0.npz"
    assert fresh.read_bytes() == _path(0).read_bytes()
