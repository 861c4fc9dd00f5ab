"""What deep RL makes of the chase, measured: PPO, SAC and shared-parameter PPO beside the
2002 NGnet learner, on a documented grid of runs (optional extra ``chasebook[drl]``).

The grid (:data:`GRID`, one :class:`Cell` per algorithm x partner x variant, each with its
seeds and budget) is run by one command, which writes one row per run to a tidy CSV
(:data:`COLUMNS`; resumable: a run already in the file is skipped) and the per-cell summary
beside it::

    nice -n 19 python -m chasebook.study.drl run --workers 2     # chasebook/data/drl_*.csv
    python -m chasebook.study.drl run --quick --out /tmp/drl     # a tiny smoke grid, a minute
    python -m chasebook.study.drl summary chasebook/data/drl_runs.csv

**The learners** (:data:`ALGORITHMS`).  ``ppo`` and ``sac`` learn chaser A in the single-agent
view (:func:`chasebook.envs.sb3_support.single_agent_vec_env`) beside a fixed partner B
(:data:`PARTNERS`): the hand-written ``heuristic``, or ``ngnet``, the chaser B of the committed
headline pair of seed ``seed % 10`` (``chasebook/data/headline_agents_seed*.npz``), frozen and
greedy.  ``shared_ppo`` plays both chasers by one policy
(:func:`chasebook.envs.sb3_support.shared_policy_vec_env`; partner ``shared``); its budget counts
agent-steps (two per step of the chase).  ``ngnet`` is the 2002 learner itself (a
:class:`chasebook.QAgent` of the headline configuration, greedy search, eq. 1) learning A in
the same single-agent view beside the same partners, for 1000 episodes: the comparison the
other way round.  SB3's defaults throughout, except the discount, set to the task's
``config.beta`` = 0.9 (the objective the NGnet learner maximises, and the discount the shaping
needs), and PPO's rollout split over 8 copies (8 x 256 = SB3's 2048 steps per update).

**The variants** (:data:`VARIANTS`), one change at a time:

* ``base``: as above;
* ``shaped``: potential-based reward shaping (Ng, Harada & Russell 1999), ``F = beta Phi(s') -
  Phi(s)`` added to each reward, with ``Phi(s) = -|prey - self| / L`` (the learner's minimal-
  image distance to the prey over the side of the torus) and ``Phi = 0`` at a capture (the
  absorbing state; a step cut by the cap keeps ``Phi(s')``, as it bootstraps).  With the
  learner's own discount ``beta`` such an ``F`` leaves the optimal policies unchanged
  (:mod:`chasebook.envs.shaping`); the NGnet learner gets the
  same ``F``;
* ``explore``: the exploratory setting a deep-RL user tries first, PPO's entropy bonus
  ``ent_coef = 0.01`` (SB3's default is 0; SAC's default automatic entropy is already its
  exploratory setting, so SAC has no such variant);
* ``pessimistic``, ``wide_units``, ``coarse_search`` (NGnet only, :data:`NGNET_ABLATIONS`):
  what in the 2002 design makes it learn, removed one at a time: the optimistic zero initial
  weights (at -2 instead, the value of never capturing), the local Gaussian units (ten times
  wider), the exhaustive greedy search (five candidate moves).

**The measures** (:func:`run_one`).  The trained policy is evaluated as the package evaluates
(:mod:`chasebook.learning.evaluation`): greedy / deterministic, on 200 episodes of evaluation seed
2002 (:data:`EVAL_EPISODES`, :data:`EVAL_SEED`), captures and the mean steps with a capped episode
counted at the cap (200).  Beside them the training-time statistics of the sparse-reward
diagnosis: episodes, captures seen during training, and how many training steps paid each
reward of §3.2 (-0.2, -0.1, 0, +1; unshaped).  Everything is seeded: SB3's ``seed=seed``
(which also seeds copy ``i`` of the environment with ``seed + i``), the NGnet learner's
network from ``SeedSequence([seed, 21])`` and its environment with ``seed``; PyTorch runs on
one thread.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206. Ng, A. Y., Harada, D. & Russell, S.
(1999). Policy invariance under reward transformations: theory and application to reward shaping.
*ICML* 16, 278-287.
"""

