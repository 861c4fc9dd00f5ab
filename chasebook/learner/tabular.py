"""Tabular Q-learning on a small discrete pursuit grid: eq. (1) before any function approximator.

Tamakoshi & Ishii (2002) extend a *discrete* multiagent chase, the hunter-prey grid of Tan
(1993), to a continuous world.  This module is that discrete starting point, small enough to
learn in a few seconds:

* :class:`GridPursuit` -- two hunters and one prey on an ``size x size`` torus of cells, with the
  moves {stay, N, S, E, W} and a Gymnasium-like ``reset(seed, options)`` / ``step(actions)``
  API (from :mod:`chasebook.task.grid_pursuit`);
* :func:`q_update` -- eq. (1) of Tamakoshi & Ishii (2002) for one table entry, a pure function;
* :class:`TabularQ` -- an independent epsilon-greedy tabular Q-learner for one hunter;
* :func:`train_tabular` -- the training loop, returning a :class:`TabularResult`;
* :func:`evaluate_policy` and :func:`greedy_episode` -- run learned (or random) hunters;
* :func:`continuous_table_size` -- how many entries a table would need for the *continuous*
  chase of the paper at a given resolution, the reason the paper turns to a function
  approximator (§2.2: "the number of possible state-action pairs is infinite").

The grid itself (:class:`GridPursuit`, its rules and :func:`state_index`) lives in
:mod:`chasebook.task.grid_pursuit`; its names are re-exported here, beside the learner.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.  Eq. (1), §2.2, §3.1-3.2.

Tan, M. (1993). Multi-agent reinforcement learning: independent vs. cooperative agents.
*Proceedings of the 10th International Conference on Machine Learning*, 330-337.

Watkins, C. J. C. H. & Dayan, P. (1992). Q-learning. *Machine Learning* 8(3/4), 279-292.

Sutton, R. S. & Barto, A. G. (2018). *Reinforcement learning: an introduction*, 2nd ed., §6.5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from chasebook.base.checks import (Rule, check_bool, check_int, check_real, check_seed, check_type,
                                   progress_bar)
from chasebook.base.config import check_fields, ruled
from chasebook.base.detmath import geometric_term
from chasebook.task.grid_pursuit import (ACTIONS, CAPTURE_RULES, MOVES, PREY_RULES, GridPursuit,
                                         state_index)

__all__ = [
    "ACTIONS",
    "MOVES",
    "TabularConfig",
    "GridPursuit",
    "state_index",
    "q_update",
    "TabularQ",
    "TabularResult",
    "train_tabular",
    "evaluate_policy",
    "EpisodeTrace",
    "greedy_episode",
    "ContinuousTableSize",
    "continuous_table_size",
]

# ------------------------------------------------------------------------------ configuration
_FINITE = Rule("real")
_UNIT = Rule("real", 0.0, 1.0)


@dataclass(frozen=True)
class TabularConfig:
    """Parameters of the grid pursuit and of the two tabular Q-learners.

    Every field is validated on construction by the :class:`~chasebook.base.checks.Rule` in
    its field's metadata: a value of the wrong type raises ``TypeError``, a wrong value
    ``ValueError``, both naming the field.  The rules these fields select are described in the
    module docstring.
    """

    size: int = ruled(5, Rule("integer", 3))
    """side of the square torus of cells.  5 x 5 keeps the table at 5**4 states x 5 actions =
    3125 entries per hunter, small enough to learn in a few seconds"""
    capture: str = ruled("opposite", Rule("choice", choices=CAPTURE_RULES))
    """capture rule: 'opposite' (both hunters next to the prey on opposite sides, the grid
    version of the paper's case 1) or 'adjacent' (both next to the prey, anywhere)"""
    prey: str = ruled("random", Rule("choice", choices=PREY_RULES))
    """prey rule: 'random' (uniform over the five moves) or 'evasive' (uniform over the moves
    that approach neither hunter, the grid version of the paper's prey)"""
    max_steps: int = ruled(500, Rule("integer", 1))
    """rounds after which an episode is truncated.  Random hunters need about 150 rounds on
    average on the 5 x 5 torus (with a long tail); learned ones fewer than 10"""
    step_reward: float = ruled(-0.1, _FINITE)
    """reward to both hunters for each round without a capture"""
    capture_reward: float = ruled(1.0, _FINITE)
    """reward to both hunters for the capturing round, which ends the episode (paper §3.2:
    1.0)"""
    eta: float = ruled(0.1, _UNIT)
    """learning coefficient eta_0 of eq. 1 (paper §3.4: 0.1)"""
    eta_decay: float = ruled(1.0, Rule("real", 0.0, 1.0, low_open=True))
    """annealing eta_t = eta * eta_decay**t, t the episode (paper §2.4).  1.0, no annealing,
    is our default: a table learns each entry separately, and with the paper's 0.996 eta_t is
    below 0.002 after 1000 episodes, which all but freezes entries first visited late.  The
    paper anneals to steady a function approximator; the chapter's exercises try it here"""
    beta: float = ruled(0.9, _UNIT)
    """discount factor beta of eq. 1 (paper §3.4: 0.9)"""
    epsilon: float = ruled(0.1, _UNIT)
    """probability that a hunter takes a uniformly random move instead of its greedy one
    (epsilon-greedy exploration; the paper's continuous chasers explore only through their
    action noise)"""
    initial_q: float = ruled(0.0, _FINITE)
    """initial value of every table entry.  0 is optimistic against the step reward -0.1, so
    untried moves look better than tried ones and greedy hunters explore"""

    def __post_init__(self) -> None:
        # every field by the rule in its metadata; the values are kept as given
        check_fields(self, normalise=False)

    @property
    def n_states(self) -> int:
        """Number of distinct observations, ``size**4``."""
        return self.size ** 4

    @property
    def table_size(self) -> int:
        """Entries of one hunter's Q-table, ``size**4 * len(ACTIONS)``."""
        return self.n_states * len(ACTIONS)

    def learning_rate(self, episode: int) -> float:
        """eta_t for episode ``episode`` (counted from 0): ``eta * eta_decay**episode`` as the
        recursion eta_t = eta_decay eta_{t-1} (:func:`chasebook.base.detmath.geometric_term`)."""
        return geometric_term(self.eta, self.eta_decay, int(episode))

    def make_env(self) -> "GridPursuit":
        """A :class:`GridPursuit` with this configuration's task fields."""
        return GridPursuit(self.size, capture=self.capture, prey=self.prey,
                           max_steps=self.max_steps, step_reward=self.step_reward,
                           capture_reward=self.capture_reward)


def _config(config: TabularConfig | None) -> TabularConfig:
    if config is None:
        return TabularConfig()
    return check_type("config", config, TabularConfig, "a TabularConfig or None")


# ------------------------------------------------------------------------------ eq. (1)
def q_update(table: np.ndarray, s: int, a: int, r: float, s_next: int, done: bool,
             eta: float, beta: float) -> float:
    """New value of one table entry Q(s, a) by eq. (1) of Tamakoshi & Ishii (2002).

    After the transition s --a--> s' with reward r,

    ``Q(s, a) <- (1 - eta) Q(s, a) + eta (r + beta max_a' Q(s', a'))``,

    the Q-learning rule of Watkins & Dayan (1992).  The paper prints eta in the first term and
    eta_t in the second; we use the same eta (= eta_t, the current learning coefficient) in both,
    so the new value is a convex combination of the old value and the target.  At a terminal
    step (``done``, the capture) there is no s' to bootstrap from and the target is r alone.

    The function is pure: it returns the new value and leaves ``table`` unchanged; the caller
    stores it, ``table[s, a] = q_update(table, s, a, r, s_next, done, eta, beta)``.

    Parameters
    ----------
    table : ndarray, shape (n_states, n_actions)
        Q-values, ``table[s, a]``.
    s, a : int
        State and action of the transition.
    r : float
        Reward received on arriving in ``s_next``.
    s_next : int
        Next state s' (ignored when ``done``).
    done : bool
        True if s' is terminal.
    eta : float in [0, 1]
        Learning coefficient eta_t.
    beta : float in [0, 1]
        Discount factor beta.

    Returns
    -------
    float
        The updated Q(s, a).

    References
    ----------
    Eq. (1) of Tamakoshi & Ishii (2002); Watkins & Dayan (1992); Sutton & Barto (2018), eq. 6.8.
    """
    if not 0.0 <= eta <= 1.0:
        raise ValueError(f"eta must lie in [0, 1], got {eta!r}")
    if not 0.0 <= beta <= 1.0:
        raise ValueError(f"beta must lie in [0, 1], got {beta!r}")
    if table.ndim != 2:
        raise ValueError(f"table must be 2-D (n_states, n_actions), got shape {table.shape}")
    target = r if done else r + beta * table[s_next].max()
    return (1.0 - eta) * table[s, a] + eta * target


# ------------------------------------------------------------------------------ the learner
class TabularQ:
    """One independent tabular Q-learner with epsilon-greedy exploration.

    Each hunter owns one (Tan, 1993: "independent agents"); it treats the other hunter as part
    of the environment.

    Parameters
    ----------
    n_states, n_actions : int
        Shape of the table.
    epsilon : float in [0, 1], default 0.1
        Probability of a uniformly random action in :meth:`act`.
    initial_q : float, default 0.0
        Initial value of every entry.
    rng : numpy.random.Generator, int or None
        Source of exploration and tie-breaking randomness (``np.random.default_rng(rng)``).

    Attributes
    ----------
    table : ndarray of float, shape (n_states, n_actions)
    visits : ndarray of int, shape (n_states, n_actions)
        How often each entry has been updated.
    """

    def __init__(self, n_states: int, n_actions: int = len(ACTIONS), *, epsilon: float = 0.1,
                 initial_q: float = 0.0,
                 rng: np.random.Generator | int | None = None) -> None:
        n_states = check_int("n_states", n_states, 1)
        n_actions = check_int("n_actions", n_actions, 1)
        self.epsilon = check_real("epsilon", epsilon, 0.0, 1.0)
        initial_q = check_real("initial_q", initial_q)
        if rng is not None and not isinstance(rng, np.random.Generator):
            check_seed(rng, "rng", allow_none=True)
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.table = np.full((n_states, n_actions), initial_q, dtype=float)
        self.visits = np.zeros((n_states, n_actions), dtype=np.int64)

    def greedy(self, s: int) -> int:
        """argmax_a Q(s, a), ties broken uniformly at random."""
        q = self.table[s].tolist()  # plain floats: faster than NumPy on five numbers
        top = max(q)
        best = [a for a, value in enumerate(q) if value == top]
        if len(best) == 1:
            return best[0]
        return best[int(self.rng.random() * len(best))]

    def act(self, s: int, epsilon: float | None = None) -> int:
        """Epsilon-greedy action in state ``s`` (``epsilon`` overrides the learner's own)."""
        eps = self.epsilon if epsilon is None else epsilon
        if eps > 0.0 and self.rng.random() < eps:
            return int(self.rng.random() * self.table.shape[1])
        return self.greedy(s)

    def update(self, s: int, a: int, r: float, s_next: int, done: bool, eta: float,
               beta: float) -> float:
        """Apply :func:`q_update` to ``table[s, a]`` in place; return the new value."""
        value = q_update(self.table, s, a, r, s_next, done, eta, beta)
        self.table[s, a] = value
        self.visits[s, a] += 1
        return value


# ------------------------------------------------------------------------------ training
@dataclass
class TabularResult:
    """What :func:`train_tabular` returns: plain arrays plus the configuration.

    Attributes
    ----------
    steps : ndarray of int, shape (n_episodes,)
        Rounds played in each training episode (``max_steps`` if it was truncated).
    captured : ndarray of bool, shape (n_episodes,)
        Whether each episode ended in a capture.
    tables : ndarray of float, shape (2, n_states, n_actions)
        Final Q-tables of hunter A and hunter B.
    visits : ndarray of int, shape (2, n_states, n_actions)
        Update count of every entry.
    table_size : int
        Entries in one hunter's table, ``n_states * n_actions``.
    config : TabularConfig
    seed : int
    """

    steps: np.ndarray
    captured: np.ndarray
    tables: np.ndarray
    visits: np.ndarray
    table_size: int
    config: TabularConfig = field(repr=False)
    seed: int = 0

    @property
    def n_episodes(self) -> int:
        return int(len(self.steps))

    @property
    def visited_fraction(self) -> float:
        """Fraction of one hunter's table entries updated at least once (mean of A and B)."""
        return float((self.visits > 0).mean())

    def head_tail_means(self, fraction: float = 0.1) -> tuple[float, float]:
        """Mean steps of the first and of the last ``fraction`` of the episodes."""
        check_real("fraction", fraction, 0.0, 1.0, low_open=True)
        k = max(1, int(round(fraction * self.n_episodes)))
        return float(self.steps[:k].mean()), float(self.steps[-k:].mean())


def _rngs(seed: int, n: int) -> list[np.random.Generator]:
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]


