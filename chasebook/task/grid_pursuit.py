"""The discrete pursuit grid of chapter 2: two hunters and one prey on a torus of cells.

Tamakoshi & Ishii (2002) extend a *discrete* multiagent chase, the hunter-prey grid of Tan
(1993), to a continuous world.  :class:`GridPursuit` is that discrete world, with a
Gymnasium-like ``reset(seed, options)`` / ``step(actions)`` API; :mod:`chasebook.learner.tabular`
learns on it.

The rules of the grid task (each one a field of :class:`TabularConfig`)
---------------------------------------------------------------------
* **Agents and moves.**  Hunter A (index 0), hunter B (index 1) and the prey (index 2) occupy
  three distinct cells.  Every agent moves by one of ``ACTIONS`` = stay, N, S, E, W; the edges
  wrap around (a torus, like the paper's "conjunctive edges").  A move into a cell occupied by
  another agent is blocked and the mover stays, so no two agents ever share a cell.
* **Order.**  As in §3.1 of the paper: first the prey moves, then hunter A, then hunter B
  (B sees A's new cell).  The capture test and the rewards follow the whole round.
* **Prey.**  ``prey="random"``: the prey picks one of the five moves uniformly (a blocked move
  leaves it in place).  ``prey="evasive"`` is the grid version of the paper's prey, which
  "avoids approaching the chasers": it picks uniformly among the unblocked moves that bring it
  closer to neither hunter (torus Manhattan distance); staying always qualifies.
* **Capture.**  ``capture="opposite"`` (default) is the grid version of the paper's case 1
  (§3.2): both hunters are in the prey's 4-neighbourhood (the grid's "unit circle") *on
  opposite sides*, so the prey lies on the segment between them -- the angle at A between
  A->prey and A->B is 0 < pi/6 and D_pA = 1 < D_AB = 2.  The paper then captures with
  probability exp{-(D_pA + D_pB)}; on the grid capture is certain.  ``capture="adjacent"``
  only asks for both hunters in the 4-neighbourhood, in any two cells.
* **Observation.**  Each hunter sees, like the paper's s = {s^p, s^c}, the minimal-image offsets
  of the prey and of the other hunter from itself: four integers.  :func:`state_index` numbers
  the ``size**4`` possible observations.
* **Reward.**  Both hunters receive ``step_reward`` = -0.1 for each round without a capture and
  ``capture_reward`` = +1 for the capturing round, which ends the episode (``terminated``).  The
  paper's graded rewards (-0.2 / -0.1 / 0) shape the continuous task; the grid needs none.
* **Step cap.**  An episode is cut after ``max_steps`` rounds (``truncated``).  This is a time
  limit, not a state of the task, so a truncated step still bootstraps from max Q(s', a').

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.  §3.1-3.2.

Tan, M. (1993). Multi-agent reinforcement learning: independent vs. cooperative agents.
*Proceedings of the 10th International Conference on Machine Learning*, 330-337.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Sequence

import numpy as np

from chasebook.base.checks import (check_choice, check_int, check_real, check_reset_options,
                                   check_seed, is_int)

__all__ = ["ACTIONS", "MOVES", "CAPTURE_RULES", "PREY_RULES", "GridPursuit", "state_index"]

ACTIONS: tuple[str, ...] = ("stay", "N", "S", "E", "W")
"""names of the five grid moves, in the order of the action index"""

MOVES: np.ndarray = np.array([[0, 0], [0, 1], [0, -1], [1, 0], [-1, 0]], dtype=int)
"""cell displacement (dx, dy) of each action; x grows to the east, y to the north"""
MOVES.setflags(write=False)

_MOVES = tuple((int(dx), int(dy)) for dx, dy in MOVES)
CAPTURE_RULES = ("opposite", "adjacent")
"""the capture rules a grid can use"""
PREY_RULES = ("random", "evasive")
"""the prey rules a grid can use"""
_HUNTER_A, _HUNTER_B, _PREY = 0, 1, 2


def state_index(observation: Sequence[int], size: int) -> int:
    """Number one hunter's observation: an integer in ``range(size**4)``.

    Parameters
    ----------
    observation : sequence of 4 int
        ``(prey dx, prey dy, other dx, other dy)``, offsets from the hunter (any image on the
        torus: they are taken modulo ``size``).
    size : int
        Side of the torus.

    Returns
    -------
    int
        ``((dpx * n + dpy) * n + dox) * n + doy`` with every offset reduced modulo ``n``.
    """
    size = check_int("size", size, 1)
    if len(observation) != 4:
        raise ValueError(f"observation must have 4 entries, got {len(observation)}")
    index = 0
    for offset in observation:
        index = index * size + int(offset) % size
    return index


class GridPursuit:
    """Two hunters chase one prey on a discrete torus (the setting of Tan, 1993).

    The rules are listed in the module docstring.  The API follows Gymnasium's for a parallel
    multiagent environment: :meth:`reset` returns ``(observations, info)`` and :meth:`step`
    takes one action per hunter and returns ``(observations, rewards, terminated, truncated,
    info)``.  All randomness comes from a ``numpy.random.Generator`` made by
    ``np.random.default_rng(seed)`` at ``reset(seed=...)``; later ``reset()`` calls continue its
    stream, so a seeded sequence of episodes is reproducible.

    Parameters
    ----------
    size : int, default 5
        Side of the torus (at least 3, so that opposite neighbours of a cell differ).
    capture : {'opposite', 'adjacent'}
        Capture rule (see :class:`TabularConfig`).
    prey : {'random', 'evasive'}
        Prey rule (see :class:`TabularConfig`).
    max_steps : int, default 500
        Rounds after which an episode is truncated.
    step_reward, capture_reward : float
        Reward to both hunters per round without / with a capture.

    Attributes
    ----------
    positions : ndarray of int, shape (3, 2)
        Cells ``(x, y)`` of hunter A, hunter B and the prey (a copy).
    n_states : int
        Number of distinct observations of one hunter, ``size**4``.

    References
    ----------
    Tamakoshi & Ishii (2002), §3.1-3.2 (the continuous task this grid discretises); Tan (1993).
    """

    n_agents: int = 2
    n_actions: int = len(ACTIONS)

    def __init__(self, size: int = 5, *, capture: str = "opposite", prey: str = "random",
                 max_steps: int = 500, step_reward: float = -0.1,
                 capture_reward: float = 1.0) -> None:
        self.size = check_int("size", size, 3)
        self.capture = check_choice("capture", capture, CAPTURE_RULES)
        self.prey = check_choice("prey", prey, PREY_RULES)
        self.max_steps = check_int("max_steps", max_steps, 1)
        self.step_reward = check_real("step_reward", step_reward)
        self.capture_reward = check_real("capture_reward", capture_reward)
        self.n_states = self.size ** 4
        self.np_random: np.random.Generator | None = None
        """the generator of the prey's moves and of the start cells (Gymnasium's name); a
        ``reset(seed=...)`` replaces it, and a caller may set it to a generator of its own"""
        self._pos: list[list[int]] = []
        self._t = 0
        self._done = True

    # -------------------------------------------------------------------------- public API
    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: three distinct random cells, not already a capture.

        Parameters
        ----------
        seed : int or None
            Re-seed the generator with ``np.random.default_rng(seed)``.  ``None`` continues the
            current stream (a fresh, unseeded one on the very first call).
        options : dict, optional
            ``{"positions": (3, 2) ints}`` places hunter A, hunter B and the prey on the given
            cells (distinct, each coordinate in ``range(size)``; a capture is allowed, see
            :attr:`captured`) and draws no random numbers.  Other keys raise ``ValueError``.

        Returns
        -------
        observations : ndarray of int, shape (2, 4)
            Row ``i``: hunter ``i``'s ``(prey dx, prey dy, other dx, other dy)``.
        info : dict
            ``positions`` (3, 2) and ``t`` (0).
        """
        check_seed(seed, allow_none=True)
        options = check_reset_options(options)
        if seed is not None or self.np_random is None:
            self.np_random = np.random.default_rng(seed)
        if "positions" in options:
            self._pos = self._checked_cells(options["positions"])
        else:
            n = self.size
            while True:
                cells = self.np_random.choice(n * n, size=3, replace=False)
                self._pos = [[int(c) // n, int(c) % n] for c in cells]
                if not self.captured:
                    break
        self._t = 0
        self._done = False
        return self._observations(), self._info()

    def step(self, actions: Sequence[int]) -> tuple[np.ndarray, np.ndarray, bool, bool,
                                                    dict[str, Any]]:
        """Play one round: the prey moves, then hunter A, then hunter B.

        Parameters
        ----------
        actions : sequence of 2 int
            Action index (into ``ACTIONS``) of hunter A and of hunter B.

        Returns
        -------
        observations : ndarray of int, shape (2, 4)
        rewards : ndarray of float, shape (2,)
            The same reward for both hunters.
        terminated : bool
            The prey was captured this round.
        truncated : bool
            The round was the ``max_steps``-th without a capture.
        info : dict
            ``positions`` (3, 2), ``t`` (rounds played) and ``captured``.
        """
        if len(actions) != 2:
            raise ValueError(f"actions must hold one action per hunter (2), got {len(actions)}")
        for a in actions:
            if not is_int(a) or not 0 <= a < self.n_actions:
                raise ValueError(f"actions must be integers in range({self.n_actions}), "
                                 f"got {list(actions)!r}")
        reward, terminated, truncated = self.play_round(int(actions[0]), int(actions[1]))
        info = self._info()
        info["captured"] = terminated
        return self._observations(), np.array([reward, reward]), terminated, truncated, info

    def play_round(self, action_a: int, action_b: int) -> tuple[float, bool, bool]:
        """The dynamics of :meth:`step` without building observation arrays.

        The training loop uses this fast path and reads the states with
        :meth:`state_indices`; :meth:`step` calls it too, so both follow the same rules.

        Parameters
        ----------
        action_a, action_b : int
            Action indices of hunter A and hunter B, in ``range(5)``.

        Returns
        -------
        reward : float
            The reward of both hunters.
        terminated, truncated : bool
            As in :meth:`step`.
        """
        if self._done:
            raise RuntimeError("the episode is over (or never started): call reset() first")
        if not (0 <= action_a < self.n_actions and 0 <= action_b < self.n_actions):
            raise ValueError(f"actions must be in range({self.n_actions}), "
                             f"got {action_a!r}, {action_b!r}")
        self._move_prey()
        self._move(_HUNTER_A, _MOVES[action_a])
        self._move(_HUNTER_B, _MOVES[action_b])
        self._t += 1
        terminated = self.captured
        truncated = not terminated and self._t >= self.max_steps
        self._done = terminated or truncated
        reward = self.capture_reward if terminated else self.step_reward
        return reward, terminated, truncated

    @property
    def positions(self) -> np.ndarray:
        return np.array(self._pos, dtype=int)

    @property
    def captured(self) -> bool:
        """Whether the current cells are a capture under the env's rule: both hunters in the
        prey's 4-neighbourhood (on opposite sides for ``capture="opposite"``)."""
        n = self.size
        px, py = self._pos[_PREY]
        offsets = []
        for hx, hy in self._pos[:2]:
            d = ((hx - px) % n, (hy - py) % n)
            if d not in ((1, 0), (n - 1, 0), (0, 1), (0, n - 1)):
                return False
            offsets.append(d)
        if self.capture == "adjacent":
            return True
        (ax, ay), (bx, by) = offsets
        return (ax + bx) % n == 0 and (ay + by) % n == 0

    def distance(self, a: Sequence[int], b: Sequence[int]) -> int:
        """Manhattan distance between cells ``a`` and ``b`` on the torus (the evasive prey's
        measure)."""
        n = self.size
        dx, dy = abs(a[0] - b[0]) % n, abs(a[1] - b[1]) % n
        return min(dx, n - dx) + min(dy, n - dy)

    def state_indices(self) -> tuple[int, int]:
        """:func:`state_index` of both hunters' current observations."""
        (ax, ay), (bx, by), (px, py) = self._pos
        return (self._index(px - ax, py - ay, bx - ax, by - ay),
                self._index(px - bx, py - by, ax - bx, ay - by))

    # -------------------------------------------------------------------------- internals
    def _index(self, dpx: int, dpy: int, dox: int, doy: int) -> int:
        n = self.size
        return (((dpx % n) * n + dpy % n) * n + dox % n) * n + doy % n

    def _offset(self, d: int) -> int:
        """Minimal image of a coordinate difference, in (-n/2, n/2]."""
        n = self.size
        d %= n
        return d - n if d > n // 2 else d

    def _checked_cells(self, positions: Any) -> list[list[int]]:
        try:
            cells = np.asarray(positions)
        except (TypeError, ValueError):
            raise ValueError(f"positions must be a (3, 2) array of cells, got {positions!r}") \
                from None
        if cells.shape != (3, 2) or not all(is_int(v) for v in cells.ravel().tolist()):
            raise ValueError(f"positions must be 3 cells (x, y) of integers (rows A, B, prey), "
                             f"got {positions!r}")
        if cells.min() < 0 or cells.max() >= self.size:
            raise ValueError(f"positions must lie in range({self.size}), got {cells.tolist()}")
        if len({tuple(c) for c in cells.tolist()}) != 3:
            raise ValueError(f"positions must be three distinct cells, got {cells.tolist()}")
        return [[int(x), int(y)] for x, y in cells.tolist()]

    def _observations(self) -> np.ndarray:
        (ax, ay), (bx, by), (px, py) = self._pos
        o = self._offset
        return np.array([[o(px - ax), o(py - ay), o(bx - ax), o(by - ay)],
                         [o(px - bx), o(py - by), o(ax - bx), o(ay - by)]], dtype=int)

    def _info(self) -> dict[str, Any]:
        return {"positions": self.positions, "t": self._t}

    def _target(self, agent: int, move: tuple[int, int]) -> list[int]:
        n = self.size
        x, y = self._pos[agent]
        return [(x + move[0]) % n, (y + move[1]) % n]

    def _move(self, agent: int, move: tuple[int, int]) -> None:
        n = self.size
        x, y = self._pos[agent]
        target = [(x + move[0]) % n, (y + move[1]) % n]
        if target not in self._pos:  # blocked by another agent (or a stay)
            self._pos[agent] = target

    def _move_prey(self) -> None:
        if self.prey == "random":
            self._move(_PREY, _MOVES[int(self.np_random.random() * self.n_actions)])
            return
        hunters = self._pos[:2]
        before = [self.distance(self._pos[_PREY], h) for h in hunters]
        allowed = []
        for move in _MOVES:
            target = self._target(_PREY, move)
            if move != (0, 0) and target in self._pos:
                continue
            if all(self.distance(target, h) >= d for h, d in zip(hunters, before)):
                allowed.append(move)
        self._move(_PREY, allowed[int(self.np_random.random() * len(allowed))])
