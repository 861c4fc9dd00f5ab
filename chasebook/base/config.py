"""One configuration dataclass for the whole reproduction.

Every parameter printed in §3.4 of Tamakoshi & Ishii (2002) has its paper value as default, and
every choice the paper leaves open (see the book's *Reproduction notes*) is a named field whose
docstring says why its default was chosen.  :meth:`ChaseConfig.paper` is the configuration as
printed; :meth:`ChaseConfig.headline` is the book's headline configuration.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from chasebook.base.checks import Rule, check_type
from chasebook.base.detmath import geometric_term

__all__ = ["ChaseConfig", "FIELD_RULES", "check_config", "check_training_budget",
           "check_fields", "field_rule", "ruled"]


def ruled(default: Any, rule: Rule) -> Any:
    """A dataclass field with its default and its :class:`~chasebook.base.checks.Rule`
    (``dataclasses.field(default=default, metadata={"rule": rule})``): the one description of
    what the field accepts, read by the dataclass's ``__post_init__``, by the sweep's ``--set``
    parsing and by :data:`FIELD_RULES`."""
    return dataclasses.field(default=default, metadata={"rule": rule})


def field_rule(cls: type, name: str) -> Rule:
    """The :class:`~chasebook.base.checks.Rule` of field ``name`` of the dataclass ``cls``
    (``ValueError`` if it has no such field or the field has no rule)."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if name not in fields:
        raise ValueError(f"{cls.__name__} has no field {name!r}")
    rule = fields[name].metadata.get("rule")
    if not isinstance(rule, Rule):
        raise ValueError(f"{cls.__name__}.{name} has no validation rule in its field metadata")
    return rule


def check_fields(instance: Any, *, normalise: bool = True) -> None:
    """Check every field of a frozen dataclass ``instance`` by the rule in its metadata.

    With ``normalise`` the checked value is stored back (numpy scalars become Python numbers,
    so the instance stays JSON-serialisable); without, the instance keeps what it was given.
    """
    for f in dataclasses.fields(instance):
        rule = field_rule(type(instance), f.name)
        value = rule.check(f"{type(instance).__name__}.{f.name}", getattr(instance, f.name))
        if normalise:
            object.__setattr__(instance, f.name, value)


_REWARD = Rule("real", -1e6, 1e6, reason="Q values reach reward / (1 - beta); the bound keeps "
                                          "them and their squared errors far from float64 "
                                          "overflow")
_FLAG = Rule("bool")
_LENGTH = Rule("real", 0.0, 1e4, low_open=True,
               reason="a length in world units; beyond 1e4 the positions and the NGnet's "
                      "squared distances lose float64 precision or overflow")


