"""Fig. 7 of Tamakoshi & Ishii (2002) checked against the right baselines.

§3.4 reports, for each of the situations B-1..B-3 of Fig. 6 (:mod:`chasebook.task.situations`), the
direction of chaser B's best move (west, south, east), and Fig. 7 shows B's Q over its action
disc there.  :func:`chasebook.study.annealing.fig7_counts` counts the trials whose greedy move lies
within +-45 degrees of the paper's direction and compares the count with a random direction (25 %).
That null cannot tell flanking from heading for the prey: pure pursuit, the move straight at
the prey, lies 40.6, 0 and 40.6 degrees from the paper's directions in B-1, B-2 and B-3, inside
every +-45 degree window.  This module asks the two questions the random null leaves open:

* is the greedy move the true maximum of Q?  The §3.3 mesh search (:meth:`QAgent.search
  <chasebook.learner.qlearning.QAgent.search>`) is compared with a dense polar grid of the disc
  refined around its best point (:func:`dense_greedy`); a *miss* is a dense maximum above the
  mesh's value by more than :data:`MISS_TOLERANCE` (:func:`fig7_mesh_misses`);
* is the greedy move closer to the paper's direction than pursuit is?  Per trial the paired
  difference (error to pursuit - error to the paper, degrees) is positive when the move leans to
  the paper's side of the line to the prey; its mean, interval and exact sign-flip p are
  Holm-adjusted within the situations where pursuit and the paper differ
  (:func:`fig7_against_pursuit`).  In B-2 the paper's direction *is* pursuit: the difference is
  zero in every trial by construction, so B-2 stands outside the family and says so.

Everything is deterministic: the grids are fixed, the bootstrap of the intervals draws from
``np.random.default_rng(seed)`` (``seed = 0``) and the sign-flip test is exact at ten trials.
The per-trial table is :func:`fig7_table`; the hand-made baselines' own directions are
:func:`pursuit_directions`, :func:`heuristic_directions` and :func:`baseline_directions`.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206 (§3.4, Figs. 6-7).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from chasebook.base import detmath
from chasebook.base.checks import check_choice, check_int, check_real, check_type
from chasebook.base.config import ChaseConfig
from chasebook.learner.qlearning import QAgent
from chasebook.learning.io import load_agents
from chasebook.study.annealing import FIG7_WITHIN, committed_agent_paths
from chasebook.study.stats import (RECOMMENDED, clopper_pearson_interval, holm_table,
                                   mean_interval, sign_flip_test, wilson_interval)
from chasebook.task.baselines import heuristic_policy
from chasebook.task.chase import vector_norm
from chasebook.task.situations import (A_OFFSET, PAPER_DIRECTIONS, SITUATIONS, direction_error,
                                       situation_observation)

__all__ = [
    "DENSE_POINTS", "REFINE_STAGES", "REFINE_POINTS", "MISS_TOLERANCE", "HOLM_LEVEL",
    "VERDICTS", "DenseGreedy", "pursuit_directions", "heuristic_directions",
    "baseline_directions", "dense_disc", "dense_greedy", "committed_agents_b", "fig7_table",
    "fig7_against_pursuit", "fig7_mesh_misses",
]

DENSE_POINTS = 101
"""Rings of the dense polar grid from the centre to the rim (both included): spacing
``max_move / 100`` = 0.01 along the radius and at most that along every ring, about 31 700
candidates on the unit disc, against 4 x 69 of the §3.3 mesh.  The committed networks' units
are about 0.5 wide (sigma in 0.47..0.63), so no maximum of Q hides between grid points."""

REFINE_STAGES = 2
"""Zooms of the dense search around its best point, each ten times finer than the last (final
spacing a hundredth of the grid's: 1e-4 at :data:`DENSE_POINTS`)."""

REFINE_POINTS = 21
"""Radii and angles of one zoom: a 21 x 21 polar patch over +-1 spacing of the previous stage
(radius clipped to the disc, the rim kept as a candidate)."""

MISS_TOLERANCE = 1e-3
"""The mesh search *misses* the maximum where the dense maximum exceeds the Q of the mesh's
action by more than this, in absolute units of Q.  Over the committed headline agents' discs
Q spans 0.07 to 1.5 (column ``q_range`` of :func:`fig7_table`), so 1e-3 is at most 1.5 % of
a disc's range (0.07 % at the widest): far above rounding and above what the dense search's
own resolution changes (1.5e-8 from 101 to 201 rings), below any difference a heat map of
Fig. 7 would show."""

HOLM_LEVEL = 0.05
"""Family-wise error rate of the Holm-adjusted verdicts of :func:`fig7_against_pursuit`."""

VERDICTS = ("towards the paper's side, beyond pursuit", "no clearer than pursuit",
            "indistinguishable from pursuit by construction")
"""The verdicts of :func:`fig7_against_pursuit`: a Holm-significant positive mean difference;
anything else in the family (no significant difference, or a significant lean to pursuit,
whose sign the mean shows); a situation where pursuit is the paper's direction."""

_SAME_DIRECTION = 1e-9
"""radians: pursuit and the paper's direction closer than this are the same direction"""

_CHUNK = 4096
"""actions per call of the network (bounds the (K, M, 6) temporary to a few MB)"""


class DenseGreedy(NamedTuple):
    """Chaser B's greedy move in one Fig. 6 situation by the dense grid and by the mesh."""

    situation: str
    action: np.ndarray
    """the dense maximum's action, (2,)"""
    value: float
    """Q at :attr:`action`"""
    direction: float
    """radians, east = 0, north = pi / 2"""
    mesh_action: np.ndarray
    """the §3.3 mesh search's action (:meth:`chasebook.learner.qlearning.QAgent.search`), (2,)"""
    mesh_value: float
    """Q at :attr:`mesh_action`, evaluated by the same network call as :attr:`value`"""
    mesh_direction: float
    q_range: float
    """max - min of Q over the dense grid (the scale of :data:`MISS_TOLERANCE`)"""
    candidates: int
    """actions evaluated by the dense search (grid and zooms)"""
    spacing: float
    """the dense grid's spacing, ``max_move / (points - 1)``"""


# ---------------------------------------------------------------------------- baselines
def _situation(situation) -> str:
    return check_choice("situation", situation, tuple(SITUATIONS))
    return situation


def _angle(v) -> float:
    return float(detmath.atan2(v[1], v[0]))


def pursuit_directions() -> dict[str, float]:
    """Direction (radians) from B straight at the prey in each Fig. 6 situation: the move of
    pure pursuit.  B-1 -139.4 degrees (40.6 from the paper's west), B-2 -90 (the paper's
    south exactly), B-3 -40.6 (40.6 from the paper's east)."""
    return {name: _angle(-np.asarray(offset, dtype=float))
            for name, offset in SITUATIONS.items()}


def heuristic_directions(config: ChaseConfig | None = None) -> dict[str, float]:
    """Direction (radians) of chaser B's move by :func:`chasebook.task.baselines.heuristic_policy`
    in each Fig. 6 situation: B heads for the point ``near`` (0.3) beyond the prey on the far
    side from A, so -156.8, -90 and -23.2 degrees in B-1..B-3.

    The policy takes both chasers' observations, rows A and B of an array (2, 4); A's is
    (prey - A, B - A) and B's (prey - B, A - B), both from
    :func:`chasebook.task.situations.situation_observation`.  ``config`` (``ChaseConfig()`` if
    omitted) gives ``max_move`` and ``world_size``, which change the length of the move, never
    its direction, for these positions."""
    out = {}
    for name, offset in SITUATIONS.items():
        obs = np.stack([situation_observation(A_OFFSET, offset),
                        situation_observation(offset, A_OFFSET)])
        out[name] = _angle(heuristic_policy(obs, config)[1])
    return out


def baseline_directions(config: ChaseConfig | None = None):
    """The paper's direction and the two hand-made chasers' per Fig. 6 situation, as a
    DataFrame: ``paper_deg``, ``pursuit_deg``, ``heuristic_deg`` (degrees), each baseline's
    angle from the paper's direction (``pursuit_error_deg``, ``heuristic_error_deg``) and
    whether it lies within :data:`chasebook.study.annealing.FIG7_WITHIN` of it (``*_within``)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    pursuit, heuristic = pursuit_directions(), heuristic_directions(config)
    rows = []
    for name, paper in PAPER_DIRECTIONS.items():
        e_p = math.degrees(direction_error(pursuit[name], paper))
        e_h = math.degrees(direction_error(heuristic[name], paper))
        rows.append({"situation": name, "paper_deg": math.degrees(paper),
                     "pursuit_deg": math.degrees(pursuit[name]),
                     "heuristic_deg": math.degrees(heuristic[name]),
                     "pursuit_error_deg": e_p, "heuristic_error_deg": e_h,
                     "pursuit_within": e_p <= FIG7_WITHIN, "heuristic_within": e_h <= FIG7_WITHIN})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------ the dense search
def _points(points) -> int:
    return check_int("points", points, 2,
                     reason="the dense grid's resolution: rings from centre to rim")


def dense_disc(points: int = DENSE_POINTS, radius: float = 1.0) -> np.ndarray:
    """A polar grid of the closed disc of ``radius``, shape (K, 2): the centre, and rings at
    radii ``i h`` (``h = radius / (points - 1)``, i = 1..points-1, the rim included), ring ``i``
    holding ``ceil(2 pi i)`` equally spaced angles from east, so that neighbours lie at most
    ``h`` apart along every ring.  About ``pi (points - 1)^2`` points; angles in turns through
    :func:`chasebook.base.detmath.cos_turns` (the same points on every machine)."""
    points = _points(points)
    check_real("radius", radius, 0.0, low_open=True)
    h = float(radius) / (points - 1)
    rings = [np.zeros((1, 2))]
    for i in range(1, points):
        turns = np.arange(math.ceil(2 * math.pi * i)) / math.ceil(2 * math.pi * i)
        r = radius if i == points - 1 else i * h
        rings.append(r * np.stack([detmath.cos_turns(turns), detmath.sin_turns(turns)], -1))
    return np.concatenate(rings)


def _q(agent_b: QAgent, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Q(obs, a) for many actions, in chunks (:meth:`chasebook.learner.qlearning.QAgent.q_values`,
    the network call of the Fig. 7 heat maps)."""
    return np.concatenate([agent_b.q_values(obs, actions[k:k + _CHUNK])
                           for k in range(0, len(actions), _CHUNK)])


def _patch(centre: np.ndarray, h: float, max_move: float) -> np.ndarray:
    """The zoom around ``centre``: radii over +-h (clipped to [0, max_move]) times angles over
    +-h / radius (the whole circle near the centre), :data:`REFINE_POINTS` each."""
    r0 = float(vector_norm(centre))
    radii = np.linspace(max(0.0, r0 - h), min(max_move, r0 + h), REFINE_POINTS)
    theta0 = _angle(centre) if r0 > 0 else 0.0
    half = math.pi if r0 <= h else min(math.pi, h / r0)
    angles = theta0 + np.linspace(-half, half, REFINE_POINTS)
    rr, tt = np.meshgrid(radii, angles * detmath.INV_2PI, indexing="ij")      # tt in turns
    return np.stack([(rr * detmath.cos_turns(tt)).ravel(),
                     (rr * detmath.sin_turns(tt)).ravel()], -1)


def _check_agent(agent_b, where: str = "agent_b") -> None:
    check_type(where, agent_b, QAgent,
               "a chasebook QAgent (chaser B of load_agents(path)[0][1])")


def dense_greedy(agent_b: QAgent, situation: str, points: int = DENSE_POINTS) -> DenseGreedy:
    """Chaser B's greedy move in a Fig. 6 situation by a dense search of its action disc,
    beside the §3.3 mesh search's.

    Q(s, a) is evaluated by the agent's network
    (:meth:`~chasebook.learner.qlearning.QAgent.q_values`,
    as for the heat maps of Fig. 7) on the polar grid :func:`dense_disc` of ``points`` rings
    (spacing ``max_move / (points - 1)``), then on :data:`REFINE_STAGES` zooms of
    :data:`REFINE_POINTS` x :data:`REFINE_POINTS` around the best point so far, each ten times
    finer; the answer is the best of all candidates.  The mesh's action is the one of
    :func:`chasebook.study.experiments.q_snapshots` (the agent's :meth:`search`), its Q
    re-evaluated by the same network call so that the two values compare exactly.

    Parameters
    ----------
    agent_b : QAgent
        Chaser B (``load_agents(path)[0][1]``).
    situation : {"B-1", "B-2", "B-3"}
    points : int
        Rings of the dense grid from centre to rim, at least 2 (:data:`DENSE_POINTS`).

    Raises
    ------
    ValueError
        An agent that is not a QAgent, an unknown situation, or ``points`` < 2.
    """
    _check_agent(agent_b)
    situation = _situation(situation)
    points = _points(points)
    max_move = agent_b.config.max_move
    obs = situation_observation(SITUATIONS[situation])
    grid = dense_disc(points, max_move)
    q = _q(agent_b, obs, grid)
    best = int(np.argmax(q))
    action, value, candidates = grid[best], float(q[best]), len(grid)
    h = max_move / (points - 1)
    step = h
    for _ in range(REFINE_STAGES):
        patch = _patch(action, step, max_move)
        patch = patch[np.sum(patch * patch, axis=-1) <= max_move * max_move]
        qp = _q(agent_b, obs, patch)
        k = int(np.argmax(qp))
        if qp[k] > value:
            action, value = patch[k], float(qp[k])
        candidates += len(patch)
        step /= (REFINE_POINTS - 1) / 2
    mesh_action = np.asarray(agent_b.search(obs).action, dtype=float)
    mesh_value = float(_q(agent_b, obs, mesh_action[None])[0])
    return DenseGreedy(situation=situation, action=np.array(action, dtype=float), value=value,
                       direction=_angle(action), mesh_action=mesh_action, mesh_value=mesh_value,
                       mesh_direction=_angle(mesh_action), q_range=float(q.max() - q.min()),
                       candidates=int(candidates), spacing=float(h))


# ------------------------------------------------------------------------- per-trial table
def committed_agents_b(config_name: str = "headline") -> list[QAgent]:
    """Chaser B of every committed trained agent of a configuration, in seed order
    (:func:`chasebook.study.annealing.committed_agent_paths`; trial k of the headline is seed
    k)."""
    return [load_agents(path)[0][1] for path in committed_agent_paths(config_name)]


def fig7_table(agents_b, points: int = DENSE_POINTS, tolerance: float = MISS_TOLERANCE):
    """One row per (situation, trial) of chaser B's greedy move by the mesh and the dense
    search (:func:`dense_greedy`), as a DataFrame.

    Columns: ``situation``, ``trial`` (position in ``agents_b``), ``mesh_direction_deg`` and
    ``dense_direction_deg`` (degrees, east = 0), ``mesh_radius`` and ``dense_radius`` (length of
    the move), ``mesh_q`` and ``dense_q``, ``q_gap`` (dense - mesh), ``q_range`` (over the
    dense grid), ``mesh_missed`` (``q_gap > tolerance``, absolute units of Q,
    :data:`MISS_TOLERANCE`), and for ``mesh`` and ``dense`` the angle (degrees, in [0, 180])
    to the paper's direction (``*_error_paper_deg``, the quantity of
    :func:`chasebook.study.annealing.fig7_errors`) and to pursuit (``*_error_pursuit_deg``,
    :func:`pursuit_directions`).

    Raises
    ------
    ValueError
        No agents, an agent that is not a QAgent, ``points`` < 2 or a negative ``tolerance``.
    """
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    agents_b = list(agents_b) if agents_b is not None else []
    if not agents_b:
        raise ValueError("agents_b must hold at least one chaser B (QAgent); got none")
    for k, agent in enumerate(agents_b):
        _check_agent(agent, f"agents_b[{k}]")
    points = _points(points)
    check_real("tolerance", tolerance, 0.0, reason="absolute units of Q")
    pursuit = pursuit_directions()
    rows = []
    for name in SITUATIONS:
        paper = PAPER_DIRECTIONS[name]
        for trial, agent in enumerate(agents_b):
            found = dense_greedy(agent, name, points)
            row = {"situation": name, "trial": trial,
                   "mesh_direction_deg": math.degrees(found.mesh_direction),
                   "dense_direction_deg": math.degrees(found.direction),
                   "mesh_radius": float(vector_norm(found.mesh_action)),
                   "dense_radius": float(vector_norm(found.action)),
                   "mesh_q": found.mesh_value, "dense_q": found.value,
                   "q_gap": found.value - found.mesh_value, "q_range": found.q_range,
                   "mesh_missed": bool(found.value - found.mesh_value > tolerance)}
            for use, angle in (("mesh", found.mesh_direction), ("dense", found.direction)):
                row[f"{use}_error_paper_deg"] = math.degrees(direction_error(angle, paper))
                row[f"{use}_error_pursuit_deg"] = math.degrees(direction_error(angle,
                                                                               pursuit[name]))
            rows.append(row)
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------- the verdicts
_NEEDED = ("situation", "trial", "mesh_missed", "mesh_error_paper_deg", "mesh_error_pursuit_deg",
           "dense_error_paper_deg", "dense_error_pursuit_deg")


def _check_table(table) -> None:
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    check_type("table", table, pd.DataFrame, "a DataFrame from fig7_table")
    if table.empty:
        raise ValueError("table must be a non-empty DataFrame from fig7_table")
    missing = [c for c in _NEEDED if c not in table.columns]
    if missing:
        raise ValueError(f"table lacks the column(s) {missing} of fig7_table")
    unknown = sorted(set(table["situation"]) - set(SITUATIONS))
    if unknown:
        raise ValueError(f"table has unknown situation(s) {unknown}; expected {list(SITUATIONS)}")


def _situations_in(table) -> list[str]:
    return [name for name in SITUATIONS if (table["situation"] == name).any()]


def fig7_against_pursuit(table, use: str = "dense", within: float = FIG7_WITHIN,
                         level: float = HOLM_LEVEL, seed: int = 0):
    """Per Fig. 6 situation: the +-``within`` count against the paper's direction, and whether
    B's greedy moves lean to the paper's side of pursuit, Holm-adjusted (§3.4, Fig. 7).

    For each trial the paired difference is ``d = error to pursuit - error to the paper``
    (degrees; positive = closer to the paper than to pursuit).  By the triangle inequality
    ``|d|`` never exceeds the angle between pursuit and the paper (``pursuit_off_paper_deg``,
    40.6 in B-1 and B-3), which bounds the interval.  Where that angle is zero (B-2) ``d`` is
    zero in every trial by construction: the situation is excluded from the family, not tested
    (``in_family`` False, ``excluded_because`` says why, p and interval NaN).

    Parameters
    ----------
    table : DataFrame
        From :func:`fig7_table`.
    use : {"dense", "mesh"}
        Whose greedy move: the dense maximum or the §3.3 mesh search's.
    within : float
        Half-width of the window around the paper's direction, degrees.
    level : float
        Family-wise error rate of the Holm-adjusted verdict.
    seed : int
        Of the bootstrap of the interval (``np.random.default_rng(seed)``).

    Returns
    -------
    DataFrame
        One row per situation: ``situation``, ``use``, ``trials``, ``within_paper`` (count),
        ``rate`` with its 95 % Wilson interval ``rate_low``/``rate_high``
        (:func:`chasebook.study.stats.wilson_interval`), ``pursuit_off_paper_deg``,
        ``mean_difference_deg`` with its 95 % interval ``low``/``high``
        (:func:`chasebook.study.stats.mean_interval`, method
        :data:`chasebook.study.stats.RECOMMENDED`), the exact sign-flip ``p``
        (:func:`chasebook.study.stats.sign_flip_test`), ``p_holm`` within the family of the
        situations where pursuit and the paper differ, ``family``, ``family_size``,
        ``in_family``, ``excluded_because``, and the ``verdict`` (from ``p_holm``, one of
        :data:`VERDICTS`) beside ``verdict_unadjusted`` (from ``p``).

    Raises
    ------
    ValueError
        ``use`` other than "dense" or "mesh", a table that is not :func:`fig7_table`'s, fewer
        than two trials in a situation, or a ``within`` outside (0, 180].
    """
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    check_choice("use", use, ("dense", "mesh"))
    check_real("within", within, 0.0, 180.0, low_open=True, reason="degrees")
    _check_table(table)
    pursuit = pursuit_directions()
    family_name = f"Fig. 7 against pursuit ({use})"
    rows, family = {}, {}
    for name in _situations_in(table):
        part = table[table["situation"] == name].sort_values("trial")
        e_paper = part[f"{use}_error_paper_deg"].to_numpy(dtype=float)
        e_pursuit = part[f"{use}_error_pursuit_deg"].to_numpy(dtype=float)
        n = int(e_paper.size)
        if n < 2:
            raise ValueError(f"situation {name} has {n} trial(s); the interval needs at least 2")
        k = int(np.sum(e_paper <= within))
        rate_low, rate_high = wilson_interval(k, n)
        off = direction_error(pursuit[name], PAPER_DIRECTIONS[name])
        d = e_pursuit - e_paper
        row = {"situation": name, "use": use, "trials": n, "within_paper": k, "rate": k / n,
               "rate_low": rate_low, "rate_high": rate_high,
               "pursuit_off_paper_deg": math.degrees(off), "mean_difference_deg": float(d.mean()),
               "low": math.nan, "high": math.nan, "p": math.nan, "p_holm": math.nan,
               "family": None, "family_size": pd.NA, "in_family": off > _SAME_DIRECTION,
               "excluded_because": "", "verdict": VERDICTS[2], "verdict_unadjusted": VERDICTS[2]}
        if row["in_family"]:
            bound = math.degrees(off) * (1 + 1e-9) + 1e-9
            row["low"], row["high"] = mean_interval(d, RECOMMENDED, seed=seed,
                                                    bounds=(-bound, bound))
            row["p"] = sign_flip_test(d, seed=seed)
            family[name] = {"p": row["p"], "mean": row["mean_difference_deg"]}
        else:
            row["excluded_because"] = ("pursuit is the paper's direction here: the error to "
                                       "pursuit equals the error to the paper in every trial")
        rows[name] = row
    if family:
        adjusted = holm_table(family, name=family_name, level=level,
                              words=(VERDICTS[1], VERDICTS[1], VERDICTS[0]))
        for _, r in adjusted.iterrows():
            rows[r["comparison"]].update(p_holm=float(r["p_holm"]), family=family_name,
                                         family_size=int(r["family_size"]),
                                         verdict=r["verdict"],
                                         verdict_unadjusted=r["verdict_unadjusted"])
    out = pd.DataFrame(list(rows.values()))
    out["family_size"] = out["family_size"].astype("Int64")
    return out


def fig7_mesh_misses(table, within: float = FIG7_WITHIN):
    """Per Fig. 6 situation: how often the §3.3 mesh search misses the maximum of Q, and the
    Fig. 7 counts with the mesh's answer and with the dense maximum side by side.

    Columns: ``situation``, ``trials``, ``misses`` (``mesh_missed`` of :func:`fig7_table`),
    ``miss_rate`` with its exact 95 % interval ``miss_low``/``miss_high``
    (:func:`chasebook.study.stats.clopper_pearson_interval`), ``max_q_gap`` (the largest
    dense - mesh Q), ``within_mesh`` and ``within_dense`` (trials within ``within`` degrees of
    the paper's direction) and ``changed`` (trials whose verdict on the window differs)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    check_real("within", within, 0.0, 180.0, low_open=True, reason="degrees")
    _check_table(table)
    rows = []
    for name in _situations_in(table):
        part = table[table["situation"] == name]
        n, misses = len(part), int(part["mesh_missed"].sum())
        low, high = clopper_pearson_interval(misses, n)
        in_mesh = part["mesh_error_paper_deg"].to_numpy(dtype=float) <= within
        in_dense = part["dense_error_paper_deg"].to_numpy(dtype=float) <= within
        row = {"situation": name, "trials": n, "misses": misses, "miss_rate": misses / n,
               "miss_low": low, "miss_high": high}
        if "q_gap" in part.columns:
            row["max_q_gap"] = float(part["q_gap"].max())
        row.update(within_mesh=int(in_mesh.sum()), within_dense=int(in_dense.sum()),
                   changed=int(np.sum(in_mesh != in_dense)))
        rows.append(row)
    return pd.DataFrame(rows)
