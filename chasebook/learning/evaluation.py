"""Evaluation of chasers without learning: greedy learned agents and the two baselines.

All policies are run on the same evaluation episodes: episode ``k`` of evaluation seed ``s``
draws its world from ``SeedSequence([s, 1, k])`` (training uses ``[seed, 0]``), so every policy
starts from the same positions and meets the same prey moves as long as their trajectories
agree, and no evaluation episode replays a training one.  Episodes run in parallel as one
batch, through the episode loop training shares
(:func:`chasebook.learner.rollout.run_rollouts`); each keeps its own generator.  With the numba
backend the world step is the compiled twin of :func:`chasebook.task.chase.step_positions`, bitwise
the reference's (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chasebook.base.checks import check_int, check_seed
from chasebook.base.config import ChaseConfig, check_config
from chasebook.learner.qlearning import QAgent, greedy_actions
from chasebook.learner.rollout import run_rollouts
from chasebook.model.mesh import Mesh
from chasebook.task.actions import ACTION_TOLERANCE
from chasebook.task.baselines import heuristic_policy, random_policy
from chasebook.task.chase import initial_positions

__all__ = ["EvalResult", "evaluate", "evaluate_policy", "episode_generators",
           "run_episodes"]

MAX_EVAL_EPISODES = 10 ** 6
"""Most evaluation episodes in one call (one generator is kept per episode)."""


def episode_generators(seed: int, episodes: int, stream: int = 1) -> list[np.random.Generator]:
    """One generator per evaluation episode: ``default_rng(SeedSequence([seed, stream, k]))``."""
    check_seed(seed)
    episodes = check_int("episodes", episodes, 1, MAX_EVAL_EPISODES,
                         reason="one random generator is kept per evaluation episode")
    return [np.random.default_rng(np.random.SeedSequence([int(seed), stream, k]))
            for k in range(int(episodes))]


@dataclass
class EvalResult:
    """Steps to capture over evaluation episodes (a capped episode counts ``max_steps``)."""

    policy: str
    steps: np.ndarray
    """(episodes,) int"""
    captured: np.ndarray
    """(episodes,) bool"""
    max_steps: int

    @property
    def mean_steps(self) -> float:
        """Mean steps to capture, capped episodes counted at the cap."""
        return float(np.mean(self.steps))

    @property
    def capture_rate(self) -> float:
        return float(np.mean(self.captured))

    @property
    def median_steps(self) -> float:
        return float(np.median(self.steps))

    def summary(self) -> dict:
        return {"policy": self.policy, "episodes": int(self.steps.size),
                "mean_steps": self.mean_steps, "median_steps": self.median_steps,
                "capture_rate": self.capture_rate, "max_steps": self.max_steps}


def run_episodes(config: ChaseConfig, act, rngs, *, record: bool = False):
    """Run one episode per generator in ``rngs`` in parallel with the policy ``act``.

    ``act(obs, idx)`` receives the observations (b, 2, 4) of the running episodes ``idx`` and
    returns their actions (b, 2, 2).  When B sees A's move (``decision_order='a_then_b'``), A's
    action is taken from that call and B's from a second call on the observations after A's
    move.  The episodes run through the loop of training,
    :func:`chasebook.learner.rollout.run_rollouts`, without learning and with the world step
    of the backend.  Returns ``(steps, captured)`` and, if ``record``, the list of position
    arrays (steps + 1, 3, 2) of every episode.
    """
    n = len(rngs)
    positions = np.stack([initial_positions(r, config) for r in rngs])
    steps = np.zeros(n, dtype=int)
    captured = np.zeros(n, dtype=bool)
    tracks = [[positions[i].copy()] for i in range(n)] if record else None

    def decide(obs, idx, chasers):
        return _policy_actions(act, obs, idx, config)[:, list(chasers)]

    def track(idx, roll, terminated, truncated):
        for k, i in enumerate(idx):
            tracks[i].append(roll.outcome.positions[k].copy())

    def end(idx, taken, capture):
        steps[idx] = taken
        captured[idx] = capture
        return False            # one episode per generator

    run_rollouts(config, rngs, decide, end, after_step=track if record else None,
                 positions=positions)
    if record:
        return steps, captured, [np.array(tr) for tr in tracks]
    return steps, captured


def _policy_actions(act, obs, idx, config: ChaseConfig) -> np.ndarray:
    """``act(obs, idx)`` as a float array (b, 2, 2), checked."""
    b = idx.size
    actions = np.array(act(obs, idx), dtype=float)
    if actions.shape != (b, 2, 2):
        raise ValueError(f"policy returned actions of shape {actions.shape}, "
                         f"expected {(b, 2, 2)}")
    norms = np.sqrt(np.sum(actions * actions, axis=-1))
    if not np.all(np.isfinite(actions)) or np.any(norms > config.max_move + ACTION_TOLERANCE):
        raise ValueError("policy returned a non-finite action or one with |a| > max_move")
    return actions


def greedy_policy(agents, config: ChaseConfig | None = None):
    """``act(obs, idx)`` for learned chasers: each takes its greedy action (§3.3 search)."""
    config = agents[0].config if config is None else config
    mesh = Mesh.from_config(config)
    scale = config.input_scale
    nets = [agent.net for agent in agents]

    def act(obs, idx):
        b = obs.shape[0]
        pair = (np.stack([nets[0].centres, nets[1].centres]),
                np.stack([nets[0].alphas, nets[1].alphas]),
                np.stack([nets[0].weights, nets[1].weights]))
        centres, alphas, weights = (
            np.ascontiguousarray(np.broadcast_to(x, (b,) + x.shape)
                                 .reshape((2 * b,) + x.shape[1:]))
            for x in pair)
        found = greedy_actions(obs.reshape(2 * b, -1), centres, alphas, weights, mesh, scale)
        return found.actions.reshape(b, 2, 2)

    return act


def evaluate(agents, episodes: int = 200, seed: int = 2002, config: ChaseConfig | None = None,
             *, record: bool = False) -> EvalResult:
    """Greedy learned chasers (A, B) on ``episodes`` evaluation episodes, without learning.

    Parameters
    ----------
    agents : pair of QAgent
    episodes : int
    seed : int
        Evaluation seed (:func:`episode_generators`).
    config : ChaseConfig, optional
        The task to evaluate on; defaults to the agents' own.
    """
    agents = tuple(agents)
    if len(agents) != 2:
        raise ValueError(f"evaluate needs two agents (A, B), got {len(agents)}")
    for name, agent in zip("AB", agents):
        if not isinstance(agent, QAgent):
            raise TypeError(f"agent {name} must be a QAgent, got {type(agent).__name__}")
    if agents[0].net.n_units != agents[1].net.n_units:
        raise ValueError(f"agents A and B must have the same number of units, got "
                         f"{agents[0].net.n_units} and {agents[1].net.n_units}")
    config = check_config(agents[0].config if config is None else config)
    out = run_episodes(config, greedy_policy(agents, config), episode_generators(seed, episodes),
                       record=record)
    result = EvalResult("learned", out[0], out[1], config.max_steps)
    if record:
        result.tracks = out[2]
    return result


def evaluate_policy(policy: str, config: ChaseConfig, episodes: int = 200,
                    seed: int = 2002, *, record: bool = False) -> EvalResult:
    """A baseline (``"random"`` or ``"heuristic"``) on the same evaluation episodes."""
    check_config(config)
    rngs = episode_generators(seed, episodes)
    if policy == "random":
        policy_rngs = episode_generators(seed, episodes, stream=2)

        def act(obs, idx):
            return np.stack([random_policy(obs[k], policy_rngs[i], config)
                             for k, i in enumerate(idx)])
    elif policy == "heuristic":
        def act(obs, idx):
            return heuristic_policy(obs, config)
    else:
        raise ValueError(f"policy must be 'random' or 'heuristic', got {policy!r}")
    out = run_episodes(config, act, rngs, record=record)
    result = EvalResult(policy, out[0], out[1], config.max_steps)
    if record:
        result.tracks = out[2]
    return result