def train_tabular(config: TabularConfig | None = None, *, seed: int = 0,
                  n_episodes: int = 3000, progress: bool = False) -> TabularResult:
    """Train two independent tabular Q-learners on :class:`GridPursuit`.

    Every round, each hunter picks an epsilon-greedy move from its own table; after the round
    each applies eq. (1) (:func:`q_update`) to its own entry Q(s, a) with s' its new
    observation.  A capture is terminal (target r alone); a truncation at ``max_steps``
    bootstraps.  eta_t follows ``config.learning_rate(episode)``.

    Parameters
    ----------
    config : TabularConfig, optional
        Task and learning parameters (default ``TabularConfig()``).
    seed : int, default 0
        Seeds the environment and both learners (through ``np.random.SeedSequence``); the same
        seed gives the same result.
    n_episodes : int, default 3000
        Training episodes.
    progress : bool, default False
        Show a ``tqdm`` progress bar (the ``progress`` extra).

    Returns
    -------
    TabularResult

    References
    ----------
    Eq. (1) of Tamakoshi & Ishii (2002); Watkins & Dayan (1992); Tan (1993).
    """
    config = _config(config)
    check_seed(seed)
    n_episodes = check_int("n_episodes", n_episodes, 1)
    check_bool("progress", progress)

    env = config.make_env()
    env_rng, rng_a, rng_b = _rngs(seed, 3)
    hunters = [TabularQ(env.n_states, env.n_actions, epsilon=config.epsilon,
                        initial_q=config.initial_q, rng=r) for r in (rng_a, rng_b)]
    env.np_random = env_rng  # the env draws from its own spawned stream
    steps = np.zeros(n_episodes, dtype=np.int64)
    captured = np.zeros(n_episodes, dtype=bool)
    beta = config.beta

    bar = progress_bar(n_episodes, progress, "tabular Q")
    for episode in range(n_episodes):
        eta = config.learning_rate(episode)
        env.reset()
        states = env.state_indices()
        rounds = 0
        while True:
            actions = [hunter.act(s) for hunter, s in zip(hunters, states)]
            reward, terminated, truncated = env.play_round(*actions)  # = env.step, no arrays
            next_states = env.state_indices()
            for hunter, s, a, s_next in zip(hunters, states, actions, next_states):
                hunter.update(s, a, reward, s_next, terminated, eta, beta)
            states = next_states
            rounds += 1
            if terminated or truncated:
                break
        steps[episode] = rounds
        captured[episode] = terminated
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()

    return TabularResult(steps=steps, captured=captured,
                         tables=np.stack([h.table for h in hunters]),
                         visits=np.stack([h.visits for h in hunters]),
                         table_size=config.table_size, config=config, seed=int(seed))


