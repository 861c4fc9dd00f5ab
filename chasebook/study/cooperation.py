"""Coordination that a capture does not force: the learned chasers against two independent
pursuers and against the heuristic chasers.

Every capture is two-sided by the reward rule of §3.2 of Tamakoshi & Ishii (2002): the capture
draw is made only in case 1, both chasers in the capture zone and on opposite sides of the prey
(:func:`chasebook.task.chase.reward_case`).  A high capture rate therefore shows nothing about how
the two chasers share the work.  This module measures what the rule leaves free, on greedy
evaluation episodes (:func:`chasebook.learning.evaluation.run_episodes`, the episodes of
:func:`chasebook.learning.evaluation.episode_generators`), for three kinds of pairs
(:data:`KINDS`):

* ``"learned"``: the trained pairs of a study (by default the ten committed trials of the
  headline configuration, :func:`chasebook.study.annealing.committed_agent_paths`), acting
  greedily;
* ``"independent pursuers"``: :func:`pursuit_policy`, each chaser straight at the prey at full
  speed, blind to the other: what two chasers do with no coordination at all;
* ``"heuristic"``: :func:`chasebook.heuristic_policy`, the hand-written two-sided attack.

Two measures per episode (:func:`episode_measures`), each a named choice below:

approach angle (primary, degrees, higher is more coordinated)
    The angle A-prey-B (:func:`chaser_angle`: the angle between the shortest torus offsets
    prey -> A and prey -> B; 180 opposite sides, 0 the same side), averaged over the last
    :data:`APPROACH_STEPS` positions of the episode, after the chasers' first move, at which
    *neither* chaser is in the capture zone.  The capture rule constrains only positions with
    both chasers in the zone, so it forces nothing here.  It is undefined (NaN, left out of the
    unit's mean) for an episode in which both chasers are in the zone after every move, as
    when both reach it with their first one: pairs that close in fast lose more episodes.
time to surround (secondary, steps, lower is more coordinated)
    Steps from the first position at which both chasers are within one move of the capture
    zone (:data:`SURROUND_MOVES`) to the end of the episode.  The rule fixes the configuration
    a capture needs, not how long a pair near the prey takes to reach it.

Uncertainty (:func:`cooperation_tables`): the unit is a trained trial for the learned pairs
and a block of as many episodes as one trial plays for the two baselines, which have no
training seed; unit ``u`` of every kind plays the same evaluation episodes.  Each kind's mean
over its units carries the interval of :func:`chasebook.study.stats.mean_interval`
(:data:`chasebook.study.stats.RECOMMENDED`); learned - independent pursuers and learned - heuristic
are compared by Welch's t (:data:`COMPARISON_METHOD`), Holm-adjusted as a family of two per
measure, each with a verdict word.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206. Welch, B. L. (1947). The
generalization of 'Student's' problem when several different population variances are involved.
*Biometrika* 34, 28-35.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from chasebook.base import detmath
from chasebook.base.checks import check_int, check_real, check_seed, check_type
from chasebook.base.config import ChaseConfig
from chasebook.learner.qlearning import QAgent
from chasebook.learning.evaluation import (MAX_EVAL_EPISODES, episode_generators, greedy_policy,
                                           run_episodes)
from chasebook.learning.io import load_agents
from chasebook.study.annealing import committed_agent_paths
from chasebook.study.stats import RECOMMENDED, holm, mean_interval, t_cdf, t_quantile
from chasebook.task.baselines import heuristic_policy
from chasebook.task.chase import CHASER_A, CHASER_B, PREY, minimal_image, vector_norm

__all__ = ["KINDS", "MEASURES", "PRIMARY", "HIGHER_IS_MORE_COORDINATED", "EVAL_EPISODES",
           "EVAL_SEED", "APPROACH_STEPS", "SURROUND_MOVES", "COMPARISON_METHOD", "LEVEL",
           "MEASURE_BOUNDS",
           "CooperationTables", "chaser_angle", "pursuit_policy", "episode_measures",
           "cooperation_tables"]

KINDS: tuple[str, str, str] = ("learned", "independent pursuers", "heuristic")
"""the kinds of chaser pairs compared; the first is compared with each of the other two"""

MEASURES: tuple[str, str] = ("approach_angle", "time_to_surround")
"""the coordination measures of an episode (:func:`episode_measures`), the primary first"""

PRIMARY = "approach_angle"
"""the measure whose family of comparisons carries the verdict; the secondary measure is its
own family of two, a second look at the same question"""

HIGHER_IS_MORE_COORDINATED: dict[str, bool] = {"approach_angle": True,
                                              "time_to_surround": False}
"""the direction of each measure: a wider angle seen from the prey, a shorter time from near
the prey to the end of the episode"""

MEASURE_BOUNDS: dict[str, str] = {"approach_angle": "angle", "time_to_surround": "steps",
                                  "mean_steps": "steps", "capture_rate": "rate"}
"""the range each per-unit value can take (degrees [0, 180], steps [0, max_steps], a rate
[0, 1]): the interval of a mean is clipped to it (:func:`chasebook.study.stats.mean_interval`)"""

EVAL_EPISODES = 200
"""evaluation episodes per unit: what one trained trial plays in the package's evaluation
(:func:`chasebook.evaluate`'s default and the committed tables' 200 fresh episodes per trial),
and so the size of a baseline's block"""

