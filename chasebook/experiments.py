"""The paper's experiments (§3.4 of Tamakoshi & Ishii (2002)), one function per figure.

Every function returns plain data (dataclasses of arrays); :mod:`chasebook.plotting` draws it.

* :func:`annealing_ablation` -- Fig. 3 (learning curves with and without annealing) and Fig. 4
  (single trials without annealing), with :func:`stability` measures for both conditions;
* :func:`evaluate_trials` -- greedy learned chasers on fresh episodes, beside the baselines;
* :func:`trajectory_examples` -- Fig. 5;
* :func:`q_snapshots` -- Figs. 6-7, chaser B's Q over its action disc in situations B-1..B-3.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from chasebook.argmax import Mesh, ngnet_mesh_search
from chasebook.config import ChaseConfig
from chasebook.engine import train_many
from chasebook.evaluation import EvalResult, evaluate, evaluate_policy
from chasebook.training import TrainResult, windowed_mean

__all__ = [
    "AblationResult", "Stability", "stability", "annealing_ablation", "evaluate_trials",
    "TrialEvaluation", "trajectory_examples", "SITUATIONS", "PAPER_DIRECTIONS", "QSnapshot",
    "q_snapshots", "direction_error", "baselines", "cached_ablation", "situation_observation",
    "Diagnostics", "diagnostics", "approach_errors", "relapse_count",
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

    @property
    def total_relapses(self) -> int:
        return int(self.relapses.sum())


def relapse_count(curve, factor: float = 2.0) -> int:
    """How often a windowed learning curve climbs back above ``factor`` times the best window
    reached so far (counted at each crossing from below to above; the first window never
    counts).  :func:`stability` uses ``factor = 2``."""
    if not isinstance(factor, (int, float, np.floating)) or isinstance(factor, bool) \
            or not factor > 1:
        raise ValueError(f"factor must be a number > 1, got {factor!r}")
    return _relapses(np.asarray(curve, dtype=float), float(factor))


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
    if not isinstance(trials, (int, np.integer)) or trials <= 0:
        raise ValueError(f"trials must be a positive integer, got {trials!r}")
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
SITUATIONS: dict[str, tuple[float, float]] = {
    "B-1": (0.7, 0.6),
    "B-2": (0.0, 1.6),
    "B-3": (-0.7, 0.6),
}
"""Chaser B's position relative to the prey in the three situations of Fig. 6 (open choice 12).

A is 0.5 south of the prey.  The text says B's best moves are west, south and east and that
moving west from B-1 puts B north of the prey: B-1 is north-east inside the unit circle, B-2
north outside it, B-3 north-west inside it."""

A_OFFSET = (0.0, -0.5)
"""Chaser A's position relative to the prey in Fig. 6: 0.5 south"""

PAPER_DIRECTIONS: dict[str, float] = {"B-1": np.pi, "B-2": -np.pi / 2, "B-3": 0.0}
"""Direction (radians, east = 0, north = pi/2) of B's best move reported in §3.4"""


@dataclass
class QSnapshot:
    """Chaser B's Q over its action disc in one situation."""

    name: str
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
        return float(np.arctan2(self.action[1], self.action[0]))

    @property
    def direction_error(self) -> float:
        """Angle in radians between the greedy move and the paper's direction."""
        return direction_error(self.direction, PAPER_DIRECTIONS[self.name])


def direction_error(angle: float, target: float) -> float:
    """Smallest absolute angle between two directions, in [0, pi]."""
    return float(abs((angle - target + np.pi) % (2 * np.pi) - np.pi))


def situation_observation(offset_b, offset_a=A_OFFSET) -> np.ndarray:
    """Chaser B's observation (s^p, s^c) = (prey - B, A - B) for positions relative to the prey."""
    b = np.asarray(offset_b, dtype=float)
    a = np.asarray(offset_a, dtype=float)
    return np.concatenate([-b, a - b])


def q_snapshots(agent_b, resolution: int = 61,
                situations: dict[str, tuple[float, float]] | None = None) -> list[QSnapshot]:
    """Q of chaser B over its action disc in situations B-1, B-2, B-3 (Figs. 6-7)."""
    situations = SITUATIONS if situations is None else situations
    config = agent_b.config
    mesh = Mesh.from_config(config)
    grid = np.linspace(-config.max_move, config.max_move, resolution)
    xx, yy = np.meshgrid(grid, grid, indexing="ij")
    inside = xx ** 2 + yy ** 2 <= config.max_move ** 2
    out = []
    for name, offset in situations.items():
        obs = situation_observation(offset)
        q = np.full(xx.shape, np.nan)
        q[inside] = agent_b.q_values(obs, np.stack([xx[inside], yy[inside]], axis=-1))
        net = agent_b.net
        action, value, path = ngnet_mesh_search(
            (obs * config.input_scale)[None], net.centres[None], net.alphas[None],
            net.weights[None, :, 0], mesh, return_path=True)
        out.append(QSnapshot(name=name, prey=np.zeros(2), chaser_a=np.array(A_OFFSET),
                             chaser_b=np.array(offset, dtype=float), grid=grid, q=q,
                             action=action[0], value=float(value[0]),
                             path=[p[0] for p in path]))
    return out