# ------------------------------------------------------------------------------ evaluation
def _check_tables(tables: Any, config: TabularConfig) -> np.ndarray | None:
    if tables is None:
        return None
    tables = np.asarray(tables, dtype=float)
    expected = (2, config.n_states, len(ACTIONS))
    if tables.shape != expected:
        raise ValueError(f"tables must have shape {expected} for size {config.size}, "
                         f"got {tables.shape}")
    return tables


def _hunters_for(tables: np.ndarray | None, config: TabularConfig, epsilon: float,
                 rngs: list[np.random.Generator]) -> list[TabularQ]:
    hunters = []
    for i, rng in enumerate(rngs):
        hunter = TabularQ(config.n_states, len(ACTIONS), epsilon=epsilon, rng=rng)
        if tables is not None:
            hunter.table[:] = tables[i]
        hunters.append(hunter)
    return hunters


def evaluate_policy(tables: np.ndarray | None, config: TabularConfig | None = None, *,
                    seed: int = 0, n_episodes: int = 200,
                    epsilon: float = 0.0) -> np.ndarray:
    """Steps to capture of fixed (not learning) hunters over ``n_episodes`` fresh episodes.

    Parameters
    ----------
    tables : ndarray, shape (2, n_states, n_actions), or None
        The hunters' Q-tables (e.g. ``TabularResult.tables``).  ``None`` means hunters that
        move uniformly at random (the 'before learning' baseline).
    config : TabularConfig, optional
    seed : int, default 0
    n_episodes : int, default 200
    epsilon : float in [0, 1], default 0.0
        Exploration while evaluating (0: greedy, ties broken at random).

    Returns
    -------
    ndarray of int, shape (n_episodes,)
        Rounds per episode (``max_steps`` for a truncated one).
    """
    config = _config(config)
    tables = _check_tables(tables, config)
    check_seed(seed)
    n_episodes = check_int("n_episodes", n_episodes, 1)
    epsilon = 1.0 if tables is None else check_real("epsilon", epsilon, 0.0, 1.0)
    env = config.make_env()
    env_rng, rng_a, rng_b = _rngs(seed, 3)
    env.np_random = env_rng
    hunters = _hunters_for(tables, config, epsilon, [rng_a, rng_b])
    steps = np.zeros(n_episodes, dtype=np.int64)
    for episode in range(n_episodes):
        env.reset()
        rounds = 0
        while True:
            actions = [h.act(s) for h, s in zip(hunters, env.state_indices())]
            _, terminated, truncated = env.play_round(*actions)
            rounds += 1
            if terminated or truncated:
                break
        steps[episode] = rounds
    return steps