EVAL_SEED = 2002
"""evaluation seed, the package's default (:func:`chasebook.learning.evaluation.evaluate`)"""

APPROACH_STEPS = 5
"""positions (the last ones of the episode with neither chaser in the zone) that the approach
angle averages.  One window for every kind: a learned episode spends many more positions
outside the zone than a baseline one (it hovers there), so an average over all of them would
set the learned pairs' hovering against the baselines' brief run-in.  Five positions cover the
whole run-in of a chaser that starts at the mean distance of the 7 x 7 torus (2.7, under three
moves) and the end of a longer approach.  The comparison's verdict can depend on the window:
read it beside runs with other ``approach_steps`` of :func:`cooperation_tables`"""

SURROUND_MOVES = 1
"""'near the prey' for the time to surround: both chasers within ``capture_radius +
SURROUND_MOVES * max_move`` of the prey, so that either could enter the zone with its next
move: from there on a capture is one step away as far as distance goes, and what remains is
getting to opposite sides"""

COMPARISON_METHOD = "welch"
"""two-sample comparison of unit means: Welch's t (unequal variances), the interval
``d +- t_{df, (1+level)/2} se`` and the two-sided p-value from the same statistic, so the
verdict of the interval and of the test agree, and no resampling seed.  Chosen over a
percentile bootstrap of the difference of means, which undercovers skewed samples of ten
(:func:`chasebook.study.stats.coverage_simulation`, chapter *Reproduction notes*).  Like any t
method it takes the unit means as near normal: a baseline block's is a mean of many episodes, but
the learned trials' spread is training's, and one slow trial makes their sample skewed and the
interval approximate"""

LEVEL = 0.95
"""confidence level of every interval; the Holm-adjusted p-values are judged at 1 - LEVEL"""


class CooperationTables(NamedTuple):
    """What :func:`cooperation_tables` returns: four pandas DataFrames."""

    episodes: Any
    """one row per episode: ``kind``, ``unit``, ``episode`` (index in the evaluation seed's
    episodes), ``steps``, ``captured``, ``approach_angle``, ``approach_positions`` (how many
    positions the angle averages; 0 and a NaN angle if none), ``time_to_surround`` (NaN if the
    chasers were never both near the prey)"""
    units: Any
    """one row per unit: ``kind``, ``unit``, ``trial_seed`` (the learned trial's training seed,
    missing for a baseline block), ``first_episode``, ``episodes``, ``capture_rate``,
    ``mean_steps``, each measure's mean over the episodes where it is defined, and
    ``approach_episodes`` / ``surround_episodes``, how many those are"""
    summary: Any
    """one row per kind and measure (the two of :data:`MEASURES`, then ``mean_steps`` and
    ``capture_rate`` for context): ``n_units``, ``mean`` over the units, its interval ``low``,
    ``high``, ``method``, ``level``, ``episodes_per_unit``"""
    comparisons: Any
    """one row per measure and comparison (learned - each baseline): the difference of means
    ``mean``, its interval ``low``, ``high``, ``se``, ``df``, ``t``, ``p``, ``p_holm`` (Holm within
    the measure's family of two), ``family``, ``family_size``, ``primary``, ``verdict`` (from
    ``p_holm``) and ``verdict_unadjusted`` (from ``p``)"""