from __future__ import annotations

import argparse
import csv
import functools
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from chasebook.base.checks import check_int, check_seed
from chasebook.base.config import ChaseConfig
from chasebook.envs.shaping import shaped_env, vec_shaping

__all__ = ["ALGORITHMS", "PARTNERS", "VARIANTS", "Cell", "GRID", "QUICK_GRID", "EVAL_EPISODES",
           "EVAL_SEED", "COLUMNS", "KEY", "RunSpec", "grid_runs", "ngnet_partner",
           "evaluate_learner", "run_one", "run_grid", "read_rows", "SEED_METHOD",
           "SAC_GRADIENT_STEPS", "sac_train_freq", "summary", "references", "main"]

CONFIG = ChaseConfig.headline()
"""the task and the NGnet learner's configuration: the book's headline configuration (the task
is the paper's; beta = 0.9 is every learner's discount)"""

ALGORITHMS = ("ppo", "sac", "shared_ppo", "ngnet")
"""the learners: SB3's PPO and SAC for chaser A, PPO with one policy for both chasers, and the
2002 NGnet Q-learner for chaser A"""

PARTNERS = ("heuristic", "ngnet", "shared")
"""chaser B: the heuristic, the committed headline pair's trained B (frozen, greedy), or the
learner itself (``shared_ppo`` only)"""

VARIANTS = ("base", "shaped", "explore", "pessimistic", "wide_units", "coarse_search")
"""one change at a time: none, potential-based shaping, PPO's entropy bonus, and three
ablations of the 2002 design (NGnet only, :data:`NGNET_ABLATIONS`)"""

NGNET_ABLATIONS: dict[str, dict[str, Any]] = {
    "pessimistic": {"init_weight": CONFIG.reward_neither / (1.0 - CONFIG.beta)},
    "wide_units": {"init_sigma": 5.0},
    "coarse_search": {"mesh_points": 3, "search_levels": 1},
}
"""the NGnet learner's ablations, as changes of its configuration: every initial weight at
-0.2 / (1 - 0.9) = -2, the value of never capturing (the default 0 is optimistic); units ten
times wider than the default 0.5, each covering the whole scaled input box (no longer local);
one search circle with a 3-point mesh, i.e. five candidate moves (stay, or 0.95 along an
axis) instead of four levels of 49"""

EVAL_EPISODES = 200
EVAL_SEED = 2002
"""the package's evaluation episodes (:func:`chasebook.learning.evaluation.episode_generators`)"""

PPO_COPIES = 8
PPO_STEPS = 256
"""PPO's rollout: 8 copies x 256 steps (shared PPO: 4 chases = 8 rows x 256)"""

EXPLORE_ENT_COEF = 0.01
"""PPO's entropy coefficient in the ``explore`` variant (SB3's default: 0)"""

SAC_GRADIENT_STEPS = 25_000
"""SAC's gradient steps per run at most: SB3's default is one per environment step
(``train_freq=1``), which makes SAC about ten times slower per step than PPO here; beyond
25 k steps SAC updates every ``ceil(budget / 25_000)``-th step (``train_freq``), so the 100 k
run costs about what the 20 k run does, on five times the experience"""

NGNET_STREAM = 21
"""the NGnet learner's network is drawn from ``SeedSequence([seed, NGNET_STREAM])``"""

NGNET_EPISODES = 1000
"""the NGnet learner's budget: the 1000 episodes it is trained for in the book"""


@dataclass(frozen=True)
class Cell:
    """One cell of the grid: a learner, its partner, one variant, the seeds and the budget
    (environment steps; agent-steps for ``shared_ppo``; episodes for ``ngnet``)."""

    algorithm: str
    partner: str
    variant: str
    seeds: tuple[int, ...]
    budget: int


@dataclass(frozen=True)
class RunSpec:
    """One run of the grid."""

    algorithm: str
    partner: str
    variant: str
    seed: int
    budget: int


def _cells(algorithm, partners, variants, seeds, budget) -> tuple[Cell, ...]:
    return tuple(Cell(algorithm, p, v, tuple(seeds), budget) for p in partners for v in variants)