@dataclass
class EpisodeTrace:
    """One episode played by fixed hunters (see :func:`greedy_episode`).

    Attributes
    ----------
    positions : ndarray of int, shape (steps + 1, 3, 2)
        Cells of hunter A, hunter B and the prey at the start and after every round.
    actions : ndarray of int, shape (steps, 2)
        The hunters' action indices.
    captured : bool
    size : int
        Side of the torus.
    """

    positions: np.ndarray
    actions: np.ndarray
    captured: bool
    size: int

    @property
    def steps(self) -> int:
        return int(len(self.actions))


def greedy_episode(tables: np.ndarray | None, config: TabularConfig | None = None, *,
                   seed: int = 0, epsilon: float = 0.0) -> EpisodeTrace:
    """Play one episode with fixed hunters (greedy by default) and record every position.

    Parameters are those of :func:`evaluate_policy` (one episode).
    """
    config = _config(config)
    tables = _check_tables(tables, config)
    check_seed(seed)
    epsilon = 1.0 if tables is None else check_real("epsilon", epsilon, 0.0, 1.0)
    env = config.make_env()
    env_rng, rng_a, rng_b = _rngs(seed, 3)
    env.np_random = env_rng
    hunters = _hunters_for(tables, config, epsilon, [rng_a, rng_b])
    _, info = env.reset()
    positions, actions = [info["positions"]], []
    while True:
        acts = [h.act(s) for h, s in zip(hunters, env.state_indices())]
        _, _, terminated, truncated, info = env.step(acts)
        positions.append(info["positions"])
        actions.append(acts)
        if terminated or truncated:
            break
    return EpisodeTrace(positions=np.array(positions), actions=np.array(actions, dtype=int),
                        captured=bool(terminated), size=config.size)