@dataclass(frozen=True)
class ChaseConfig:
    """Parameters of the chase task, the Q-learner, the NGnet and the argmax search.

    Defaults are the paper's where it prints a value (§3.4) and documented choices elsewhere.
    All fields are validated on construction, each by the
    :class:`~chasebook.base.checks.Rule` in its field's metadata (:data:`FIELD_RULES`): a value
    of the wrong type raises ``TypeError``, a wrong value ``ValueError``, both naming the
    field.  The dataclass is frozen: derive variants with :meth:`replace`.
    """

    # ---------------------------------------------------------------- the task (§3.1-3.2)
    world_size: float = ruled(7.0, Rule(
        "real", 1e-3, 1e4,
        reason="positions and their squared distances on the torus must stay well inside "
               "float64 range"))
    """side L of the square world with wrap-around edges (paper §3.4: 7 x 7)"""
    capture_radius: float = ruled(1.0, _LENGTH)
    """radius of the capture zone around the prey (paper §3.2: a unit circle)"""
    case1_angle: float = ruled(math.pi / 6, Rule(
        "real", 0.0, math.pi, low_open=True,
        reason="an angle between two directions"))
    """largest angle at A between A->prey and A->B for case 1 (paper §3.2: pi/6)"""
    case1_symmetric: bool = ruled(False, _FLAG)
    """if True, case 1 also holds with the roles of A and B swapped.  Open choice 5: the paper
    writes case 1 from A's side only: D_pA < D_AB and B within pi/6 of the direction A->prey,
    i.e. B beyond the prey in a 30-degree wedge with its apex at A.  False follows the text"""
    reward_neither: float = ruled(-0.2, _REWARD)
    """reward when neither chaser is in the capture zone (paper §3.2)"""
    reward_one_in_zone: float = ruled(-0.1, _REWARD)
    """reward when exactly one chaser is in the zone.  Open choice 4: the paper states only
    'neither' (-0.2) and 'both' (case 1 / case 2).  We give the case-2 value -0.1: a chaser in
    the zone is closer to a capture than none, and -0.1 is the paper's value for 'in the zone
    but not in position'"""
    reward_case2: float = ruled(-0.1, _REWARD)
    """reward when both chasers are in the zone but case 1 fails (paper §3.2, case 2)"""
    reward_case1: float = ruled(0.0, _REWARD)
    """reward in case 1 when the capture draw fails (paper §3.2, case 1.2)"""
    reward_capture: float = ruled(1.0, _REWARD)
    """reward to both chasers on capture, which ends the episode (paper §3.2, case 1.1)"""
    max_move: float = ruled(1.0, Rule(
        "real", 1e-6, 1e4,
        reason="below 1e-6 the search meshes are finer than float64 resolves; beyond 1e4 moves "
               "and squared distances lose precision"))
    """largest move of a chaser per step, |a| <= max_move (paper §3.1: a unit circle)"""
    action_noise: float = ruled(0.1, Rule(
        "real", 0.0, 1e4,
        reason="a standard deviation in world units; beyond 1e4 the noisy radius is clipped to "
               "0 or max_move whatever the action"))
    """standard deviation of the Gaussian noise added to the radius |a| of each chaser's move.
    Open choice 8: the paper says only 'small'.  0.1 is a tenth of the largest move.  The noisy
    radius is kept in [0, max_move] (the paper: each agent moves within a unit circle) and a
    zero action stays put (its direction is undefined)"""
    prey_max_move: float = ruled(1.0, _LENGTH)
    """largest move of the prey per step (paper §3.1: within a unit circle)"""
    prey_candidates: int = ruled(8, Rule(
        "integer", 1, 1000,
        reason="each step draws 1 + 2 * prey_candidates uniforms; more than 1000 candidates "
               "only costs time"))
    """Open choice 7, the prey rule: each step the prey draws this many points uniformly in its
    unit disc and takes the first that brings it closer to neither chaser; if none does, it
    stays.  A fixed number of draws keeps the random stream the same length every step"""
    max_steps: int = ruled(200, Rule(
        "integer", 1, 10 ** 6,
        reason="an episode of more than a million steps would run for hours"))
    """step cap of an episode, a truncation absent from the paper (open choice 10).  The
    hand-written heuristic captures in about 6 steps (never more than about 15), so a policy
    that seeks the capture never meets the cap; random chasers always do (none of 200 random
    episodes captured within 500 steps).  A capped episode counts 200 steps"""
    bootstrap_truncated: bool = ruled(True, _FLAG)
    """a truncated (capped) step still bootstraps from max Q(s', a'): the cap is a time limit,
    not a terminal state of the task (open choice 10)"""
    decision_order: str = ruled("simultaneous", Rule(
        "choice", choices=("simultaneous", "a_then_b")))
    """Open choice 6, what B has seen when it decides.  'simultaneous': both chasers choose from
    the same observation, then A moves, then B.  'a_then_b': A chooses and moves; B chooses
    from the positions after A's move (before its own and the prey's).  §3.1 has the agents
    move in turn (prey, A, B) but does not say whether B's choice sees A's move; the default
    reads the chasers as deciding together.  Under 'a_then_b', B's state is what it saw, so
    its transition ends where it next decides (after A's next move) and its update waits one
    step; at a truncation that decision never comes and B bootstraps from the positions after
    the prey's move.  The batched engine's compiled loop runs 'simultaneous' only
    ('a_then_b' runs its NumPy loop: the same numbers, slower); the parallel PettingZoo and
    the single-agent Gymnasium environments take both actions at once and refuse 'a_then_b'"""

    # ---------------------------------------------------------------- Q-learning (§2.2, §2.4)
    eta: float = ruled(0.1, Rule(
        "real", 0.0, 1.0, low_open=True,
        reason="eq. 1 with eta_t in both places is a convex step towards the target"))
    """initial learning coefficient eta_0 of eq. 1 (paper §3.4: 0.1).  Open choice 1: eq. 1
    prints eta and eta_t; we use eta_t in both places, so the update is a convex step"""
    beta: float = ruled(0.9, Rule(
        "real", 0.0, 1.0, high_open=True,
        reason="a discount factor; at 1 the returns of the truncated task diverge"))
    """discount factor beta (paper §3.4: 0.9)"""
    gamma: float = ruled(0.996, Rule(
        "real", 0.0, 1.0, low_open=True,
        reason="the annealing factor of eta_t per episode"))
    """annealing decay, eta_t = gamma * eta_{t-1} per episode (paper §2.4, §3.4: 0.996)"""
    anneal: bool = ruled(True, _FLAG)
    """anneal eta_t; False keeps eta_t = eta (the ablation of Figs. 3-4)"""
    update_action: str = ruled("chosen", Rule("choice", choices=("chosen", "executed")))
    """Open choice 14, the action Q is trained at.  'chosen': the action a the search picked, so
    the radial noise belongs to the world's transition.  'executed': the move the chaser
    actually made, of length clip(|a| + noise, 0, max_move) in the direction of a
    (``chasebook.task.chase.executed_move``).  §2.2 writes Q(s, a) for 'the action taken', which
    allows both; the default keeps Q a function of what the chaser can choose"""

    # ---------------------------------------------------------------- the NGnet (§2.3)
    n_units: int = ruled(50, Rule(
        "integer", 1, 10 ** 4,
        reason="memory and time grow with the number of units; 10000 is 200 times the paper's "
               "50"))
    """number M of normalized Gaussian units (paper §3.4: 50)"""
    rho: float = ruled(0.1, Rule(
        "real", 0.0, 100.0, low_open=True,
        reason="rho scales every gradient step of eqs. 5-7; above 2 a weight step overshoots "
               "its target, and far above it the weights overflow"))
    """gradient-descent learning coefficient rho of eq. 5 (paper §3.4: 0.1)"""
    init_sigma: float = ruled(0.5, Rule(
        "real", 1e-3, 1e3,
        reason="alpha = sigma^-2 then lies in [1e-6, 1e6], where the Gaussians' exponents stay "
               "inside float64 range"))
    """initial standard deviation of every unit, in NGnet input units.  Open choice 2: the
    paper gives no initial parameters.  The initial centres lie in [-1, 1] per coordinate
    (``init_centres``); with 50 units in 6-D neighbouring centres are about 1 apart, and
    sigma = 0.5 makes neighbours overlap without one unit covering everything"""
    init_weight: float = ruled(0.0, _REWARD)
    """initial output weight w_i of every unit (open choice 2).  Zero is optimistic against the
    mostly negative rewards, which drives the greedy chasers to try new actions"""
    init_centres: str = ruled("uniform", Rule("choice", choices=("uniform",)))
    """how initial centres are drawn (open choice 2): 'uniform' puts state coordinates
    uniformly in [-1, 1] and action coordinates uniformly in the unit disc"""
    state_scale: float | None = ruled(1.0, Rule(
        "real", 1e-6, 1e3, optional=True,
        reason="the NGnet's inputs are relative positions times this factor; the bounds keep "
               "their squared distances inside float64 range"))
    """factor applied to the relative positions (world units, in [-L/2, L/2)) before they enter
    the NGnet (open choice 2).  The paper feeds the relative positions themselves, so the
    default is 1: the initial centres (uniform in [-1, 1] per coordinate, ``init_centres``)
    then cover the scale of the capture zone around the chaser, where the reward changes, and
    the outermost units extend over the rest of the world (normalized units reach to
    infinity).  None means 2 / L, which maps the whole world onto [-1, 1] and spreads the
    centres over it; the chapter *Learning to chase* measures that this choice does not learn"""
    alpha_floor: float = ruled(1e-2, Rule(
        "real", 1e-12, 1e6,
        reason="a lower bound on alpha = sigma^-2; the range keeps every unit's exponent inside "
               "float64 range"))
    """lower bound kept on every alpha_i = sigma_i^-2 after a gradient step of eq. 7 (open
    choice 3: nothing in eq. 5 keeps alpha positive).  1e-2 is sigma = 10, a unit flatter than
    the whole scaled input box; every use of the floor is counted in the training diagnostics"""
    learn_centres: bool = ruled(True, _FLAG)
    """train the centres mu_i by eq. 6 (the paper trains all of theta)"""
    learn_alphas: bool = ruled(True, _FLAG)
    """train the inverse variances alpha_i by eq. 7 (the paper trains all of theta)"""

    # ---------------------------------------------------------------- argmax search (§3.3)
    search_radius: float = ruled(0.95, Rule(
        "real", 1e-9, 1e4,
        reason="the radius of the first search circle, at most max_move; the finer circles "
               "reach 1e-9 of it, which must stay far from float64 underflow"))
    """radius I_0 of the first search circle around a_0 = (0, 0) (paper §3.3: 0.95)"""
    mesh_points: int = ruled(9, Rule(
        "integer", 3, 101,
        reason="with 2 points per axis no mesh point lies inside the circle; 101 x 101 "
               "candidates per level is already 125 times the default's cost"))
    """points per axis of the square mesh laid over each search circle; only points inside the
    circle (and inside |a| <= max_move) are candidates.  Open choice 9: odd, so the circle's
    centre is a candidate and Q never decreases from one level to the next"""
    search_shrink: float = ruled(0.25, Rule(
        "real", 0.0, 1.0, low_open=True, high_open=True,
        reason="the ratio of successive search radii: the circles shrink"))
    """ratio I_{n+1} / I_n of successive search radii.  Open choice 9: the paper prints
    I_1 = 0.05 I_0, which with any coarse mesh leaves gaps between the first grid points that the
    next circle never visits; 0.25 is about one mesh spacing of a 9-point mesh (2/8), so the
    next circle covers the neighbourhood of the best point.  The printed 0.05 is available"""
    search_levels: int = ruled(4, Rule(
        "integer", 1, 64,
        reason="the last radius must also stay above MIN_RELATIVE_SEARCH_RADIUS of the first; "
               "more circles only cost time"))
    """number of circles searched, coarse to fine ('until I_n is small enough', open choice 9).
    With 0.95 and 0.25 the last radius is 0.015 and the last spacing 0.004"""

    # ---------------------------------------------------------------- training and evaluation
    n_episodes: int = ruled(1000, Rule(
        "integer", 1, 10 ** 7,
        reason="ten million episodes of one trial would run for days"))
    """episodes per training trial (open choice 11: the paper does not say how many Fig. 3
    spans)"""
    snapshot_every: int = ruled(100, Rule("integer", 1, None))
    """keep a copy of both networks every this many episodes (and at the end)"""

    # ------------------------------------------------------------------------------------------
    def __post_init__(self) -> None:
        # every field by the rule in its metadata, then the rules that tie fields together
        check_fields(self)
        for check in _CROSS_CHECKS:
            check(self)
        check_training_budget(self, self.n_episodes, "ChaseConfig.n_episodes")

    # ------------------------------------------------------------------------------------------
    @property
    def input_scale(self) -> float:
        """Factor applied to relative positions before the NGnet (see ``state_scale``)."""
        return 2.0 / self.world_size if self.state_scale is None else float(self.state_scale)

    @property
    def search_radii(self) -> tuple[float, ...]:
        """Radii I_0, I_1, ... of the search circles."""
        return tuple(geometric_term(self.search_radius, self.search_shrink, n)
                     for n in range(self.search_levels))

    def learning_rate(self, episode: int) -> float:
        """eta_t for episode ``t`` (counted from 0): the recursion eta_t = gamma eta_{t-1} of
        §2.4 from eta_0 = eta (:func:`chasebook.base.detmath.geometric_term`: one product per
        episode, the same bits on every machine), or ``eta`` unannealed."""
        if not self.anneal:
            return float(self.eta)
        return geometric_term(self.eta, self.gamma, int(episode))

    def replace(self, **changes: Any) -> "ChaseConfig":
        """A copy with ``changes`` applied (validated)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise ValueError(f"ChaseConfig has no field(s) {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of every field (JSON-serialisable)."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, complete: bool = False) -> "ChaseConfig":
        """Rebuild a config from :meth:`to_dict` output.

        Unknown keys raise ``ValueError``; so do missing ones if ``complete`` (a saved file must
        say every value it was made with: a default filled in could differ from the one used).
        """
        check_type("data", data, Mapping, "a dict of ChaseConfig fields")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"unknown ChaseConfig field(s) {sorted(map(str, unknown))}")
        missing = names - set(data)
        if complete and missing:
            raise ValueError(f"ChaseConfig field(s) {sorted(missing)} missing")
        return cls(**data)

    @classmethod
    def paper(cls, **changes: Any) -> "ChaseConfig":
        """The configuration of §3.4: as printed, with the documented defaults where the paper
        is silent and one erratum corrected (``search_shrink`` 0.25, where §3.3 prints 0.05:
        with 0.05 the finer circles leave most of the disc unreachable)."""
        return cls(**changes)

    @classmethod
    def headline(cls, **changes: Any) -> "ChaseConfig":
        """The book's headline configuration (see the chapter *Learning to chase*)."""
        return cls(**{**HEADLINE_CHANGES, **changes})

    @classmethod
    def field_docs(cls) -> dict[str, str]:
        """Docstring of every field, read from the source (used by the reproduction notes)."""
        return dict(_FIELD_DOCS)