GRID: tuple[Cell, ...] = (
    _cells("sac", ("heuristic",), ("base",), (0, 1), 20_000)
    + _cells("ngnet", ("heuristic",), ("base",), range(10), NGNET_EPISODES)
    + _cells("ngnet", ("heuristic",), ("shaped", *NGNET_ABLATIONS), (0, 1, 2), NGNET_EPISODES)
    + _cells("ppo", ("heuristic",), ("base", "shaped", "explore"), (0, 1, 2), 100_000)
    + _cells("shared_ppo", ("shared",), ("base", "shaped"), (0, 1, 2), 100_000)
    + _cells("ngnet", ("ngnet",), ("base",), range(10), NGNET_EPISODES)
    + _cells("ppo", ("ngnet",), ("base",), (0, 1, 2, 3), 100_000)
    + _cells("sac", ("heuristic", "ngnet"), ("base",), (0, 1), 100_000))
"""the committed grid (``chasebook/data/drl_runs.csv``), in the order it runs: SAC 20 k steps x 2
seeds beside the heuristic (20 k is the NGnet learner's experience, and off-policy SAC is the
sample-efficient one); the NGnet learner's 1000 episodes beside the heuristic, 10 seeds
unchanged (as many as the headline pairs that learned together) and 3 in every other variant;
PPO 100 k steps (5x the NGnet learner's 20 k or so) beside the heuristic, 3 seeds in each
variant; shared PPO 100 k agent-steps x 3 seeds, unshaped and shaped; the NGnet learner (10
seeds, beside the trained B of the headline pair of the same seed) and PPO (4 seeds: its first
two split) unchanged beside the trained partner; SAC at 100 k steps (5x) x 2 seeds beside each
partner, with :data:`SAC_GRADIENT_STEPS`. About five hours of run time, two runs at a time on
two cores shared with other work"""

QUICK_GRID: tuple[Cell, ...] = (
    _cells("ppo", ("heuristic", "ngnet"), ("base", "shaped"), (0,), 2048)
    + _cells("shared_ppo", ("shared",), ("base",), (0,), 2048)
    + _cells("sac", ("heuristic",), ("base",), (0,), 300)
    + _cells("ngnet", ("heuristic",), ("base", "shaped", "pessimistic"), (0,), 5))
"""``run --quick``: every learner once at a tiny budget (a smoke run, not a measurement)"""

KEY = ("algorithm", "partner", "variant", "seed", "budget")
"""the columns that name a run"""


def _reward_columns(config: ChaseConfig = CONFIG) -> dict[float, str]:
    """The rewards of §3.2 and their count columns: -0.2, -0.1 (one in the zone, case 2),
    0 (case 1 without capture), +1 (capture)."""
    values = sorted({config.reward_neither, config.reward_one_in_zone, config.reward_case2,
                     config.reward_case1, config.reward_capture})
    return {v: f"train_steps_r{v:+g}" for v in values}


COLUMNS: tuple[str, ...] = (
    KEY + ("budget_unit", "train_env_steps", "train_episodes", "train_captures")
    + tuple(_reward_columns().values())
    + ("eval_episodes", "eval_seed", "eval_captures", "eval_capture_rate", "eval_mean_steps",
       "eval_median_steps", "train_seconds", "eval_seconds"))
"""one row per run: its key, the training-time statistics (steps of the chase, episodes,
captures seen, steps per unshaped reward), the evaluation and the wall times"""


def grid_runs(grid=GRID) -> list[RunSpec]:
    """The runs of ``grid`` in grid order, checked."""
    runs = []
    for cell in grid:
        _check(cell.algorithm, cell.partner, cell.variant)
        runs += [RunSpec(cell.algorithm, cell.partner, cell.variant, int(s), int(cell.budget))
                 for s in cell.seeds]
    return runs


def _check(algorithm: str, partner: str, variant: str) -> None:
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {list(ALGORITHMS)}, got {algorithm!r}")
    if (partner == "shared") != (algorithm == "shared_ppo") or partner not in PARTNERS:
        raise ValueError(f"partner {partner!r} does not go with {algorithm!r}: 'shared' is "
                         f"shared_ppo's only partner, the others take 'heuristic' or 'ngnet'")
    allowed = {"ngnet": ("base", "shaped", *NGNET_ABLATIONS), "sac": ("base", "shaped")}.get(
        algorithm, ("base", "shaped", "explore"))
    if variant not in allowed:
        raise ValueError(f"variant of {algorithm} must be one of {list(allowed)}, "
                         f"got {variant!r}")


