"""chasebook.study.drl: the deep-RL grid, its shaping, a tiny smoke run, and the committed tables.

The SB3 parts skip without the extra ``chasebook[drl]``; the checks of the committed tables
need neither SB3 nor PyTorch.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from chasebook.base.config import ChaseConfig
from chasebook.envs import shaping
from chasebook.study import drl
from chasebook.study.annealing import DATA_DIR

RUNS = DATA_DIR / "drl_runs.csv"
SUMMARY = DATA_DIR / "drl_summary.csv"


def _pursuit(obs):
    """Straight at the prey (a learner that captures often beside the heuristic)."""
    d = np.asarray(obs[:2], dtype=np.float64)
    n = float(np.hypot(*d))
    return d * (min(1.0, n) / n) if n > 0 else np.zeros(2)


def test_the_grid_is_well_formed():
    runs = drl.grid_runs()
    keys = [(r.algorithm, r.partner, r.variant, r.seed, r.budget) for r in runs]
    assert len(set(keys)) == len(keys)
    assert {r.algorithm for r in runs} == set(drl.ALGORITHMS)
    for cell in drl.GRID:
        assert len(cell.seeds) >= 2            # an interval over seeds in every cell
    with pytest.raises(ValueError, match="partner"):
        drl.grid_runs([drl.Cell("ppo", "shared", "base", (0,), 10)])
    with pytest.raises(ValueError, match="variant"):
        drl.grid_runs([drl.Cell("sac", "heuristic", "explore", (0,), 10)])


def test_shaping_reward_per_step_is_exact():
    obs = np.array([[3.0, 4.0, 0.0, 0.0], [0.5, 0.0, 1.0, 1.0]])
    after = np.array([[0.6, 0.8, 0.0, 0.0], [0.3, 0.4, 1.0, 1.0]])
    f = shaping.shaping_reward(obs, after, [False, True], beta=0.9, world_size=7.0)
    assert f[0] == pytest.approx(0.9 * (-1.0 / 7.0) + 5.0 / 7.0, abs=1e-15)
    assert f[1] == pytest.approx(0.5 / 7.0, abs=1e-15)      # Phi = 0 at a capture


def test_shaping_telescopes_over_episodes():
    pytest.importorskip("gymnasium")
    from chasebook.envs.gym_env import make_single_agent_env

    config = ChaseConfig.headline(max_steps=15)
    env = shaping.shaped_env(make_single_agent_env(config, partner="heuristic"))
    endings = set()
    obs, _ = env.reset(seed=3)
    for episode in range(20):
        first, discount, difference = obs, 1.0, 0.0
        while True:                             # odd episodes stand still: the cap
            action = _pursuit(obs) if episode % 2 == 0 else np.zeros(2)
            obs, reward, terminated, truncated, info = env.step(action)
            difference += discount * (reward - info["unshaped_reward"])
            discount *= config.beta
            if terminated or truncated:
                break
        last = 0.0 if terminated else shaping.potential(obs)
        expected = discount * last - shaping.potential(first)
        assert difference == pytest.approx(expected, abs=1e-12)
        endings.add(bool(terminated))
        obs, _ = env.reset()
    assert endings == {True, False}            # both a capture and a cap were checked


def test_vec_shaping_matches_the_gymnasium_wrapper():
    pytest.importorskip("stable_baselines3")
    from chasebook.envs.gym_env import make_single_agent_env
    from chasebook.envs.sb3_support import single_agent_vec_env

    config = ChaseConfig.headline(max_steps=15)
    vec = shaping.vec_shaping(single_agent_vec_env(1, config, seed=5), config.beta)
    env = shaping.shaped_env(make_single_agent_env(config, partner="heuristic", dtype="float32"))
    v_obs = vec.reset()
    g_obs, _ = env.reset(seed=5)
    ends = 0
    for _ in range(120):
        action = _pursuit(g_obs).astype(np.float32)
        v_obs, v_reward, done, _ = vec.step(action[None])
        g_obs, g_reward, terminated, truncated, _ = env.step(action)
        assert v_reward[0] == pytest.approx(g_reward, abs=1e-5)
        if terminated or truncated:
            ends += 1
            g_obs, _ = env.reset()
        assert bool(done[0]) == (terminated or truncated)
        np.testing.assert_allclose(v_obs[0], g_obs, atol=1e-6)
    assert ends >= 3


def test_ngnet_smoke_run_gives_a_row():
    row = drl.run_one(algorithm="ngnet", partner="heuristic", variant="shaped", budget=2,
                      eval_episodes=10)
    _check_row(row)
    assert row["budget_unit"] == "episodes" and row["train_episodes"] == 2


def test_ppo_smoke_run_gives_a_row():
    pytest.importorskip("stable_baselines3")
    row = drl.run_one(algorithm="ppo", partner="heuristic", variant="shaped", budget=300,
                      eval_episodes=10)
    _check_row(row)
    assert row["budget_unit"] == "env_steps"
    assert row["train_env_steps"] == drl.PPO_COPIES * drl.PPO_STEPS   # one rollout


def test_resumable_grid_and_summary(tmp_path):
    grid = [drl.Cell("ngnet", "heuristic", "base", (0, 1), 1)]
    path = tmp_path / "runs.csv"
    rows = drl.run_grid(path, grid, log=lambda *_: None)
    assert len(rows) == 2
    before = path.read_text()
    assert drl.run_grid(path, grid, log=lambda *_: None) == drl.read_rows(path)
    assert path.read_text() == before          # nothing re-run
    (cell,) = drl.summary(path)
    assert cell["seeds"] == 2 and cell["eval_episodes"] == 2 * drl.EVAL_EPISODES


def _check_row(row):
    assert tuple(row) == drl.COLUMNS
    counts = [row[c] for c in drl.COLUMNS if c.startswith("train_steps_r")]
    assert sum(counts) == row["train_env_steps"]
    assert row["eval_capture_rate"] == row["eval_captures"] / row["eval_episodes"]
    assert 0 <= row["eval_mean_steps"] <= 200


# --------------------------------------------------------------------- the committed tables
needs_table = pytest.mark.skipif(not RUNS.is_file(), reason="no committed drl_runs.csv")


@needs_table
def test_committed_runs_hold_the_documented_grid():
    rows = drl.read_rows(RUNS)
    with RUNS.open() as f:
        assert tuple(next(csv.reader(f))) == drl.COLUMNS
    keys = sorted(tuple(r[k] for k in drl.KEY) for r in rows)
    expected = sorted((s.algorithm, s.partner, s.variant, s.seed, s.budget)
                      for s in drl.grid_runs(drl.GRID))
    assert keys == expected
    for row in rows:
        _check_row(row)
        assert (row["eval_episodes"], row["eval_seed"]) == (drl.EVAL_EPISODES, drl.EVAL_SEED)


@needs_table
def test_committed_summary_recomputes():
    recomputed = drl.summary(RUNS)
    with SUMMARY.open() as f:
        committed = list(csv.DictReader(f))
    assert len(committed) == len(recomputed)
    for old, new in zip(committed, recomputed):
        for name, value in new.items():
            if isinstance(value, str):
                assert old[name] == value
            elif isinstance(value, float) and math.isnan(value):
                assert math.isnan(float(old[name]))
            else:
                assert float(old[name]) == pytest.approx(value, rel=1e-5, abs=1e-9), name


def test_run_grid_returns_and_writes_rows_in_grid_order(tmp_path, monkeypatch):
    """Runs finish in any order (workers, resumption); the table and the rows returned are in
    grid order, so a summary of either lists the cells alike."""
    grid = (drl.Cell("ngnet", "heuristic", "base", (0, 1), 5),
            drl.Cell("ngnet", "heuristic", "shaped", (0,), 5))
    template = dict.fromkeys(drl.COLUMNS, 0)

    def fake(spec):
        return {**template, **{k: getattr(spec, k) for k in drl.KEY}, "budget_unit": "episodes"}

    monkeypatch.setattr(drl, "run_one", fake)
    path = tmp_path / "runs.csv"
    drl.run_grid(path, grid[1:], log=lambda m: None)
    assert len(drl.read_rows(path)) == 1
    rows = drl.run_grid(path, grid, log=lambda m: None)   # resumes: the shaped run came first
    order = [(r["variant"], r["seed"]) for r in rows]
    assert order == [("base", 0), ("base", 1), ("shaped", 0)]
    assert [(r["variant"], r["seed"]) for r in drl.read_rows(path)] == order