HEADLINE_CHANGES: dict[str, Any] = {"rho": 1.0, "anneal": False}
"""Fields in which the headline configuration departs from :meth:`ChaseConfig.paper`, each with
its reason measured in the book's chapter *Learning to chase*:

* ``rho = 1``: for normalized units one weight step moves the output at the training input by
  rho (d - y) sum_i N_i^2 <= rho (d - y), so rho = 1 is the largest step that never overshoots
  the target of eq. 1, and eta_t alone sets the learning rate, as in tabular Q-learning; with
  the paper's rho = 0.1 the two coefficients multiply and learning is ten times slower;
* ``anneal = False``: chosen from the annealing map of that chapter (eta_0 x schedule at
  rho = 1, ten trials per cell; ``chasebook.study.annealing.HEADLINE_RULE``): at eta = 0.1 the
  constant step is the map's best cell and none of its trials collapsed, while annealing at that
  step
  only freezes learning early.  Annealing does stabilise the larger steps (eta_0 >= 0.5)."""


# ----------------------------------------------------------------------------- validation
FIELD_RULES: Mapping[str, Rule] = MappingProxyType(
    {f.name: field_rule(ChaseConfig, f.name) for f in dataclasses.fields(ChaseConfig)})
"""The accepted values of every :class:`ChaseConfig` field, read from the fields' metadata
(``ruled(default, Rule(...))``; a read-only view: the metadata is the one description)."""