# ------------------------------------------------------------------------------ the tally
@functools.lru_cache(maxsize=None)
def _vec_tally_class() -> type:
    from stable_baselines3.common.vec_env import VecEnvWrapper  # optional extra [drl]

    class VecTally(VecEnvWrapper):
        """Counts what the learner meets in training, on one row per chase: steps, episodes,
        captures (an ending that is not the cap) and steps per reward value."""

        def __init__(self, venv, rows_per_chase: int, values) -> None:
            super().__init__(venv)
            self.rows, self.values = int(rows_per_chase), np.asarray(values, dtype=np.float64)
            self.counts = np.zeros(len(values) + 1, dtype=np.int64)     # last: any other
            self.steps = self.episodes = self.captures = 0

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            rows = np.arange(0, len(rewards), self.rows)
            self.steps += rows.size
            self.counts += _histogram(np.asarray(rewards)[rows], self.values)
            for i in rows[np.asarray(dones)[rows]]:
                self.episodes += 1
                self.captures += not infos[i].get("TimeLimit.truncated", False)
            return obs, rewards, dones, infos

    return VecTally


def _histogram(rewards, values) -> np.ndarray:
    """Counts of ``rewards`` per value of ``values`` (to float32 rounding), then the rest."""
    rewards = np.asarray(rewards, dtype=np.float64)
    hits = np.abs(rewards[:, None] - values[None, :]) < 1e-6
    return np.append(hits.sum(axis=0), int(np.sum(~hits.any(axis=1))))


# ------------------------------------------------------------------------------- evaluation
def ngnet_partner(seed: int):
    """Chaser B of the committed headline pair of seed ``seed % 10`` (a :class:`QAgent`)."""
    from chasebook.learning.io import load_agents
    from chasebook.study.annealing import committed_agent_paths

    paths = committed_agent_paths("headline")
    (_, agent_b), _ = load_agents(paths[int(seed) % len(paths)])
    return agent_b


def _partner(partner: str, seed: int):
    return ngnet_partner(seed) if partner == "ngnet" else partner


def _qagent_rows(agent, obs: np.ndarray) -> np.ndarray:
    """Greedy actions (b, 2) of one QAgent at b observations (one batched §3.3 search)."""
    from chasebook.learner.qlearning import greedy_actions

    b, net = obs.shape[0], agent.net
    stack = [np.ascontiguousarray(np.broadcast_to(x[None], (b,) + x.shape))
             for x in (net.centres, net.alphas, net.weights)]
    return greedy_actions(np.ascontiguousarray(obs), *stack, agent.mesh,
                          agent.config.input_scale).actions


