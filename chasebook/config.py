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

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

__all__ = ["ChaseConfig"]


@dataclass(frozen=True)
class ChaseConfig:
    """Parameters of the chase task, the Q-learner, the NGnet and the argmax search.

    Defaults are the paper's where it prints a value (§3.4) and documented choices elsewhere.
    All fields are validated on construction; an invalid value raises ``ValueError`` naming the
    field.  The dataclass is frozen: derive variants with :meth:`replace`.
    """

    # ---------------------------------------------------------------- the task (§3.1-3.2)
    world_size: float = 7.0
    """side L of the square world with wrap-around edges (paper §3.4: 7 x 7)"""
    capture_radius: float = 1.0
    """radius of the capture zone around the prey (paper §3.2: a unit circle)"""
    case1_angle: float = math.pi / 6
    """largest angle at A between A->prey and A->B for case 1 (paper §3.2: pi/6)"""
    case1_symmetric: bool = False
    """if True, case 1 also holds with the roles of A and B swapped.  Open choice 5: the paper
    writes case 1 from A's side only: D_pA < D_AB and B within pi/6 of the direction A->prey,
    i.e. B beyond the prey in a 30-degree wedge with its apex at A.  False follows the text"""
    reward_neither: float = -0.2
    """reward when neither chaser is in the capture zone (paper §3.2)"""
    reward_one_in_zone: float = -0.1
    """reward when exactly one chaser is in the zone.  Open choice 4: the paper states only
    'neither' (-0.2) and 'both' (case 1 / case 2).  We give the case-2 value -0.1: a chaser in
    the zone is closer to a capture than none, and -0.1 is the paper's value for 'in the zone
    but not in position'"""
    reward_case2: float = -0.1
    """reward when both chasers are in the zone but case 1 fails (paper §3.2, case 2)"""
    reward_case1: float = 0.0
    """reward in case 1 when the capture draw fails (paper §3.2, case 1.2)"""
    reward_capture: float = 1.0
    """reward to both chasers on capture, which ends the episode (paper §3.2, case 1.1)"""
    max_move: float = 1.0
    """largest move of a chaser per step, |a| <= max_move (paper §3.1: a unit circle)"""
    action_noise: float = 0.1
    """standard deviation of the Gaussian noise added to the radius |a| of each chaser's move.
    Open choice 8: the paper says only 'small'.  0.1 is a tenth of the largest move.  The noisy
    radius is kept in [0, max_move] (the paper: each agent moves within a unit circle) and a
    zero action stays put (its direction is undefined)"""
    prey_max_move: float = 1.0
    """largest move of the prey per step (paper §3.1: within a unit circle)"""
    prey_candidates: int = 8
    """Open choice 7, the prey rule: each step the prey draws this many points uniformly in its
    unit disc and takes the first that brings it closer to neither chaser; if none does, it
    stays.  A fixed number of draws keeps the random stream the same length every step"""
    max_steps: int = 200
    """step cap of an episode, a truncation absent from the paper (open choice 10).  The
    hand-written heuristic captures in about 6 steps (never more than about 15), so a policy
    that seeks the capture never meets the cap; random chasers always do (none of 200 random
    episodes captured within 500 steps).  A capped episode counts 200 steps"""
    bootstrap_truncated: bool = True
    """a truncated (capped) step still bootstraps from max Q(s', a'): the cap is a time limit,
    not a terminal state of the task (open choice 10)"""

    # ---------------------------------------------------------------- Q-learning (§2.2, §2.4)
    eta: float = 0.1
    """initial learning coefficient eta_0 of eq. 1 (paper §3.4: 0.1).  Open choice 1: eq. 1
    prints eta and eta_t; we use eta_t in both places, so the update is a convex step"""
    beta: float = 0.9
    """discount factor beta (paper §3.4: 0.9)"""
    gamma: float = 0.996
    """annealing decay, eta_t = gamma * eta_{t-1} per episode (paper §2.4, §3.4: 0.996)"""
    anneal: bool = True
    """anneal eta_t; False keeps eta_t = eta (the ablation of Figs. 3-4)"""

    # ---------------------------------------------------------------- the NGnet (§2.3)
    n_units: int = 50
    """number M of normalized Gaussian units (paper §3.4: 50)"""
    rho: float = 0.1
    """gradient-descent learning coefficient rho of eq. 5 (paper §3.4: 0.1)"""
    init_sigma: float = 0.5
    """initial standard deviation of every unit, in NGnet input units.  Open choice 2: the
    paper gives no initial parameters.  The initial centres lie in [-1, 1] per coordinate
    (``init_centres``); with 50 units in 6-D neighbouring centres are about 1 apart, and
    sigma = 0.5 makes neighbours overlap without one unit covering everything"""
    init_weight: float = 0.0
    """initial output weight w_i of every unit (open choice 2).  Zero is optimistic against the
    mostly negative rewards, which drives the greedy chasers to try new actions"""
    init_centres: str = "uniform"
    """how initial centres are drawn (open choice 2): 'uniform' puts state coordinates
    uniformly in [-1, 1] and action coordinates uniformly in the unit disc"""
    state_scale: float | None = 1.0
    """factor applied to the relative positions (world units, in [-L/2, L/2)) before they enter
    the NGnet (open choice 2).  The paper feeds the relative positions themselves, so the
    default is 1: the initial centres (uniform in [-1, 1] per coordinate, ``init_centres``)
    then cover the scale of the capture zone around the chaser, where the reward changes, and
    the outermost units extend over the rest of the world (normalized units reach to
    infinity).  None means 2 / L, which maps the whole world onto [-1, 1] and spreads the
    centres over it; the chapter *Learning to chase* measures that this choice does not learn"""
    alpha_floor: float = 1e-2
    """lower bound kept on every alpha_i = sigma_i^-2 after a gradient step of eq. 7 (open
    choice 3: nothing in eq. 5 keeps alpha positive).  1e-2 is sigma = 10, a unit flatter than
    the whole scaled input box; every use of the floor is counted in the training diagnostics"""
    learn_centres: bool = True
    """train the centres mu_i by eq. 6 (the paper trains all of theta)"""
    learn_alphas: bool = True
    """train the inverse variances alpha_i by eq. 7 (the paper trains all of theta)"""

    # ---------------------------------------------------------------- argmax search (§3.3)
    search_radius: float = 0.95
    """radius I_0 of the first search circle around a_0 = (0, 0) (paper §3.3: 0.95)"""
    mesh_points: int = 9
    """points per axis of the square mesh laid over each search circle; only points inside the
    circle (and inside |a| <= max_move) are candidates.  Open choice 9: odd, so the circle's
    centre is a candidate and Q never decreases from one level to the next"""
    search_shrink: float = 0.25
    """ratio I_{n+1} / I_n of successive search radii.  Open choice 9: the paper prints
    I_1 = 0.05 I_0, which with any coarse mesh leaves gaps between the first grid points that the
    next circle never visits; 0.25 is about one mesh spacing of a 9-point mesh (2/8), so the
    next circle covers the neighbourhood of the best point.  The printed 0.05 is available"""
    search_levels: int = 4
    """number of circles searched, coarse to fine ('until I_n is small enough', open choice 9).
    With 0.95 and 0.25 the last radius is 0.015 and the last spacing 0.004"""

    # ---------------------------------------------------------------- training and evaluation
    n_episodes: int = 1000
    """episodes per training trial (open choice 11: the paper does not say how many Fig. 3
    spans)"""
    snapshot_every: int = 100
    """keep a copy of both networks every this many episodes (and at the end)"""

    # ------------------------------------------------------------------------------------------
    def __post_init__(self) -> None:
        positive = ("world_size", "capture_radius", "max_move", "prey_max_move", "init_sigma",
                    "search_radius", "rho", "alpha_floor")
        for name in positive:
            value = getattr(self, name)
            if not _is_real(value) or not value > 0:
                raise ValueError(f"ChaseConfig.{name} must be a positive number, got {value!r}")
        for name in ("n_units", "prey_candidates", "max_steps", "mesh_points", "search_levels",
                     "n_episodes", "snapshot_every"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
                raise ValueError(f"ChaseConfig.{name} must be a positive integer, got {value!r}")
        if self.mesh_points < 3:
            raise ValueError(f"ChaseConfig.mesh_points must be >= 3 (with 2 points per axis no "
                             f"mesh point lies inside the circle), got {self.mesh_points!r}")
        for name in ("eta", "gamma"):
            value = getattr(self, name)
            if not _is_real(value) or not 0 < value <= 1:
                raise ValueError(f"ChaseConfig.{name} must lie in (0, 1], got {value!r}")
        if not _is_real(self.beta) or not 0 <= self.beta < 1:
            raise ValueError(f"ChaseConfig.beta must lie in [0, 1), got {self.beta!r}")
        if not _is_real(self.search_shrink) or not 0 < self.search_shrink < 1:
            raise ValueError(f"ChaseConfig.search_shrink must lie in (0, 1), "
                             f"got {self.search_shrink!r}")
        if not _is_real(self.case1_angle) or not 0 < self.case1_angle <= math.pi:
            raise ValueError(f"ChaseConfig.case1_angle must lie in (0, pi], "
                             f"got {self.case1_angle!r}")
        if not _is_real(self.action_noise) or self.action_noise < 0:
            raise ValueError(f"ChaseConfig.action_noise must be >= 0, got {self.action_noise!r}")
        for name in ("reward_neither", "reward_one_in_zone", "reward_case2", "reward_case1",
                     "reward_capture", "init_weight"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value):
                raise ValueError(f"ChaseConfig.{name} must be a finite number, got {value!r}")
        if self.state_scale is not None and (not _is_real(self.state_scale)
                                             or not self.state_scale > 0):
            raise ValueError(f"ChaseConfig.state_scale must be None or a positive number, "
                             f"got {self.state_scale!r}")
        if self.init_centres not in ("uniform",):
            raise ValueError(f"ChaseConfig.init_centres must be 'uniform', "
                             f"got {self.init_centres!r}")
        if self.search_radius > self.max_move:
            raise ValueError(f"ChaseConfig.search_radius ({self.search_radius}) must not exceed "
                             f"max_move ({self.max_move})")
        for name in ("case1_symmetric", "bootstrap_truncated", "anneal", "learn_centres",
                     "learn_alphas"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"ChaseConfig.{name} must be True or False, "
                                 f"got {getattr(self, name)!r}")

    # ------------------------------------------------------------------------------------------
    @property
    def input_scale(self) -> float:
        """Factor applied to relative positions before the NGnet (see ``state_scale``)."""
        return 2.0 / self.world_size if self.state_scale is None else float(self.state_scale)

    @property
    def search_radii(self) -> tuple[float, ...]:
        """Radii I_0, I_1, ... of the search circles."""
        return tuple(self.search_radius * self.search_shrink ** n
                     for n in range(self.search_levels))

    def learning_rate(self, episode: int) -> float:
        """eta_t for episode ``t`` (counted from 0): ``eta * gamma**t``, or ``eta`` unannealed."""
        if not self.anneal:
            return float(self.eta)
        return float(self.eta * self.gamma ** episode)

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
    def from_dict(cls, data: dict[str, Any]) -> "ChaseConfig":
        """Rebuild a config from :meth:`to_dict` output; unknown keys raise ``ValueError``."""
        unknown = set(data) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"unknown ChaseConfig field(s) {sorted(unknown)}")
        return cls(**data)

    @classmethod
    def paper(cls, **changes: Any) -> "ChaseConfig":
        """The configuration as printed in §3.4 (our documented defaults where it is silent)."""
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
* ``anneal = False``: with rho = 1 the annealed eta_t (gamma = 0.996 per episode) has fallen
  to a few per cent of eta by the time the chasers' policy stops improving, and the constant
  eta_t learned better and no less stably in our trials (the ablation of Fig. 3 shows both
  arms)."""


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _read_field_docs() -> dict[str, str]:
    """Attribute docstrings of ChaseConfig, parsed from this file's source."""
    import ast
    import inspect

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