# ------------------------------------------------------------------------------ table sizes
@dataclass(frozen=True)
class ContinuousTableSize:
    """Size of a Q-table for the continuous chase discretised at cell size ``h``.

    Attributes
    ----------
    cell_size : float
        The resolution h, the same for positions and actions.
    bins_per_axis : int
        Cells per relative-position coordinate, ``ceil(world_size / h)``.
    state_dims : int
        Dimensions of the state (4: prey and other chaser, two coordinates each).
    n_states : int
        ``bins_per_axis ** state_dims``.
    n_actions : int
        Points of the lattice ``h Z^2`` inside the action disc ``|a| <= max_move``.
    n_entries : int
        ``n_states * n_actions``, the entries of one chaser's table.
    """

    cell_size: float
    bins_per_axis: int
    state_dims: int
    n_states: int
    n_actions: int
    n_entries: int

    @property
    def bytes_float64(self) -> int:
        """Memory of one table of 8-byte floats."""
        return 8 * self.n_entries


def _disc_lattice_points(radius: float, h: float) -> int:
    """Points (i h, j h), i and j integers, with (i h)^2 + (j h)^2 <= radius^2."""
    tol = 1e-9
    reach = radius / h
    k = math.floor(reach + tol)
    count = 0
    for i in range(-k, k + 1):
        rest = reach * reach - i * i
        count += 2 * math.floor(math.sqrt(max(rest, 0.0)) + tol) + 1
    return count


