"""One training trial of the two Q-learning chasers (§2.4, §3.4 of Tamakoshi & Ishii (2002)).

:func:`train` is the one-trial code path, written to be read top to bottom: an environment, two
:class:`~chasebook.learner.qlearning.QAgent` s, episodes of (act, step, update).  The batched
engine
:func:`chasebook.learning.engine.train_batch` runs many trials at once and returns exactly the same
results for the same seeds (tested bitwise).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from chasebook.base.checks import check_int, check_seed, progress_bar
from chasebook.base.config import ChaseConfig, check_config, check_training_budget
from chasebook.learner.qlearning import QAgent, init_q_networks
from chasebook.model.ngnet import NGnet
from chasebook.task.chase import AGENTS
from chasebook.task.env import ChaseEnv

__all__ = ["TrainResult", "train", "trial_generators", "windowed_mean"]


def trial_generators(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The two independent random streams of a training trial: (environment, network init).

    Both derive from ``SeedSequence([seed, 0])``; evaluation uses other entropy (see
    :func:`chasebook.learning.evaluation.episode_generators`), so evaluation episodes never replay
    training ones.
    """
    check_seed(seed)
    env_ss, init_ss = np.random.SeedSequence([seed, 0]).spawn(2)
    return np.random.default_rng(env_ss), np.random.default_rng(init_ss)


def windowed_mean(values, window: int = 10) -> np.ndarray:
    """Means of consecutive, non-overlapping windows of ``window`` episodes (Fig. 3's curve)."""
    values = np.asarray(values, dtype=float)
    window = check_int("window", window, 1)
    n = values.shape[-1] // window
    return values[..., : n * window].reshape(values.shape[:-1] + (n, window)).mean(axis=-1)


@dataclass
class TrainResult:
    """Everything one training trial produced (plain arrays; see :mod:`chasebook.learning.io`)."""

    config: ChaseConfig
    seed: int
    steps: np.ndarray
    """steps of each episode, (E,) int (a capped episode counts ``max_steps``)"""
    captured: np.ndarray
    """whether each episode ended in a capture, (E,) bool"""
    eta: np.ndarray
    """learning coefficient eta_t used in each episode, (E,)"""
    returns: np.ndarray
    """sum of the (shared) rewards of each episode, (E,)"""
    mean_abs_td: np.ndarray
    """mean over the episode's updates (both chasers) of |T - Q(s, a)|, (E,)"""
    alpha_floor_hits: np.ndarray
    """how many alpha_i hit ``alpha_floor`` during each episode (both chasers), (E,) int"""
    snapshot_episodes: np.ndarray
    """episodes completed when each snapshot was taken (0 = initial networks), (S,) int"""
    snapshot_centres: np.ndarray
    """centres of chaser A's and B's networks at each snapshot, (S, 2, M, 6)"""
    snapshot_alphas: np.ndarray
    """(S, 2, M)"""
    snapshot_weights: np.ndarray
    """(S, 2, M, 1)"""
    wall_time: float = field(default=0.0, compare=False)
    """seconds the trial took (not part of the result's identity)"""

    @property
    def n_episodes(self) -> int:
        return int(self.steps.shape[0])

    def agents(self, snapshot: int = -1) -> tuple[QAgent, QAgent]:
        """Chasers A and B as they were at snapshot ``snapshot`` (default: after training)."""
        return tuple(QAgent(self.config, NGnet(self.snapshot_centres[snapshot, k],
                                               self.snapshot_alphas[snapshot, k],
                                               self.snapshot_weights[snapshot, k]))
                     for k in range(2))

    def equal(self, other: "TrainResult") -> bool:
        """Bitwise equality of every array and the config (wall time ignored)."""
        if self.config != other.config or self.seed != other.seed:
            return False
        names = ("steps", "captured", "eta", "returns", "mean_abs_td", "alpha_floor_hits",
                 "snapshot_episodes", "snapshot_centres", "snapshot_alphas", "snapshot_weights")
        return all(np.array_equal(getattr(self, n), getattr(other, n)) for n in names)


def snapshot_schedule(config: ChaseConfig, n_episodes: int) -> list[int]:
    """Episode counts at which networks are copied: 0, every ``snapshot_every``, and the end."""
    points = list(range(0, n_episodes, config.snapshot_every)) + [n_episodes]
    return sorted(set(points))


