"""The chase task of §3.1-3.2 played one step at a time: :class:`ChaseEnv`.

A single environment with the conventions of a PettingZoo *parallel* environment (without
importing PettingZoo; :mod:`chasebook.envs.pettingzoo_env` adapts it), which draws its random
numbers in a fixed documented order (see :class:`ChaseEnv`) and calls the pure functions of
:mod:`chasebook.task.chase` with batch shape ``(1,)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from chasebook.base.checks import check_choice, check_reset_options, real_array, seed_generator
from chasebook.base.config import ChaseConfig, check_config
from chasebook.task.actions import legal_action, validate_actions
from chasebook.task.chase import (AGENTS, CHASER_B, after_a_move, capture_probability, distances,
                                  draw_step_randomness, initial_positions, observations,
                                  reward_case, step_positions, wrap_position)

__all__ = ["ChaseEnv"]


class ChaseEnv:
    """The chase problem of §3.1-3.2 of Tamakoshi & Ishii (2002) as a parallel environment.

    Follows the PettingZoo *parallel* API without importing PettingZoo (the adapter
    :class:`chasebook.envs.pettingzoo_env.ChaseParallelEnv` does): ``reset`` returns
    ``(observations, infos)`` and ``step`` takes a dict of actions and returns
    ``(observations, rewards, terminations, truncations, infos)``, all keyed by agent name.

    Parameters
    ----------
    config : ChaseConfig, optional
        Task parameters; ``ChaseConfig()`` (the paper's) if omitted.
    seed : int or numpy.random.SeedSequence, optional
        Seed of ``self.np_random = np.random.default_rng(seed)``.
    render_mode : {None, "ansi"}, optional
        ``"ansi"`` makes :meth:`render` return a short text description.

    Notes
    -----
    **Random stream.**  The environment owns one generator, ``self.np_random``.
    ``reset(seed=s)`` re-creates it as ``np.random.default_rng(s)``; ``reset()`` keeps it.
    ``reset`` draws ``rng.random((3, 2)) * L`` for the positions of ``[prey, A, B]``, unless
    ``options={"positions": ...}`` is given (then it draws nothing).  Every step draws exactly
    ``rng.random(3 + 2K)``: two uniforms for the normal draws ``z`` of the two moves' noise,
    then ``u`` (:func:`draw_step_randomness`), whatever happens in the step.

    **A step** (:func:`step_positions`, open choice 6): both chasers have chosen from the same
    observation; A moves, then B; the reward (the same for both) and the capture are assessed
    after both moves; if there was no capture the prey moves.  The returned observations are of
    the positions after the prey's move: the ``s'`` each chaser bootstraps from and acts on next.
    A capture terminates the episode; otherwise reaching ``config.max_steps`` truncates it.

    **B sees A's move** (``config.decision_order == "a_then_b"``, open choice 6): a step is
    then two calls.  :meth:`observe_after_a` takes A's action, draws the step's randomness (the
    same draws, in the same order), moves A and returns the observation B decides from; then
    :meth:`step` takes both actions (A's must be the one given) and finishes the step.

    ``agents`` always lists both chasers (both act until the episode ends together); the
    PettingZoo adapter empties its own ``agents`` at the end of an episode.
    """

    metadata: dict[str, Any] = {"name": "chase_v0", "render_modes": ["ansi"]}

    def __init__(self, config: ChaseConfig | None = None, seed: Any = None,
                 render_mode: str | None = None) -> None:
        config = ChaseConfig() if config is None else check_config(config)
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.config = config
        self.render_mode = render_mode
        self.possible_agents: list[str] = list(AGENTS)
        self.agents: list[str] = list(AGENTS)
        self.np_random = seed_generator(seed)
        self._positions: np.ndarray | None = None
        self._steps = 0
        self._captured = False
        self._done = False
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    # -------------------------------------------------------------------------- properties
    @property
    def positions(self) -> np.ndarray:
        """Copy of the current positions ``(3, 2)``, rows ``[prey, A, B]``."""
        return self.state()

    @property
    def steps(self) -> int:
        """Steps taken in the current episode."""
        return self._steps

    @property
    def done(self) -> bool:
        """Whether the current episode has ended (captured or truncated)."""
        return self._done

    def state(self) -> np.ndarray:
        """Copy of the current positions ``(3, 2)``, rows ``[prey, A, B]``."""
        if self._positions is None:
            raise RuntimeError("ChaseEnv has no state yet: call reset() first")
        return self._positions.copy()

    # ------------------------------------------------------------------------------ API
    def reset(self, seed: Any = None, options: Mapping[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start an episode.

        Parameters
        ----------
        seed : int or numpy.random.SeedSequence, optional
            If given, ``self.np_random = np.random.default_rng(seed)`` first.
        options : dict, optional
            ``{"positions": array (3, 2)}`` sets the start positions (rows ``[prey, A, B]``,
            wrapped into ``[0, L)``) and draws no random numbers.  Other keys raise
            ``ValueError``.

        Returns
        -------
        observations : dict of str to numpy.ndarray (4,)
        infos : dict of str to dict
            The keys of :meth:`step`'s infos, describing the start positions (``captured`` is
            False; no capture draw is made at reset).
        """
        if seed is not None:
            self.np_random = seed_generator(seed)
        options = check_reset_options(options)
        if "positions" in options:
            positions = self._checked_positions(options["positions"])
        else:
            positions = initial_positions(self.np_random, self.config)
        self._positions = positions
        self._steps = 0
        self._captured = False
        self._done = False
        self._pending = None
        self.agents = list(AGENTS)
        batch = positions[None]
        case = reward_case(batch, self.config)
        p = capture_probability(batch, self.config)
        d = distances(batch, self.config.world_size)
        info = self._info(case[0], p[0], False, (d[0][0], d[1][0], d[2][0]))
        return self._observations(), {agent: dict(info, positions=positions.copy())
                                      for agent in AGENTS}

    def step(self, actions: Mapping[str, Any]
             ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool],
                        dict[str, bool], dict[str, dict[str, Any]]]:
        """Advance one step (see the class notes for the order of events).

        Parameters
        ----------
        actions : dict of str to array_like (2,)
            One move per chaser, ``|a| <= max_move``.

        Returns
        -------
        observations : dict of str to numpy.ndarray (4,)
            Of the positions after the prey's move.
        rewards : dict of str to float
            The same reward for both chasers (§3.2).
        terminations : dict of str to bool
            True for both on a capture.
        truncations : dict of str to bool
            True for both when ``max_steps`` is reached without a capture.
        infos : dict of str to dict
            Per agent: ``case``, ``capture_probability``, ``captured`` and ``distances``
            (``D_pA, D_pB, D_AB``) at assessment, ``positions`` (copy, after the step),
            ``step`` (steps taken so far) and ``executed_action``, the move the chaser made
            (:func:`executed_move`: its action with the radial noise, before wrapping).

        Raises
        ------
        RuntimeError
            Before :meth:`reset` or after the episode has ended.
        ValueError, TypeError
            For invalid actions, see :func:`validate_actions`.
        """
        self._check_running("step")
        action_array = validate_actions(actions, self.config)
        if self.config.decision_order == "a_then_b":
            if self._pending is None:
                raise RuntimeError("ChaseEnv.step(): with decision_order='a_then_b' B decides "
                                   "after seeing A's move; call observe_after_a(action_A) "
                                   "first, then step() with both actions")
            action_a, z, u = self._pending
            if not np.array_equal(action_array[0], action_a):
                raise ValueError(f"ChaseEnv.step(): actions['{AGENTS[0]}'] = "
                                 f"{action_array[0].tolist()} is not the action "
                                 f"{action_a.tolist()} given to observe_after_a() this step")
            self._pending = None
        else:
            z, u = draw_step_randomness(self.np_random, self.config)
        out = step_positions(self._positions[None], action_array[None], z[None], u[None],
                             self.config)
        self._positions = out.positions[0].copy()
        self._steps += 1
        captured = bool(out.captured[0])
        truncated = (not captured) and self._steps >= self.config.max_steps
        self._captured = captured
        self._done = captured or truncated
        info = self._info(out.case[0], out.capture_probability[0], captured,
                          (out.d_pa[0], out.d_pb[0], out.d_ab[0]))
        value = float(out.reward[0])
        return (self._observations(),
                {agent: value for agent in AGENTS},
                {agent: captured for agent in AGENTS},
                {agent: truncated for agent in AGENTS},
                {agent: dict(info, positions=self._positions.copy(),
                             executed_action=out.executed[0, k].copy())
                 for k, agent in enumerate(AGENTS)})

    def observe_after_a(self, action_a: Any) -> np.ndarray:
        """First half of a step when B sees A's move (``decision_order='a_then_b'``).

        Draws the step's randomness (:func:`draw_step_randomness`), moves A by ``action_a``
        with its noise and returns B's observation (4,) of the positions after A's move (the
        prey and B where they were).  The following :meth:`step` must pass the same action for
        A; it uses these draws and moves A identically.

        Raises
        ------
        RuntimeError
            Under ``decision_order='simultaneous'``, before :meth:`reset`, after the episode has
            ended, or when called twice in one step.
        ValueError, TypeError
            For an invalid action (see :func:`legal_action`).
        """
        self._check_running("observe_after_a")
        if self.config.decision_order != "a_then_b":
            raise RuntimeError(f"ChaseEnv.observe_after_a(): decision_order is "
                               f"{self.config.decision_order!r}, so both chasers decide from the "
                               f"same observation; it applies only to 'a_then_b'")
        if self._pending is not None:
            raise RuntimeError("ChaseEnv.observe_after_a() called twice in one step; call "
                               "step() with both actions first")
        action = legal_action(action_a, AGENTS[0], self.config)
        z, u = draw_step_randomness(self.np_random, self.config)
        self._pending = (action, z, u)
        seen = after_a_move(self._positions[None], action[None], z[None, 0], self.config)
        return observations(seen, self.config.world_size)[0, CHASER_B - 1].copy()

    def _check_running(self, method: str) -> None:
        if self._positions is None:
            raise RuntimeError(f"ChaseEnv.{method}() called before reset(); call reset() first")
        if self._done:
            why = ("the prey was captured" if self._captured
                   else f"it was truncated at max_steps = {self.config.max_steps}")
            raise RuntimeError(f"ChaseEnv.{method}() called after the episode ended ({why}, "
                               f"step {self._steps}); call reset() to start a new episode")

    def render(self) -> str | None:
        """Text description of the positions when ``render_mode == "ansi"``, else None."""
        if self.render_mode != "ansi":
            return None
        if self._positions is None:
            return "ChaseEnv (not reset)"
        (px, py), (ax, ay), (bx, by) = self._positions
        d_pa, d_pb, d_ab = (float(d[0]) for d in distances(self._positions[None],
                                                          self.config.world_size))
        return (f"step {self._steps}: prey ({px:.3f}, {py:.3f})  A ({ax:.3f}, {ay:.3f})  "
                f"B ({bx:.3f}, {by:.3f})  D_pA {d_pa:.3f}  D_pB {d_pb:.3f}  D_AB {d_ab:.3f}")

    def close(self) -> None:
        """Nothing to release."""

    # --------------------------------------------------------------------------- helpers
    def _observations(self) -> dict[str, np.ndarray]:
        obs = observations(self._positions[None], self.config.world_size)[0]
        return {agent: obs[i].copy() for i, agent in enumerate(AGENTS)}

    def _info(self, case: Any, probability: Any, captured: bool,
              dists: tuple[Any, Any, Any]) -> dict[str, Any]:
        return {"case": int(case), "capture_probability": float(probability),
                "captured": bool(captured), "distances": tuple(float(d) for d in dists),
                "step": self._steps}

    def _checked_positions(self, positions: Any) -> np.ndarray:
        p = np.array(real_array(positions, "options['positions']"), copy=True)
        if p.shape != (3, 2):
            raise ValueError(f"options['positions'] must have shape (3, 2) with rows "
                             f"[prey, A, B], got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"options['positions'] must be finite, got {p.tolist()}")
        return wrap_position(p, self.config.world_size)

    def __repr__(self) -> str:
        return f"ChaseEnv(world_size={self.config.world_size}, steps={self._steps})"
