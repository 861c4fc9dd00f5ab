"""The paper's experiments (§3.4 of Tamakoshi & Ishii (2002)), one function per figure.

Every function returns plain data (dataclasses of arrays); :mod:`chasebook.plotting` draws it.

* :func:`annealing_ablation` -- Fig. 3 (learning curves with and without annealing) and Fig. 4
  (single trials without annealing), with :func:`stability` measures for both conditions;
* :func:`evaluate_trials` -- greedy learned chasers on fresh episodes, beside the baselines;
* :func:`trajectory_examples` -- Fig. 5;
* :func:`q_snapshots` -- Figs. 6-7, chaser B's Q over its action disc in situations B-1..B-3
  (their geometry: :mod:`chasebook.task.situations`).

The store that lets the book's chapters share trained ablations is :mod:`chasebook.study.cache`;
the per-snapshot diagnostics of a trial are :mod:`chasebook.study.diagnostics`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from chasebook.base import detmath
from chasebook.base.checks import check_int, check_real
from chasebook.base.config import ChaseConfig
from chasebook.learning.engine import train_many
from chasebook.learning.evaluation import EvalResult, evaluate, evaluate_policy
from chasebook.learning.training import TrainResult, windowed_mean
from chasebook.task.situations import (A_OFFSET, PAPER_DIRECTIONS, SITUATIONS, direction_error,
                                       situation_observation)

__all__ = [
    "AblationResult", "Stability", "stability", "annealing_ablation", "evaluate_trials",
    "TrialEvaluation", "trajectory_examples", "QSnapshot", "q_snapshot", "q_snapshots",
    "baselines", "relapse_count",
]

WINDOW = 10
"""Fig. 3 averages the steps to the goal over ten learning episodes"""


# ------------------------------------------------------------------------------ stability
@dataclass
class Stability:
    """How stable a set of learning curves is (one condition of the ablation)."""

    final_means: np.ndarray
    """mean steps of the last window of each trial, (trials,)"""
    final_spread: float
    """standard deviation across trials of the final-window means"""
    relapses: np.ndarray
    """per trial: how often the windowed steps climb back above twice the best window reached
    so far (counted at each crossing from below to above)"""
    best: np.ndarray
    """per trial: the lowest windowed steps reached"""


def relapse_count(curve, factor: float = 2.0) -> int:
    """How often a windowed learning curve climbs back above ``factor`` times the best window
    reached so far (counted at each crossing from below to above; the first window never
    counts).  :func:`stability` uses ``factor = 2``."""
    factor = check_real("factor", factor, 1.0, low_open=True)
    return _relapses(np.asarray(curve, dtype=float), factor)


def _relapses(curve: np.ndarray, factor: float = 2.0) -> int:
    count, above = 0, False
    best = np.inf
    for value in curve:
        is_above = bool(np.isfinite(best) and value > factor * best)
        if is_above and not above:
            count += 1
        above = is_above
        best = min(best, value)
    return count


def stability(windowed: np.ndarray) -> Stability:
    """Stability measures of windowed learning curves ``(trials, windows)``."""
    windowed = np.asarray(windowed, dtype=float)
    if windowed.ndim != 2 or windowed.shape[1] == 0:
        raise ValueError(f"windowed curves must have shape (trials, windows), got "
                         f"{windowed.shape}")
    finals = windowed[:, -1]
    return Stability(final_means=finals, final_spread=float(np.std(finals)),
                     relapses=np.array([_relapses(c) for c in windowed]),
                     best=windowed.min(axis=1))


# ------------------------------------------------------------------------------- Figs. 3-4
@dataclass
class AblationResult:
    """Fig. 3 / Fig. 4: trials with annealing (``annealed``) and without (``constant``)."""

    config: ChaseConfig
    annealed: list[TrainResult]
    constant: list[TrainResult]
    window: int = WINDOW

    def curves(self, condition: str) -> np.ndarray:
        """Windowed steps (trials, windows) of ``'annealed'`` or ``'constant'``."""
        runs = {"annealed": self.annealed, "constant": self.constant}[condition]
        return np.array([windowed_mean(r.steps, self.window) for r in runs])

    @property
    def episodes(self) -> np.ndarray:
        """x coordinate of each window: the number of episodes at its end."""
        n = self.annealed[0].n_episodes // self.window
        return (np.arange(n) + 1) * self.window

    def stability(self, condition: str) -> Stability:
        return stability(self.curves(condition))

    @property
    def own(self) -> list[TrainResult]:
        """The arm run with the configuration as given (``annealed`` if ``config.anneal``,
        else ``constant``): the trials that represent that configuration."""
        return self.annealed if self.config.anneal else self.constant


def annealing_ablation(config: ChaseConfig, trials: int = 5, *, n_episodes: int | None = None,
                       seed: int = 0, workers: int | None = None,
                       progress: bool = False) -> AblationResult:
    """Train ``trials`` trials with annealing and the same seeds without (Figs. 3-4).

    Trial ``k`` uses seed ``seed + k`` in both conditions, so the two arms start from the same
    networks and worlds ("different initial conditions" across trials, §3.4).  The two arms run
    in parallel processes when ``workers`` > 1 (default: the number of cores).
    """
    check_int("trials", trials, 1)
    seeds = [seed + k for k in range(trials)]
    jobs = [(config.replace(anneal=True), seeds), (config.replace(anneal=False), seeds)]
    annealed, constant = train_many(jobs, n_episodes=n_episodes, workers=workers,
                                    progress=progress)
    return AblationResult(config=config, annealed=annealed, constant=constant)


# ------------------------------------------------------------------------------ evaluation
@dataclass
class TrialEvaluation:
    """Greedy learned chasers of several trials on the same fresh episodes, with baselines."""

    learned: list[EvalResult]
    random: EvalResult
    heuristic: EvalResult

    @property
    def learned_means(self) -> np.ndarray:
        return np.array([e.mean_steps for e in self.learned])

    def table(self) -> list[dict]:
        rows = [{"policy": f"learned (trial {k})", **_row(e)} for k, e in
                enumerate(self.learned)]
        rows.append({"policy": "heuristic", **_row(self.heuristic)})
        rows.append({"policy": "random", **_row(self.random)})
        return rows


def _row(e: EvalResult) -> dict:
    return {"mean_steps": e.mean_steps, "median_steps": e.median_steps,
            "capture_rate": e.capture_rate}


def baselines(config: ChaseConfig, episodes: int = 200, seed: int = 2002):
    """(random, heuristic) baselines on the evaluation episodes."""
    return (evaluate_policy("random", config, episodes, seed),
            evaluate_policy("heuristic", config, episodes, seed))


def evaluate_trials(results: list[TrainResult], episodes: int = 200, seed: int = 2002,
                    *, baseline_results=None) -> TrialEvaluation:
    """Evaluate the final chasers of every trial (no learning) and the baselines on the same
    ``episodes`` fresh episodes (seeds never used in training)."""
    if not results:
        raise ValueError("results must not be empty")
    config = results[0].config
    learned = [evaluate(r.agents(), episodes, seed, config) for r in results]
    rand, heur = baseline_results or baselines(config, episodes, seed)
    return TrialEvaluation(learned=learned, random=rand, heuristic=heur)


# ---------------------------------------------------------------------------------- Fig. 5
def trajectory_examples(agents, config: ChaseConfig | None = None, count: int = 3,
                        seed: int = 5, max_tries: int = 50) -> list[np.ndarray]:
    """Tracks (T + 1, 3, 2) of ``count`` evaluation episodes of the learned chasers (Fig. 5).

    Episodes are taken in order from evaluation seed ``seed``; captured ones come first, so a
    figure shows captures whenever the chasers make any.
    """
    config = agents[0].config if config is None else config
    result = evaluate(agents, max_tries, seed, config, record=True)
    order = sorted(range(max_tries), key=lambda k: (not result.captured[k], k))
    return [result.tracks[k] for k in order[:count]]


# ------------------------------------------------------------------------------ Figs. 6-7
@dataclass
class QSnapshot:
    """Chaser B's Q over its action disc in one situation (positions relative to the prey)."""

    name: str
    """the Fig. 6 situation (``"B-1"`` ...) or a description of B's position"""
    prey: np.ndarray
    chaser_a: np.ndarray
    chaser_b: np.ndarray
    grid: np.ndarray
    """coordinates of the evaluation grid, (n,)"""
    q: np.ndarray
    """Q on grid x grid (NaN outside the disc), (n, n) indexed [x, y]"""
    action: np.ndarray
    """greedy action of the §3.3 search"""
    value: float
    path: list = field(default_factory=list)
    """centres of the search circles"""

    @property
    def direction(self) -> float:
        return float(detmath.atan2(self.action[1], self.action[0]))

    @property
    def direction_error(self) -> float | None:
        """Angle in radians between the greedy move and the direction the paper reports for
        this situation; None where the paper reports none (B anywhere but B-1..B-3)."""
        if self.name not in PAPER_DIRECTIONS:
            return None
        return direction_error(self.direction, PAPER_DIRECTIONS[self.name])


def q_snapshot(agent_b, obs, name: str, offset_b, offset_a, resolution: int = 61) -> QSnapshot:
    """Chaser B's Q over its action disc at observation ``obs`` (B's view of A at ``offset_a``
    and B at ``offset_b`` from the prey): the heat map, the greedy action and the search path
    (:meth:`chasebook.learner.qlearning.QAgent.q_over_disc` and
    :meth:`~chasebook.learner.qlearning.QAgent.search`)."""
    disc = agent_b.q_over_disc(obs, resolution)
    found = agent_b.search(obs)
    return QSnapshot(name=name, prey=np.zeros(2), chaser_a=np.array(offset_a, dtype=float),
                     chaser_b=np.array(offset_b, dtype=float), grid=disc.grid, q=disc.q,
                     action=found.action, value=float(found.value), path=found.path)


def q_snapshots(agent_b, resolution: int = 61,
                situations: dict[str, tuple[float, float]] | None = None) -> list[QSnapshot]:
    """Q of chaser B over its action disc in situations B-1, B-2, B-3 (Figs. 6-7)."""
    situations = SITUATIONS if situations is None else situations
    return [q_snapshot(agent_b, situation_observation(offset), name, offset, A_OFFSET,
                       resolution) for name, offset in situations.items()]