# ---------------------------------------------------------------------------- result cache
def _cache_key(config: ChaseConfig, trials: int, n_episodes, seed: int) -> str:
    import hashlib

    from chasebook import __version__

    from pathlib import Path

    digest = hashlib.sha256(f"{config.to_json()}|{trials}|{n_episodes}|{seed}|{__version__}"
                            .encode())
    # the package's own source: any change to the algorithm invalidates cached runs
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cached_ablation(config: ChaseConfig, trials: int = 5, *, n_episodes: int | None = None,
                    seed: int = 0, cache_dir=None, workers: int | None = None,
                    progress: bool = False) -> AblationResult:
    """:func:`annealing_ablation`, stored under ``cache_dir`` and reused when asked again.

    The chapters of the book share trained chasers this way: the first chapter that needs an
    ablation computes it, later ones load it.  The key hashes the configuration, the budget,
    the seed, the package version and the package's source files; files are ordinary :func:`chasebook.io.save_result`
    outputs.  ``cache_dir=None`` disables the cache.
    """
    from pathlib import Path

    from chasebook.io import load_result, save_result

    if cache_dir is None:
        return annealing_ablation(config, trials, n_episodes=n_episodes, seed=seed,
                                  workers=workers, progress=progress)
    folder = Path(cache_dir) / f"ablation-{_cache_key(config, trials, n_episodes, seed)}"
    names = [f"{arm}_{k}.npz" for arm in ("annealed", "constant") for k in range(trials)]
    if folder.is_dir() and all((folder / n).is_file() for n in names):
        try:
            runs = [load_result(folder / n) for n in names]
            return AblationResult(config=config, annealed=runs[:trials],
                                  constant=runs[trials:])
        except ValueError:
            pass  # a damaged cache entry is recomputed
    result = annealing_ablation(config, trials, n_episodes=n_episodes, seed=seed,
                                workers=workers, progress=progress)
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(trials):
        save_result(folder / f"annealed_{k}.npz", result.annealed[k])
        save_result(folder / f"constant_{k}.npz", result.constant[k])
    return result


# ----------------------------------------------------------------------------- diagnostics
@dataclass
class Diagnostics:
    """What the networks of one trial look like at each snapshot (why it learns, or not)."""

    episodes: np.ndarray
    """episodes completed at each snapshot, (S,)"""
    approach_error: np.ndarray
    """median angle (degrees) between each chaser's greedy move and the direction to the prey,
    over random states, (S, 2); 90 is what a direction-blind policy gives"""
    weight_range: np.ndarray
    """min and max output weight w_i of each chaser, (S, 2, 2)"""
    sigma_range: np.ndarray
    """min and max sigma_i of each chaser (scaled input units), (S, 2, 2)"""
    unit_usage: np.ndarray
    """effective number of units (exp of the entropy of the mean activation over random
    inputs) of each chaser, (S, 2); M if every unit is used equally"""
    effective_step: np.ndarray
    """eta_t * rho in each episode, (E,)"""


def approach_errors(agents, states: int = 200, seed: int = 0) -> np.ndarray:
    """Median angle (degrees) between each chaser's greedy move and the direction to the prey."""
    rng = np.random.default_rng(seed)
    half = agents[0].config.world_size / 2
    obs = rng.uniform(-half, half, size=(states, 4))
    out = []
    for agent in agents:
        errors = []
        for o in obs:
            action, _ = agent.greedy(o)
            errors.append(direction_error(np.arctan2(action[1], action[0]),
                                          np.arctan2(o[1], o[0])))
        out.append(np.degrees(np.median(errors)))
    return np.array(out)


def diagnostics(result: TrainResult, states: int = 200, seed: int = 0) -> Diagnostics:
    """:class:`Diagnostics` of every snapshot of a training trial."""
    from chasebook.ngnet import activations

    rng = np.random.default_rng(seed)
    half = result.config.world_size / 2
    probe_obs = rng.uniform(-half, half, size=(states, 4)) * result.config.input_scale
    radius = np.sqrt(rng.random(states))
    angle = 2 * np.pi * rng.random(states)
    probe = np.concatenate([probe_obs, np.stack([radius * np.cos(angle),
                                                 radius * np.sin(angle)], -1)], -1)
    approach, weights, sigmas, usage = [], [], [], []
    for s in range(len(result.snapshot_episodes)):
        agents = result.agents(s)
        approach.append(approach_errors(agents, states, seed))
        weights.append([[a.net.weights.min(), a.net.weights.max()] for a in agents])
        sigmas.append([[a.net.sigmas.min(), a.net.sigmas.max()] for a in agents])
        use = []
        for a in agents:
            p = activations(probe, a.net.centres, a.net.alphas).mean(axis=0)
            p = p[p > 0]
            use.append(float(np.exp(-np.sum(p * np.log(p)))))
        usage.append(use)
    return Diagnostics(episodes=result.snapshot_episodes.copy(),
                       approach_error=np.array(approach), weight_range=np.array(weights),
                       sigma_range=np.array(sigmas), unit_usage=np.array(usage),
                       effective_step=result.eta * result.config.rho)