def train(config: ChaseConfig, seed: int, *, n_episodes: int | None = None,
          progress: bool = False) -> TrainResult:
    """Train chasers A and B from scratch for one trial (the one-trial code path).

    Parameters
    ----------
    config : ChaseConfig
    seed : int
        Seeds the trial's two random streams (:func:`trial_generators`).
    n_episodes : int, optional
        Defaults to ``config.n_episodes``.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    TrainResult

    Examples
    --------
    >>> from chasebook import ChaseConfig, train
    >>> result = train(ChaseConfig(max_steps=20), seed=0, n_episodes=2)
    >>> result.steps.shape
    (2,)
    """
    check_config(config)
    n_episodes = config.n_episodes if n_episodes is None else n_episodes
    n_episodes = check_training_budget(config, n_episodes)
    start = time.perf_counter()
    env_rng, init_rng = trial_generators(seed)
    env = ChaseEnv(config)
    env.np_random = env_rng
    centres, alphas, weights = init_q_networks(config, init_rng, 2)
    agents = [QAgent(config, NGnet(centres[k], alphas[k], weights[k])) for k in range(2)]

    steps = np.zeros(n_episodes, dtype=int)
    captured = np.zeros(n_episodes, dtype=bool)
    etas = np.zeros(n_episodes)
    returns = np.zeros(n_episodes)
    mean_abs_td = np.zeros(n_episodes)
    floor_hits = np.zeros(n_episodes, dtype=int)
    schedule = snapshot_schedule(config, n_episodes)
    snaps = []

    bar = progress_bar(n_episodes, progress, f"train seed {seed}")
    sees_a = config.decision_order == "a_then_b"
    executed = config.update_action == "executed"
    for episode in range(n_episodes):
        if episode in schedule:
            snaps.append([agent.net.copy() for agent in agents])
        eta = config.learning_rate(episode)
        obs, _ = env.reset()
        td_sum, n_updates = 0.0, 0
        waiting = None      # B's last (state, action, reward), under decision_order 'a_then_b'

        def learn(agent, state, action, reward, next_state, final):
            nonlocal td_sum, n_updates
            out = agent.update(state, action, reward, next_state, final, eta)
            td_sum += abs(out.target - out.q)
            floor_hits[episode] += out.floored
            n_updates += 1

        while True:
            seen = dict(obs)        # what each chaser decides from
            actions = {AGENTS[0]: agents[0].greedy(obs[AGENTS[0]])[0]}
            if sees_a:
                # B decides from the positions after A's move; that is where its last
                # transition ends, so its waiting update is made first (open choice 6)
                seen[AGENTS[1]] = env.observe_after_a(actions[AGENTS[0]])
                if waiting is not None:
                    learn(agents[1], *waiting, seen[AGENTS[1]], False)
            actions[AGENTS[1]] = agents[1].greedy(seen[AGENTS[1]])[0]
            next_obs, rewards, terms, truncs, infos = env.step(actions)
            ended = terms[AGENTS[0]] or truncs[AGENTS[0]]
            for name, agent in zip(AGENTS, agents):
                # the action Q is trained at (open choice 14)
                action = infos[name]["executed_action"] if executed else actions[name]
                # a capture is terminal; the step cap only if configured so (open choice 10)
                final = terms[name] or (truncs[name] and not config.bootstrap_truncated)
                if sees_a and name == AGENTS[1] and not ended:
                    waiting = (seen[name], action, rewards[name])
                else:
                    learn(agent, seen[name], action, rewards[name], next_obs[name], final)
            returns[episode] += rewards[AGENTS[0]]
            steps[episode] += 1
            obs = next_obs
            if ended:
                captured[episode] = bool(terms[AGENTS[0]])
                break
        etas[episode] = eta
        mean_abs_td[episode] = td_sum / n_updates
        if bar is not None:
            bar.update(1)
    snaps.append([agent.net.copy() for agent in agents])
    if bar is not None:
        bar.close()
    return TrainResult(
        config=config, seed=int(seed), steps=steps, captured=captured, eta=etas,
        returns=returns, mean_abs_td=mean_abs_td, alpha_floor_hits=floor_hits,
        snapshot_episodes=np.array(schedule, dtype=int),
        snapshot_centres=np.array([[n.centres for n in s] for s in snaps]),
        snapshot_alphas=np.array([[n.alphas for n in s] for s in snaps]),
        snapshot_weights=np.array([[n.weights for n in s] for s in snaps]),
        wall_time=time.perf_counter() - start,
    )