# ----------------------------------------------------------------------------------- geometry
def chaser_angle(positions: Any, world_size: float) -> np.ndarray:
    """The angle A-prey-B in degrees: between the shortest torus offsets prey -> A and prey -> B.

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]``.
    world_size : float
        Side ``L`` of the square world.

    Returns
    -------
    numpy.ndarray of float, batch shape ``(...)``
        ``atan2(|a x b|, a . b)`` in ``[0, 180]`` with ``a``, ``b`` the minimal images
        (:func:`chasebook.task.chase.minimal_image`) of ``A - prey`` and ``B - prey``: 180 when the
        chasers stand on opposite sides of the prey, 0 on the same side, whatever the seam of the
        torus between them (:func:`chasebook.base.detmath.atan2`: the same bits on every machine).
        NaN where a chaser stands on the prey (no direction).
    """
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim < 2 or p.shape[-2:] != (3, 2):
        raise ValueError(f"positions must have shape (..., 3, 2) with rows [prey, A, B], got "
                         f"shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("positions must be finite")
    world_size = check_real("world_size", world_size, 0, low_open=True)
    a = minimal_image(p[..., CHASER_A, :] - p[..., PREY, :], world_size)
    b = minimal_image(p[..., CHASER_B, :] - p[..., PREY, :], world_size)
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    angle = detmath.atan2(np.abs(cross), dot) * (180.0 / detmath.PI)
    defined = (vector_norm(a) > 0) & (vector_norm(b) > 0)
    return np.where(defined, angle, np.nan)


def pursuit_policy(observations: Any, config: ChaseConfig) -> np.ndarray:
    """Two independent pursuers: each chaser moves straight at the prey, ignoring the other.

    Each chaser's move is ``min(max_move, D) * (prey - self) / D`` from its own ``prey - self``
    (the first two entries of its observation), ``D`` its distance to the prey: full speed
    until the prey is within one move, then onto the prey rather than past it (a zero move on
    the prey itself).  The partner's position is never read.

    Parameters
    ----------
    observations : array_like, shape (..., 2, 4)
        Rows A, B of :func:`chasebook.task.chase.observations`.
    config : ChaseConfig
        Uses ``max_move``.

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
        Rows ``[a_A, a_B]``, each of length at most ``max_move``.
    """
    check_type("config", config, ChaseConfig)
    obs = np.asarray(observations, dtype=np.float64)
    if obs.ndim < 2 or obs.shape[-2:] != (2, 4):
        raise ValueError(f"observations must have shape (..., 2, 4) (rows A, B), got shape "
                         f"{obs.shape}")
    to_prey = obs[..., 0:2]
    length = vector_norm(to_prey)
    moving = length > 0
    scale = np.where(moving, np.minimum(config.max_move, length) / np.where(moving, length, 1.0),
                     0.0)
    return to_prey * scale[..., None]


# ------------------------------------------------------------------------------ the measures
def episode_measures(track: Any, steps: int, config: ChaseConfig,
                     approach_steps: int = APPROACH_STEPS) -> dict[str, float]:
    """The coordination measures of one episode.

    Parameters
    ----------
    track : array_like, shape (steps + 1, 3, 2)
        Positions ``[prey, A, B]`` at the start and after every step, as recorded by
        :func:`chasebook.learning.evaluation.run_episodes` (``record=True``); the last row of a
        captured episode is the capture's.
    steps : int
        Steps of the episode.
    config : ChaseConfig
        Uses ``world_size``, ``capture_radius`` and ``max_move``.
    approach_steps : int
        How many positions the approach angle averages (:data:`APPROACH_STEPS`).

    Returns
    -------
    dict
        ``approach_angle``: the mean :func:`chaser_angle` over the last ``approach_steps``
        rows ``track[1:]`` (positions the chasers' moves produced; the start is drawn, not
        chosen) with both distances to the prey at least ``capture_radius`` (neither chaser in
        the zone), NaN if there is none; ``approach_positions``: how many rows it averages;
        ``time_to_surround``: ``steps - t`` for the first row ``t < steps`` with both distances
        below ``capture_radius + SURROUND_MOVES * max_move``, NaN if there is none (an episode
        cut at ``max_steps`` counts up to the cap, as the package counts its steps).
    """
    check_type("config", config, ChaseConfig)
    steps = check_int("steps", steps, 1)
    approach_steps = check_int("approach_steps", approach_steps, 1)
    p = np.asarray(track, dtype=np.float64)
    if p.shape != (steps + 1, 3, 2):
        raise ValueError(f"track must have shape (steps + 1, 3, 2) = {(steps + 1, 3, 2)}, got "
                         f"shape {p.shape}")
    angle = chaser_angle(p, config.world_size)
    a = vector_norm(minimal_image(p[:, CHASER_A] - p[:, PREY], config.world_size))
    b = vector_norm(minimal_image(p[:, CHASER_B] - p[:, PREY], config.world_size))
    outside = (a >= config.capture_radius) & (b >= config.capture_radius)
    outside[0] = False
    window = angle[outside][-approach_steps:]
    near_distance = config.capture_radius + SURROUND_MOVES * config.max_move
    near = np.flatnonzero((a[:steps] < near_distance) & (b[:steps] < near_distance))
    return {"approach_angle": float(np.mean(window)) if window.size else math.nan,
            "approach_positions": int(window.size),
            "time_to_surround": float(steps - near[0]) if near.size else math.nan}


# ---------------------------------------------------------------------------------- the study
def _trials(trials: Any) -> tuple[list[tuple[QAgent, QAgent]], list[int | None], ChaseConfig]:
    """The pairs of agents, their training seeds (None if unknown) and their shared config."""
    if trials is None:
        trials = committed_agent_paths("headline")
    if isinstance(trials, (str, bytes, os.PathLike)) or not isinstance(trials, Sequence):
        raise TypeError(f"trials must be None (the committed headline trials) or a sequence of "
                         f"paths to saved agents or of (agent_A, agent_B) pairs, got "
                         f"{type(trials).__name__}")
    pairs, seeds = [], []
    for k, trial in enumerate(trials):
        if isinstance(trial, (str, os.PathLike)):
            pair, meta = load_agents(trial)
            seed = meta.get("seed")
            seeds.append(None if seed is None else int(seed))
        elif (isinstance(trial, Sequence) and len(trial) == 2
              and all(isinstance(agent, QAgent) for agent in trial)):
            pair = tuple(trial)
            seeds.append(None)
        else:
            raise ValueError(f"trials[{k}] must be a path to saved agents or a pair "
                             f"(agent_A, agent_B) of QAgent, got {type(trial).__name__}")
        if pair[0].config != pair[1].config:
            raise ValueError(f"trials[{k}]: agents A and B have different configurations")
        if pair[0].net.n_units != pair[1].net.n_units:
            raise ValueError(f"trials[{k}]: agents A and B must have the same number of units, "
                             f"got {pair[0].net.n_units} and {pair[1].net.n_units}")
        pairs.append(pair)
    if len(pairs) < 2:
        raise ValueError(f"trials must hold at least two trials (an interval needs two units), "
                         f"got {len(pairs)}")
    config = pairs[0][0].config
    for k, pair in enumerate(pairs[1:], start=1):
        if pair[0].config != config:
            raise ValueError(f"trials[{k}] has another configuration than trials[0]: every trial "
                             f"must come from the same configuration")
    return pairs, seeds, config


def _play(act, config: ChaseConfig, rngs) -> list[tuple[int, bool, np.ndarray]]:
    steps, captured, tracks = run_episodes(config, act, rngs, record=True)
    return list(zip(steps.tolist(), captured.tolist(), tracks))


def _episode_rows(kind: str, unit: int, first: int, played, config: ChaseConfig,
                  approach_steps: int) -> list[dict]:
    rows = []
    for k, (steps, captured, track) in enumerate(played):
        rows.append({"kind": kind, "unit": unit, "episode": first + k, "steps": int(steps),
                     "captured": bool(captured),
                     **episode_measures(track, steps, config, approach_steps)})
    return rows


def _bounds(measure: str, config: ChaseConfig) -> tuple[float, float]:
    return {"angle": (0.0, 180.0), "steps": (0.0, float(config.max_steps)),
            "rate": (0.0, 1.0)}[MEASURE_BOUNDS[measure]]


def _interval(values: np.ndarray, measure: str, config: ChaseConfig, level: float,
              n_boot: int, seed: int) -> tuple[float, float]:
    return mean_interval(values, RECOMMENDED, level, n_boot, seed, _bounds(measure, config))


def _welch(a: np.ndarray, b: np.ndarray, level: float) -> dict[str, float]:
    """Welch's two-sample comparison of mean(a) - mean(b): estimate, interval, se, df, t, p.

    Two samples without spread leave no error to estimate: the interval is the difference
    itself and p is 0 if it is not zero, 1 if it is."""
    d = float(np.mean(a) - np.mean(b))
    va, vb = float(np.var(a, ddof=1)) / a.size, float(np.var(b, ddof=1)) / b.size
    se = math.sqrt(va + vb)
    if se == 0.0:
        return {"mean": d, "low": d, "high": d, "se": 0.0, "df": math.nan,
                "t": math.copysign(math.inf, d) if d else 0.0, "p": 0.0 if d else 1.0}
    df = (va + vb) ** 2 / ((va * va / (a.size - 1) if va else 0.0)
                           + (vb * vb / (b.size - 1) if vb else 0.0))
    t = d / se
    half = t_quantile(0.5 + level / 2.0, df) * se
    return {"mean": d, "low": d - half, "high": d + half, "se": se, "df": float(df),
            "t": float(t), "p": float(min(1.0, 2.0 * t_cdf(-abs(t), df)))}


def _verdict(p: float, estimate: float, measure: str, other: str, alpha: float) -> str:
    if p > alpha or estimate == 0.0:
        return f"no clear difference from {other}"
    more = (estimate > 0) == HIGHER_IS_MORE_COORDINATED[measure]
    return f"{'more' if more else 'less'} coordinated than {other}"


def cooperation_tables(trials: Any = None, *, episodes: int = EVAL_EPISODES,
                       seed: int = EVAL_SEED, approach_steps: int = APPROACH_STEPS,
                       level: float = LEVEL, n_boot: int = 10_000,
                       interval_seed: int = 0) -> CooperationTables:
    """The coordination of the learned pairs against independent pursuers and the heuristic.

    Unit ``u`` (trial ``u`` of ``trials`` for ``"learned"``, block ``u`` for each baseline)
    plays the evaluation episodes ``u * episodes, ..., (u + 1) * episodes - 1`` of ``seed``
    (:func:`chasebook.learning.evaluation.episode_generators`; unit 0 plays the package's usual
    evaluation episodes 0, ..., episodes - 1): the units of every kind are independent samples
    of episodes, as many as there are trials, each of one trial's evaluation size, and the
    kinds meet the same start positions unit by unit.  The learned pairs act greedily
    (:func:`chasebook.learning.evaluation.greedy_policy`, the search of §3.3), on their own
    configuration, which the baselines play too.

    A unit's value of a measure is its mean over the episodes where the measure is defined;
    a kind's summary is the mean over its units with the
    :func:`chasebook.study.stats.mean_interval` of :data:`chasebook.study.stats.RECOMMENDED`
    (clipped to the measure's range); each comparison is Welch's t (:data:`COMPARISON_METHOD`) and
    each measure's two comparisons are one Holm family (:func:`chasebook.study.stats.holm`), judged
    at ``1 - level``.

    Parameters
    ----------
    trials : sequence, optional
        Paths to saved agents (:func:`chasebook.save_agents`) or ``(agent_A, agent_B)`` pairs of
        :class:`chasebook.QAgent`, at least two, all of one configuration; by default the
        committed trials of the headline configuration
        (:func:`chasebook.study.annealing.committed_agent_paths`).
    episodes : int
        Episodes per unit (:data:`EVAL_EPISODES`; a few make a quick run).
    seed : int
        Evaluation seed (:data:`EVAL_SEED`).
    approach_steps : int
        Positions the approach angle averages (:data:`APPROACH_STEPS`).
    level : float
        Confidence level of the intervals (:data:`LEVEL`).
    n_boot, interval_seed : int
        Resamples of the bootstrap-t intervals of the means, and the seed of their
        ``np.random.default_rng``.

    Returns
    -------
    CooperationTables
        ``(episodes, units, summary, comparisons)``, four DataFrames; the same ones for the
        same arguments.

    Raises
    ------
    ValueError
        Naming the argument: trials not paths or pairs of agents, fewer than two, or of
        different configurations; a count, seed or level out of range; or a kind with fewer
        than two units where a measure is defined (raise ``episodes``).
    """

    episodes = check_int("episodes", episodes, 1, MAX_EVAL_EPISODES,
                         reason="one random generator is kept per evaluation episode")
    check_seed(seed, "seed")
    check_seed(interval_seed, "interval_seed")
    approach_steps = check_int("approach_steps", approach_steps, 1)
    n_boot = check_int("n_boot", n_boot, 2)
    level = check_real("level", level, 0.0, 1.0, low_open=True, high_open=True)
    pairs, trial_seeds, config = _trials(trials)
    n_units = len(pairs)
    if n_units * episodes > MAX_EVAL_EPISODES:
        raise ValueError(f"episodes = {episodes} for {n_units} units is {n_units * episodes} "
                         f"evaluation episodes, more than {MAX_EVAL_EPISODES}")

    episode_table = _episode_table(pairs, config, seed, episodes, approach_steps)
    unit_table = _unit_table(episode_table, trial_seeds)
    values, summary_table = _summary_table(unit_table, config, level, n_boot, interval_seed,
                                           episodes)
    return CooperationTables(episode_table, unit_table, summary_table,
                             _comparison_table(values, level))


def _episode_table(pairs, config, seed: int, episodes: int, approach_steps: int):
    """One row per episode of every kind and unit (see :func:`cooperation_tables`)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    n_units = len(pairs)
    rows: list[dict] = []
    for kind in KINDS:
        rngs = episode_generators(seed, n_units * episodes)
        for u in range(n_units):
            block = rngs[u * episodes:(u + 1) * episodes]
            if kind == "learned":
                act = greedy_policy(pairs[u], config)
            elif kind == "independent pursuers":
                def act(obs, idx):
                    return pursuit_policy(obs, config)
            else:
                def act(obs, idx):
                    return heuristic_policy(obs, config)
            rows += _episode_rows(kind, u, u * episodes, _play(act, config, block), config,
                                  approach_steps)
    return pd.DataFrame(rows)


def _unit_table(episode_table, trial_seeds):
    """One row per unit: its means over the episodes where each measure is defined."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    units = []
    for (kind, u), group in episode_table.groupby(["kind", "unit"], sort=False):
        units.append({
            "kind": kind, "unit": int(u),
            "trial_seed": trial_seeds[u] if kind == "learned" else None,
            "first_episode": int(group["episode"].iloc[0]), "episodes": len(group),
            "capture_rate": float(group["captured"].mean()),
            "mean_steps": float(group["steps"].mean()),
            "approach_angle": float(group["approach_angle"].mean()),
            "approach_episodes": int(group["approach_angle"].notna().sum()),
            "time_to_surround": float(group["time_to_surround"].mean()),
            "surround_episodes": int(group["time_to_surround"].notna().sum())})
    unit_table = pd.DataFrame(units)
    unit_table["trial_seed"] = unit_table["trial_seed"].astype("Int64")
    return unit_table


def _summary_table(unit_table, config, level: float, n_boot: int, interval_seed: int,
                   episodes: int):
    """Each kind's mean of each measure with its interval; and the units' values by (kind,
    measure) for the comparisons."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    n_units = int((unit_table["kind"] == KINDS[0]).sum())
    values: dict[tuple[str, str], np.ndarray] = {}
    summary = []
    for kind in KINDS:
        of_kind = unit_table[unit_table["kind"] == kind]
        for measure in (*MEASURES, "mean_steps", "capture_rate"):
            v = of_kind[measure].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size < 2:
                raise ValueError(f"{kind}: only {v.size} of {n_units} units have a defined "
                                 f"{measure} (an interval needs two); raise episodes "
                                 f"(got {episodes})")
            values[kind, measure] = v
            low, high = _interval(v, measure, config, level, n_boot, interval_seed)
            summary.append({"kind": kind, "measure": measure, "n_units": int(v.size),
                            "mean": float(v.mean()), "low": low, "high": high,
                            "method": RECOMMENDED, "level": level,
                            "episodes_per_unit": episodes})
    return values, pd.DataFrame(summary)


def _comparison_table(values, level: float):
    """The learned pairs against each baseline, per measure: Welch's t, Holm within the
    measure's family."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    comparisons = []
    alpha = 1.0 - level
    for measure in MEASURES:
        family = [(other, _welch(values[KINDS[0], measure], values[other, measure], level))
                  for other in KINDS[1:]]
        adjusted = holm([r["p"] for _, r in family])
        for (other, r), p_holm in zip(family, adjusted):
            comparisons.append({
                "measure": measure, "comparison": f"{KINDS[0]} - {other}", **r,
                "p_holm": float(p_holm), "family": f"cooperation: {measure}",
                "family_size": len(family), "primary": measure == PRIMARY,
                "method": COMPARISON_METHOD,
                "verdict": _verdict(float(p_holm), r["mean"], measure, other, alpha),
                "verdict_unadjusted": _verdict(r["p"], r["mean"], measure, other, alpha)})
    return pd.DataFrame(comparisons)