def _policy_rows(policy, obs: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """Actions (b, 2) of a QAgent (greedy) or an SB3 model (deterministic, fed float32,
    projected onto the disc as the views project)."""
    from chasebook.envs.options import action_in_disc
    from chasebook.envs.policies import has_greedy, predict_action

    if has_greedy(policy):
        return _qagent_rows(policy, obs)
    actions = predict_action(policy, obs.astype(np.float32), deterministic=True)
    return np.stack([action_in_disc(a, "the learner", config.max_move, "project")[0]
                     for a in actions.reshape(-1, 2)])


def evaluate_learner(learner, partner: Any, config: ChaseConfig = CONFIG, *,
                     episodes: int = EVAL_EPISODES, seed: int = EVAL_SEED):
    """A trained learner (chaser A; both chasers if ``partner == "shared"``) on the package's
    evaluation episodes (:func:`chasebook.learning.evaluation.run_episodes`): an
    :class:`chasebook.learning.evaluation.EvalResult`.  ``partner`` is ``"heuristic"``,
    ``"shared"`` or a :class:`chasebook.QAgent` (greedy)."""
    from chasebook.learning.evaluation import EvalResult, episode_generators, run_episodes
    from chasebook.task.baselines import heuristic_policy

    def act(obs, idx):
        b = obs.shape[0]
        if isinstance(partner, str) and partner == "shared":
            return _policy_rows(learner, obs.reshape(2 * b, 4), config).reshape(b, 2, 2)
        out = np.empty((b, 2, 2))
        out[:, 0] = _policy_rows(learner, obs[:, 0], config)
        out[:, 1] = (heuristic_policy(obs, config)[:, 1]
                     if isinstance(partner, str) and partner == "heuristic"
                     else _qagent_rows(partner, obs[:, 1]))
        return out

    steps, captured = run_episodes(config, act, episode_generators(seed, episodes))
    return EvalResult("learner", steps, captured, config.max_steps)


# ------------------------------------------------------------------------------------ training
def sac_train_freq(budget: int) -> int:
    """SAC's ``train_freq`` for a budget of environment steps: 1 (SB3's default) up to
    :data:`SAC_GRADIENT_STEPS`, else every ``ceil(budget / SAC_GRADIENT_STEPS)``-th step."""
    return max(1, -(-int(budget) // SAC_GRADIENT_STEPS))


def _sb3_model(spec: RunSpec, config: ChaseConfig):
    """The SB3 model of a run, on its (tallied, maybe shaped) vector; and the tally."""
    from stable_baselines3 import PPO, SAC

    from chasebook.envs.sb3_support import shared_policy_vec_env, single_agent_vec_env

    tally = _vec_tally_class()
    if spec.algorithm == "shared_ppo":
        venv, rows = shared_policy_vec_env(PPO_COPIES // 2, config, seed=spec.seed), 2
    else:
        copies = 1 if spec.algorithm == "sac" else PPO_COPIES
        venv = single_agent_vec_env(copies, config, seed=spec.seed,
                                    partner=_partner(spec.partner, spec.seed))
        rows = 1
    counted = tally(venv, rows, list(_reward_columns(config)))
    env = vec_shaping(counted, config.beta, config.world_size) if spec.variant == "shaped" \
        else counted
    kwargs: dict[str, Any] = {"gamma": config.beta}
    if spec.algorithm != "sac":
        kwargs["n_steps"] = PPO_STEPS
        if spec.variant == "explore":
            kwargs["ent_coef"] = EXPLORE_ENT_COEF
    else:
        kwargs["train_freq"] = sac_train_freq(spec.budget)
    cls = SAC if spec.algorithm == "sac" else PPO
    return cls("MlpPolicy", env, seed=spec.seed, device="cpu", verbose=0, **kwargs), counted


def _train_ngnet(spec: RunSpec, config: ChaseConfig):
    """The 2002 learner for chaser A in the single-agent view: greedy search, eq. 1."""
    from chasebook.envs.gym_env import make_single_agent_env
    from chasebook.learner.qlearning import QAgent

    config = config.replace(**NGNET_ABLATIONS.get(spec.variant, {}))
    env = make_single_agent_env(config, partner=_partner(spec.partner, spec.seed))
    if spec.variant == "shaped":
        env = shaped_env(env)
    agent = QAgent(config, rng=np.random.default_rng(
        np.random.SeedSequence([spec.seed, NGNET_STREAM])))
    values = np.array(list(_reward_columns(config)))
    counts = np.zeros(values.size + 1, dtype=np.int64)
    steps = captures = 0
    obs, _ = env.reset(seed=spec.seed)
    for episode in range(spec.budget):
        eta = config.learning_rate(episode)
        if episode:
            obs, _ = env.reset()
        while True:
            action = agent.greedy(obs)[0]
            after, reward, terminated, truncated, info = env.step(action)
            counts += _histogram([info.get("unshaped_reward", reward)], values)
            steps += 1
            final = terminated or (truncated and not config.bootstrap_truncated)
            agent.update(obs, action, reward, after, final, eta)
            obs = after
            if terminated or truncated:
                captures += bool(terminated)
                break
    return agent, {"steps": steps, "episodes": spec.budget, "captures": captures,
                   "counts": counts}


def run_one(spec: RunSpec | None = None, *, algorithm: str | None = None,
            partner: str | None = None, variant: str = "base", seed: int = 0,
            budget: int | None = None, config: ChaseConfig = CONFIG,
            eval_episodes: int = EVAL_EPISODES, eval_seed: int = EVAL_SEED) -> dict[str, Any]:
    """Train one run and evaluate it: its row of :data:`COLUMNS`.

    Give a :class:`RunSpec` or its fields (``algorithm``, ``partner``, ``variant``, ``seed``,
    ``budget``).  SB3 runs need the extra ``chasebook[drl]``; PyTorch is set to one thread.
    """
    if spec is None:
        if algorithm is None or partner is None or budget is None:
            raise ValueError("run_one needs a RunSpec or algorithm, partner and budget")
        check_seed(seed)
        spec = RunSpec(algorithm, partner, variant, int(seed), check_int("budget", budget, 1))
    _check(spec.algorithm, spec.partner, spec.variant)
    check_int("budget", spec.budget, 1)
    start = time.perf_counter()
    if spec.algorithm == "ngnet":
        learner, tally = _train_ngnet(spec, config)
        unit = "episodes"
    else:
        from chasebook.envs.sb3_support import DRL_EXTRA, sb3_available

        if not sb3_available():
            raise ImportError(f"{spec.algorithm} needs Stable-Baselines3: {DRL_EXTRA}")
        import torch

        torch.set_num_threads(1)
        learner, counted = _sb3_model(spec, config)
        learner.learn(total_timesteps=spec.budget)
        tally = {"steps": counted.steps, "episodes": counted.episodes,
                 "captures": counted.captures, "counts": counted.counts}
        unit = "agent_steps" if spec.algorithm == "shared_ppo" else "env_steps"
    trained = time.perf_counter()
    if tally["counts"][-1]:
        raise RuntimeError(f"{spec}: {tally['counts'][-1]} training rewards outside §3.2's")
    partner_obj = "shared" if spec.partner == "shared" else _partner(spec.partner, spec.seed)
    result = evaluate_learner(learner, partner_obj, config, episodes=eval_episodes,
                              seed=eval_seed)
    row = dict(zip(KEY, (spec.algorithm, spec.partner, spec.variant, spec.seed, spec.budget)))
    row.update(budget_unit=unit, train_env_steps=int(tally["steps"]),
               train_episodes=int(tally["episodes"]), train_captures=int(tally["captures"]))
    row.update({name: int(n) for name, n in zip(_reward_columns(config).values(),
                                                tally["counts"])})
    row.update(eval_episodes=int(eval_episodes), eval_seed=int(eval_seed),
               eval_captures=int(result.captured.sum()), eval_capture_rate=result.capture_rate,
               eval_mean_steps=result.mean_steps, eval_median_steps=result.median_steps,
               train_seconds=round(trained - start, 2),
               eval_seconds=round(time.perf_counter() - trained, 2))
    return row


# -------------------------------------------------------------------------------- the grid
def read_rows(path) -> list[dict[str, Any]]:
    """The rows of a runs CSV, numbers parsed (``[]`` if there is no file)."""
    path = Path(path)
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    texts = ("algorithm", "partner", "variant", "budget_unit")
    reals = ("eval_capture_rate", "eval_mean_steps", "eval_median_steps", "train_seconds",
             "eval_seconds")
    for row in rows:
        for name, value in row.items():
            if name not in texts:
                row[name] = float(value) if name in reals else int(value)
    return rows


def _key(row) -> tuple:
    return tuple(row[k] if k in ("algorithm", "partner", "variant") else int(row[k])
                 for k in KEY)


def _in_order(rows, order) -> list[dict[str, Any]]:
    """``rows`` sorted by the grid ``order`` of their keys (rows not in it last, as read)."""
    rank = {key: i for i, key in enumerate(order)}
    return sorted(rows, key=lambda r: rank.get(_key(r), len(rank)))


def _write_rows(path: Path, rows, order) -> None:
    rows = _in_order(rows, order)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row[k] for k in COLUMNS})
    os.replace(tmp, path)


def _run_spec(spec: RunSpec) -> dict[str, Any]:
    return run_one(spec)


def run_grid(path, grid=GRID, *, workers: int = 1, log=print) -> list[dict[str, Any]]:
    """Run every run of ``grid`` not already in the CSV ``path`` (resumable), started in grid
    order, and write the table after each run; at most ``workers`` processes. The rows, in
    the file and returned, are in grid order (not in the order the runs finished)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    runs = grid_runs(grid)
    order = [_key(s.__dict__) for s in runs]
    rows = read_rows(path)
    done = {_key(r) for r in rows}
    todo = [s for s in runs if _key(s.__dict__) not in done]
    log(f"{len(runs)} runs in the grid, {len(runs) - len(todo)} already in {path}")

    def keep(row):
        rows.append(row)
        _write_rows(path, rows, order)
        log(f"{_key(row)}: eval captures {row['eval_captures']}/{row['eval_episodes']}, mean "
            f"steps {row['eval_mean_steps']:.1f}, train captures {row['train_captures']}, "
            f"{row['train_seconds']:.0f} s + {row['eval_seconds']:.0f} s")

    if workers <= 1:
        for spec in todo:
            keep(run_one(spec))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            for future in as_completed([ex.submit(_run_spec, s) for s in todo]):
                keep(future.result())
    if not rows:
        _write_rows(path, rows, order)
    return _in_order(rows, order)


# ------------------------------------------------------------------------------- summaries
SEED_METHOD = "t"
"""the interval of a cell's mean over its seeds: Student's t.  The book's bootstrap
(:data:`chasebook.study.stats.RECOMMENDED`) was chosen for 10 or 20 trials; with 2 or 3 seeds there
are only 3 or 10 distinct resamples, and tied ones make the bootstrap-t unbounded"""


def summary(rows, config: ChaseConfig = CONFIG) -> list[dict[str, Any]]:
    """Per cell (algorithm, partner, variant, budget), in table order: seeds; the seeds that
    learned (the lower end of the Wilson interval of their own capture rate at least
    :data:`chasebook.study.annealing.CAPTURE_CRITERION`, the book's criterion); mean steps over
    seeds with :func:`chasebook.study.stats.mean_interval` by :data:`SEED_METHOD`, clipped to [0,
    cap] (NaN with one seed); the capture rate over all evaluation episodes of the cell with its
    Wilson interval (episodes, not seeds: read it beside ``seeds_learned``); captures seen in
    training (mean per run), the share of training steps that paid -0.2 and the mean wall time
    of training."""
    from chasebook.study.annealing import CAPTURE_CRITERION
    from chasebook.study.stats import mean_interval, wilson_interval

    if isinstance(rows, (str, Path)):
        rows = read_rows(rows)
    cells: dict[tuple, list] = {}
    for row in rows:
        cells.setdefault(tuple(row[k] for k in ("algorithm", "partner", "variant", "budget")),
                         []).append(row)
    neither = _reward_columns(config)[config.reward_neither]
    out = []
    for (algorithm, partner, variant, budget), group in cells.items():
        steps = np.array([r["eval_mean_steps"] for r in group], dtype=float)
        lo, hi = (mean_interval(steps, SEED_METHOD, bounds=(0.0, config.max_steps))
                  if steps.size > 1 else (math.nan, math.nan))
        k = int(sum(r["eval_captures"] for r in group))
        n = int(sum(r["eval_episodes"] for r in group))
        c_lo, c_hi = wilson_interval(k, n)
        learned = sum(wilson_interval(r["eval_captures"], r["eval_episodes"])[0]
                      >= CAPTURE_CRITERION for r in group)
        out.append({"algorithm": algorithm, "partner": partner, "variant": variant,
                    "budget": budget, "seeds": len(group), "seeds_learned": int(learned),
                    "mean_steps": float(steps.mean()), "mean_steps_low": lo,
                    "mean_steps_high": hi, "eval_captures": k, "eval_episodes": n,
                    "capture_rate": k / n, "capture_low": c_lo, "capture_high": c_hi,
                    "train_captures_per_run": float(np.mean([r["train_captures"]
                                                             for r in group])),
                    "train_share_r-0.2": float(sum(r[neither] for r in group)
                                               / sum(r["train_env_steps"] for r in group)),
                    "train_seconds_per_run": float(np.mean([r["train_seconds"]
                                                            for r in group]))})
    return out


def references(config: ChaseConfig = CONFIG) -> list[dict[str, Any]]:
    """The yardsticks on the same evaluation episodes: the heuristic pair, the random pair and
    each committed headline NGnet pair (trained together, greedy)."""
    from chasebook.learning.evaluation import evaluate, evaluate_policy
    from chasebook.learning.io import load_agents
    from chasebook.study.annealing import committed_agent_paths

    out = []
    for name in ("heuristic", "random"):
        r = evaluate_policy(name, config, EVAL_EPISODES, EVAL_SEED)
        out.append({"policy": name, "seed": -1, "eval_captures": int(r.captured.sum()),
                    "eval_episodes": EVAL_EPISODES, "eval_mean_steps": r.mean_steps})
    for seed, path in enumerate(committed_agent_paths("headline")):
        agents, _ = load_agents(path)
        r = evaluate(agents, EVAL_EPISODES, EVAL_SEED, config)
        out.append({"policy": "ngnet_pair", "seed": seed, "eval_captures": int(r.captured.sum()),
                    "eval_episodes": EVAL_EPISODES, "eval_mean_steps": r.mean_steps})
    return out


def _write_dicts(path: Path, rows) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v)
                             for k, v in row.items()})


def _format(cells) -> str:
    lines = [f"{'algorithm':11s} {'partner':9s} {'variant':11s} {'budget':>7s} {'n':>2s}  "
             f"{'learned':>7s}  {'mean steps [95% t]':24s} {'capture rate [Wilson]':24s} "
             f"{'train capt.':>11s} {'train s':>7s}"]
    for c in cells:
        lines.append(f"{c['algorithm']:11s} {c['partner']:9s} {c['variant']:11s} "
                     f"{c['budget']:>7d} {c['seeds']:>2d} {c['seeds_learned']:>7d}  "
                     f"{c['mean_steps']:6.1f} [{c['mean_steps_low']:5.1f}, "
                     f"{c['mean_steps_high']:5.1f}]    "
                     f"{c['capture_rate']:5.3f} [{c['capture_low']:.3f}, "
                     f"{c['capture_high']:.3f}]  {c['train_captures_per_run']:11.1f} "
                     f"{c['train_seconds_per_run']:7.0f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """``python -m chasebook.study.drl run [--quick] [--out DIR] [--workers N]`` and
    ``python -m chasebook.study.drl summary CSV``."""
    from chasebook.study.annealing import DATA_DIR

    parser = argparse.ArgumentParser(prog="python -m chasebook.study.drl", description=__doc__
                                     .split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the grid (resumable) and write drl_*.csv")
    run.add_argument("--quick", action="store_true", help="the tiny smoke grid QUICK_GRID")
    run.add_argument("--out", default=str(DATA_DIR), help="folder of drl_runs.csv, ...")
    run.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    show = sub.add_parser("summary", help="per-cell summary of a runs CSV")
    show.add_argument("csv")
    args = parser.parse_args(argv)
    if args.command == "summary":
        print(_format(summary(args.csv)))
        return 0
    from chasebook.base.provenance import write_provenance

    out = Path(args.out)
    path = out / "drl_runs.csv"
    command = "python -m chasebook.study.drl run" + (" --quick" if args.quick else "") + (
        f" --out {args.out}" if out.resolve() != DATA_DIR.resolve() else "") + (
        f" --workers {args.workers}" if args.workers > 1 else "")
    start = time.perf_counter()
    rows = run_grid(path, QUICK_GRID if args.quick else GRID, workers=args.workers)
    import stable_baselines3
    import torch

    extra = {"workers": args.workers, "elapsed_seconds": round(time.perf_counter() - start, 1),
             "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
             "torch_threads": 1, "grid": "QUICK_GRID" if args.quick else "GRID"}
    write_provenance(path, command, extra)
    cells = summary(rows)
    _write_dicts(out / "drl_summary.csv", cells)
    write_provenance(out / "drl_summary.csv", command, {"from": "drl_runs.csv"})
    _write_dicts(out / "drl_references.csv", references())
    write_provenance(out / "drl_references.csv", command, {})
    print(_format(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