MIN_RELATIVE_SEARCH_RADIUS = 1e-9
"""The last search radius must be at least this fraction of the first: below it the mesh spacing
approaches the float64 resolution of an action, and further levels find nothing new."""

MAX_SNAPSHOT_VALUES = 10 ** 7
"""Upper bound on snapshots x units of one trial: a snapshot keeps 2 agents x 8 float64 numbers
(centre, alpha, weight) per unit, 128 bytes, so the bound is about 1.3 GB per trial."""


def _check_search_radius(config: "ChaseConfig") -> None:
    if config.search_radius > config.max_move:
        raise ValueError(f"ChaseConfig.search_radius ({config.search_radius}) must not exceed "
                         f"max_move ({config.max_move}): a candidate action beyond max_move is "
                         f"not a legal move")


def _check_search_levels(config: "ChaseConfig") -> None:
    relative = geometric_term(1.0, config.search_shrink, config.search_levels - 1)
    if relative < MIN_RELATIVE_SEARCH_RADIUS:
        raise ValueError(
            f"ChaseConfig.search_levels = {config.search_levels} with search_shrink = "
            f"{config.search_shrink:g} makes the last search radius {relative:.3g} times the "
            f"first, below {MIN_RELATIVE_SEARCH_RADIUS:g}: its mesh would be finer than float64 "
            f"resolves near |a| = 1 (or underflow to 0); use fewer levels or a larger shrink")