def continuous_table_size(cell_size: float, *, world_size: float = 7.0,
                          max_move: float = 1.0, state_dims: int = 4) -> ContinuousTableSize:
    """How many entries a Q-table needs for the continuous chase at resolution ``cell_size``.

    The chase of Tamakoshi & Ishii (2002, §3.1) has a 4-D state (relative positions of the prey
    and of the other chaser on a ``world_size`` torus, each coordinate spanning an interval of
    length ``world_size``) and a 2-D action in the disc ``|a| <= max_move``.  Cut every state
    coordinate into cells of side h and keep as actions the points of the lattice ``h Z^2``
    inside the disc: the table has ``ceil(L / h)**4`` rows and one column per lattice point.
    At h = 1 on the 7 x 7 world this is exactly the grid pursuit on a 7 x 7 torus with the five
    moves {stay, N, S, E, W}; halving h multiplies the rows by 16 and the columns by about 4.
    The update of eq. (1) touches one entry at a time, which is why §2.2 of the paper calls a
    table over a continuous state-action space "computationally intractable".

    Parameters
    ----------
    cell_size : float
        Resolution h (> 0, at most ``world_size``).
    world_size : float, default 7.0
        Side of the torus (paper §3.4: 7 x 7).
    max_move : float, default 1.0
        Radius of the action disc (paper §3.1: a unit circle).
    state_dims : int, default 4
        Relative-position coordinates in the state.

    Returns
    -------
    ContinuousTableSize
    """
    check_real("world_size", world_size, 0.0, low_open=True)
    check_real("max_move", max_move, 0.0, low_open=True)
    check_real("cell_size", cell_size, 0.0, world_size, low_open=True,
               reason=f"at most world_size={world_size}")
    if max_move / cell_size > 1e6:
        raise ValueError(f"cell_size={cell_size!r} is too fine to count the action lattice "
                         f"(more than 1e6 points per axis)")
    state_dims = check_int("state_dims", state_dims, 1)
    h = float(cell_size)
    bins = math.ceil(world_size / h - 1e-9)
    n_states = bins ** state_dims
    n_actions = _disc_lattice_points(float(max_move), h)
    return ContinuousTableSize(cell_size=h, bins_per_axis=bins, state_dims=state_dims,
                               n_states=n_states, n_actions=n_actions,
                               n_entries=n_states * n_actions)