_CROSS_CHECKS: tuple[Callable[["ChaseConfig"], None], ...] = (_check_search_radius,
                                                              _check_search_levels)


def check_config(config: Any, name: str = "config") -> "ChaseConfig":
    """``config`` itself if it is a :class:`ChaseConfig`, else ``TypeError``."""
    return check_type(name, config, ChaseConfig, "a ChaseConfig")


def check_training_budget(config: "ChaseConfig", n_episodes: Any,
                          name: str = "n_episodes") -> int:
    """``n_episodes`` checked like ``ChaseConfig.n_episodes`` and against the snapshot memory
    (``MAX_SNAPSHOT_VALUES``); returns it as an int."""
    n = FIELD_RULES["n_episodes"].check(name, n_episodes)
    snapshots = -(-n // config.snapshot_every) + 1
    if snapshots * config.n_units > MAX_SNAPSHOT_VALUES:
        raise ValueError(
            f"{name} = {n} with snapshot_every = {config.snapshot_every} keeps {snapshots} "
            f"snapshots of {config.n_units} units per trial, more than {MAX_SNAPSHOT_VALUES:g} "
            f"unit-snapshots (about 1.3 GB); raise ChaseConfig.snapshot_every")
    return n


def _read_field_docs() -> dict[str, str]:
    """Attribute docstrings of ChaseConfig, parsed from this file's source."""
    tree = ast.parse(inspect.getsource(ChaseConfig))
    docs: dict[str, str] = {}
    body = tree.body[0].body
    for node, nxt in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


_FIELD_DOCS = _read_field_docs()
