"""The chase task of §3.1-3.2 of Tamakoshi & Ishii (2002): torus geometry, moves, prey, reward.

Two chasers, A and B, and a prey are points on an ``L x L`` square world whose edges are joined
(a torus, §3.1).  Every step each chaser picks a move ``a`` with ``|a| <= max_move``; a small
Gaussian noise is added to the radius of the move; the reward depends on where the chasers stand
relative to the prey's *capture zone* (§3.2); a capture ends the episode; otherwise the prey takes
a random step that approaches neither chaser.

The module has two layers.

* **Pure, vectorised functions** of the three positions (arrays ``(..., 3, 2)``, rows
  ``[prey, A, B]``) and of uniform or normal draws.  Any leading batch shape works, and every
  function applies the same floating-point operations in the same order to each batch element
  (elementwise operations and a few reductions over a short last axis, no matrix products), so a
  batch of ``B`` trials gives bitwise the same numbers as ``B`` separate calls.  The only
  operations that are not correctly rounded, ``cos``, ``sin`` and ``exp``, are applied to
  C-contiguous arrays, so numpy runs the same inner loop whatever the caller's memory layout (on
  some CPUs numpy's SIMD and strided loops differ in the last bit).  A batched training engine,
  the tests and the book all share these functions.
* :class:`ChaseEnv`, a single environment with the conventions of a PettingZoo *parallel*
  environment (without importing PettingZoo), which draws its random numbers in a fixed
  documented order (see :class:`ChaseEnv`) and calls the pure functions with batch shape ``(1,)``.

The batched training engine runs a compiled twin of :func:`step_positions`
(:mod:`chasebook._numba_world`) that is bitwise the same (tested): it repeats these operations in
this order and leaves ``cos``, ``sin`` and ``exp`` to NumPy.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from chasebook import detmath
from chasebook.checks import check_reset_options
from chasebook.config import ChaseConfig

__all__ = [
    "AGENTS",
    "PREY", "CHASER_A", "CHASER_B",
    "CASE_NEITHER", "CASE_ONE_IN_ZONE", "CASE_2", "CASE_1", "CASE_NAMES",
    "ACTION_TOLERANCE",
    "Assessment", "StepOutcome",
    "wrap_position", "minimal_image", "vector_norm", "checked_action", "observations", "distances",
    "uniform_disc_from_uniforms", "executed_move", "apply_move", "after_a_move",
    "reward_case", "capture_probability", "rewards_from_case", "assess",
    "prey_step", "split_step_uniforms", "initial_positions", "draw_step_randomness",
    "STEP_DRAWS_EXTRA",
    "step_positions", "validate_actions", "legal_action", "real_array", "require_simultaneous",
    "ChaseEnv",
]

AGENTS: tuple[str, str] = ("chaser_A", "chaser_B")
"""names of the two learning agents, in the order of the rows of actions and observations"""

PREY, CHASER_A, CHASER_B = 0, 1, 2
"""row of each agent in a positions array ``(..., 3, 2)``"""

CASE_NEITHER, CASE_ONE_IN_ZONE, CASE_2, CASE_1 = 0, 1, 2, 3
"""reward-case codes returned by :func:`reward_case` (§3.2)"""

CASE_NAMES: dict[int, str] = {
    CASE_NEITHER: "neither in zone",
    CASE_ONE_IN_ZONE: "one in zone",
    CASE_2: "case 2",
    CASE_1: "case 1",
}
"""human-readable name of each reward-case code"""

ACTION_TOLERANCE = 1e-9
"""slack allowed above ``max_move`` when an action's length is checked (rounding of |a|)"""



# ------------------------------------------------------------------------------------ geometry
def wrap_position(x: np.ndarray, world_size: float) -> np.ndarray:
    """Wrap coordinates onto the torus ``[0, L)`` (§3.1: "the world ... has conjunctive edges").

    Parameters
    ----------
    x : array_like
        Coordinates, any shape.
    world_size : float
        Side ``L`` of the square world.

    Returns
    -------
    numpy.ndarray
        ``np.mod(x, L)``, float64, every value in ``[0, L)``.  ``np.mod`` rounds a tiny negative
        value up to exactly ``L``; such values are mapped to 0.
    """
    m = np.mod(np.asarray(x, dtype=np.float64), world_size)
    return np.where(m >= world_size, 0.0, m)


def minimal_image(delta: np.ndarray, world_size: float) -> np.ndarray:
    """Shortest representative of a displacement on the torus, each coordinate in ``[-L/2, L/2)``.

    Relative positions on the wrap-around world of §3.1 of Tamakoshi & Ishii (2002) are taken as
    the minimal image (open choice 13 of the design notes): a chaser at ``x = 6.9`` sees a prey
    at ``x = 0.1`` at ``+0.2``, not ``-6.8``.

    Parameters
    ----------
    delta : array_like
        Displacements, any shape (each entry one coordinate).
    world_size : float
        Side ``L`` of the square world.

    Returns
    -------
    numpy.ndarray
        ``wrap_position(delta + L/2, L) - L/2``, float64, same shape as ``delta``.
    """
    half = 0.5 * world_size
    return wrap_position(np.asarray(delta, dtype=np.float64) + half, world_size) - half


def vector_norm(v: np.ndarray) -> np.ndarray:
    """Euclidean length of 2-D vectors ``(..., 2)`` as ``sqrt(x*x + y*y)``.

    Written out (rather than ``np.linalg.norm`` or ``np.hypot``) so that every caller, batched or
    not, performs exactly the same correctly-rounded operations.
    """
    v = np.asarray(v, dtype=np.float64)
    x = v[..., 0]
    y = v[..., 1]
    return np.sqrt(x * x + y * y)


def _check_positions(positions: Any) -> np.ndarray:
    p = np.asarray(positions, dtype=np.float64)
    if p.shape[-2:] != (3, 2):
        raise ValueError(f"positions must have shape (..., 3, 2) with rows [prey, A, B], "
                         f"got shape {p.shape}")
    return p


class _Geometry(NamedTuple):
    """Minimal-image vectors and distances among the three agents."""

    a_to_prey: np.ndarray
    b_to_prey: np.ndarray
    a_to_b: np.ndarray
    b_to_a: np.ndarray
    d_pa: np.ndarray
    d_pb: np.ndarray
    d_ab: np.ndarray


# rows of the differences computed by _geometry: prey - A, prey - B, B - A, A - B
_DIFF_TO = [PREY, PREY, CHASER_B, CHASER_A]
_DIFF_FROM = [CHASER_A, CHASER_B, CHASER_A, CHASER_B]


def _differences(positions: np.ndarray, world_size: float) -> np.ndarray:
    """Minimal images ``(..., 4, 2)`` of prey - A, prey - B, B - A, A - B."""
    p = _check_positions(positions)
    return minimal_image(p[..., _DIFF_TO, :] - p[..., _DIFF_FROM, :], world_size)


def _geometry(positions: np.ndarray, world_size: float) -> _Geometry:
    diff = _differences(positions, world_size)
    length = vector_norm(diff[..., :3, :])
    return _Geometry(diff[..., 0, :], diff[..., 1, :], diff[..., 2, :], diff[..., 3, :],
                     length[..., 0], length[..., 1], length[..., 2])


def observations(positions: np.ndarray, world_size: float) -> np.ndarray:
    """What each chaser perceives, ``s = {s^p, s^c}`` (§3.1 of Tamakoshi & Ishii (2002)).

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]``.
    world_size : float
        Side ``L`` of the square world.

    Returns
    -------
    numpy.ndarray, shape (..., 2, 4)
        Row 0, chaser A: ``[prey - A, B - A]``; row 1, chaser B: ``[prey - B, A - B]``; each
        difference the minimal image (coordinates in ``[-L/2, L/2)``).
    """
    diff = _differences(positions, world_size)
    return diff[..., [0, 2, 1, 3], :].reshape(diff.shape[:-2] + (2, 4))


def distances(positions: np.ndarray, world_size: float
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distances ``D_pA, D_pB, D_AB`` of §3.2 of Tamakoshi & Ishii (2002), on the torus.

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]``.
    world_size : float
        Side ``L`` of the square world.

    Returns
    -------
    (D_pA, D_pB, D_AB) : tuple of numpy.ndarray, each of the batch shape ``(...)``
        Lengths of the minimal-image vectors ``prey - A``, ``prey - B`` and ``B - A``.
    """
    g = _geometry(positions, world_size)
    return g.d_pa, g.d_pb, g.d_ab


# ------------------------------------------------------------------------------ chaser moves
def uniform_disc_from_uniforms(radius_u: np.ndarray, angle_u: np.ndarray,
                               radius: float) -> np.ndarray:
    """Map pairs of uniform draws in ``[0, 1)`` to points uniform in a disc.

    Parameters
    ----------
    radius_u, angle_u : array_like
        Uniform draws of the same shape ``(...)``.
    radius : float
        Radius of the disc centred on the origin.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        ``radius * sqrt(radius_u) * (cos t, sin t)`` with ``t = 2 pi angle_u``, the cosine and
        sine by :func:`chasebook.detmath.cos_turns` and :func:`~chasebook.detmath.sin_turns`.
    """
    r = radius * np.sqrt(np.asarray(radius_u, dtype=np.float64))
    # cos and sin of 2 pi u from the turns themselves (chasebook.detmath: the same bits on
    # every machine, and no rounding of 2 pi u)
    angle_u = np.asarray(angle_u, dtype=np.float64)
    return np.stack([r * detmath.cos_turns(angle_u), r * detmath.sin_turns(angle_u)], axis=-1)


def executed_move(action: np.ndarray, z: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """The move a chaser actually makes for its chosen action (§3.1 of Tamakoshi & Ishii (2002)).

    "When the agent takes an action, a small Gaussian noise is added to the radial of the action
    selected."  The actual move has direction ``a / |a|`` and length
    ``clip(|a| + action_noise * z, 0, max_move)`` (open choice 8, see
    ``ChaseConfig.action_noise``); a zero action stays put, its direction being undefined.

    Parameters
    ----------
    action : array_like, shape (..., 2)
        Chosen moves, ``|a| <= max_move`` (not checked here; see :func:`validate_actions`).
    z : array_like, shape (...)
        Standard normal draws, one per move.
    config : ChaseConfig
        Uses ``action_noise`` and ``max_move``.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        The displacement ``clip(|a| + action_noise * z, 0, max_move) * a / |a|`` (zero for a
        zero action), before wrapping; its length is at most ``max_move``.
    """
    action = np.asarray(action, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    # |a| and a/|a| via the larger component, so that a tiny action (whose x*x would underflow
    # to 0) still has a direction; only an exactly zero action stays put
    largest = np.maximum(np.abs(action[..., 0]), np.abs(action[..., 1]))
    moving = largest > 0
    scaled = action / np.where(moving, largest, 1.0)[..., None]
    scaled_length = np.where(moving, vector_norm(scaled), 1.0)
    direction = scaled / scaled_length[..., None]
    length = largest * scaled_length
    radius = np.minimum(np.maximum(length + config.action_noise * z, 0.0), config.max_move)
    radius = np.where(moving, radius, 0.0)
    return radius[..., None] * direction


def apply_move(position: np.ndarray, action: np.ndarray, z: np.ndarray,
               config: ChaseConfig) -> np.ndarray:
    """Move a chaser by its action with noise on the radius (§3.1 of Tamakoshi & Ishii (2002)).

    The new position is ``position + executed_move(action, z, config)``, wrapped into
    ``[0, L)``.

    Parameters
    ----------
    position : array_like, shape (..., 2)
        Current positions.
    action, z, config
        As for :func:`executed_move`.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        New positions wrapped into ``[0, L)``.
    """
    position = np.asarray(position, dtype=np.float64)
    return wrap_position(position + executed_move(action, z, config), config.world_size)


def _moved(positions: np.ndarray, executed: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """Positions (..., 3, 2) with the chasers' rows moved by ``executed`` (..., 2, 2)."""
    p = _check_positions(positions)
    moved = np.array(p, dtype=np.float64, copy=True)
    moved[..., CHASER_A:, :] = wrap_position(p[..., CHASER_A:, :] + executed, config.world_size)
    return moved


def after_a_move(positions: np.ndarray, action_a: np.ndarray, z_a: np.ndarray,
                 config: ChaseConfig) -> np.ndarray:
    """The positions B decides from when it sees A's move (``decision_order='a_then_b'``).

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]`` at the start of the step.
    action_a : array_like, shape (..., 2)
        A's chosen move.
    z_a : array_like, shape (...)
        A's radial noise draw of the step (the first of :func:`draw_step_randomness`'s two).
    config : ChaseConfig

    Returns
    -------
    numpy.ndarray, shape (..., 3, 2)
        A new array: A moved exactly as :func:`step_positions` will move it; prey and B as
        they were.
    """
    p = _check_positions(positions)
    moved = np.array(p, dtype=np.float64, copy=True)
    moved[..., CHASER_A, :] = apply_move(p[..., CHASER_A, :], action_a, z_a, config)
    return moved


# ---------------------------------------------------------------------------------- rewards
def _in_position(to_prey: np.ndarray, to_other: np.ndarray, d_prey: np.ndarray,
                 d_other: np.ndarray, cos_max: float) -> np.ndarray:
    """Case-1 geometry seen from one chaser: ``D_p < D_other`` and angle < case1_angle.

    The angle test is ``dot > cos(case1_angle) |u| |v|``, equivalent to ``angle < case1_angle``
    for angles in ``[0, pi]`` and free of ``arccos`` and of divisions; a zero-length vector
    (undefined angle) never passes.
    """
    dot = to_prey[..., 0] * to_other[..., 0] + to_prey[..., 1] * to_other[..., 1]
    return ((d_prey > 0) & (d_other > 0) & (d_prey < d_other)
            & (dot > cos_max * d_prey * d_other))


def _case_from_geometry(g: _Geometry, config: ChaseConfig) -> np.ndarray:
    in_a = g.d_pa < config.capture_radius
    in_b = g.d_pb < config.capture_radius
    both = in_a & in_b
    cos_max = float(detmath.cos(config.case1_angle))
    case1 = both & _in_position(g.a_to_prey, g.a_to_b, g.d_pa, g.d_ab, cos_max)
    if config.case1_symmetric:
        case1 = case1 | (both & _in_position(g.b_to_prey, g.b_to_a, g.d_pb, g.d_ab, cos_max))
    return np.where(case1, CASE_1,
                    np.where(both, CASE_2,
                             np.where(in_a | in_b, CASE_ONE_IN_ZONE, CASE_NEITHER)))


def reward_case(positions: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """Which reward case of §3.2 of Tamakoshi & Ishii (2002) the positions are in.

    A chaser is *in the zone* when its distance to the prey is less than ``capture_radius`` (the
    capture zone is "a unit circle whose center is the current prey position").  *Case 1* holds
    when both are in the zone, ``D_pA < D_AB`` and the angle at A between the vectors A -> prey
    and A -> B is less than ``case1_angle`` (pi/6); with ``config.case1_symmetric`` the same test
    with A and B swapped also counts (open choice 5).  *Case 2* is both in the zone but not
    case 1.  Exactly one chaser in the zone is open choice 4.

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]``.
    config : ChaseConfig

    Returns
    -------
    numpy.ndarray of int, batch shape ``(...)``
        0 neither chaser in the zone, 1 exactly one, 2 case 2, 3 case 1 (see ``CASE_*``).
    """
    return _case_from_geometry(_geometry(positions, config.world_size), config)


def capture_probability(positions: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """Probability of a capture, ``exp{-(D_pA + D_pB)}`` in case 1 and 0 otherwise (§3.2).

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]``.
    config : ChaseConfig

    Returns
    -------
    numpy.ndarray of float, batch shape ``(...)``
    """
    g = _geometry(positions, config.world_size)
    return _capture_probability(g, _case_from_geometry(g, config))


def _capture_probability(g: _Geometry, case: np.ndarray) -> np.ndarray:
    return np.where(case == CASE_1, detmath.exp(-(g.d_pa + g.d_pb)), 0.0)


def rewards_from_case(case: np.ndarray, captured: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """Reward of each case of §3.2 of Tamakoshi & Ishii (2002), the same for both chasers.

    Parameters
    ----------
    case : array_like of int
        Codes from :func:`reward_case`.
    captured : array_like of bool
        Whether the capture draw succeeded (only possible in case 1); broadcast with ``case``.
    config : ChaseConfig
        ``reward_neither`` (-0.2), ``reward_one_in_zone``, ``reward_case2`` (-0.1),
        ``reward_case1`` (0.0, case 1.2) and ``reward_capture`` (1.0, case 1.1).

    Returns
    -------
    numpy.ndarray of float
    """
    table = np.array([config.reward_neither, config.reward_one_in_zone, config.reward_case2,
                      config.reward_case1], dtype=np.float64)
    return np.where(np.asarray(captured, dtype=bool), float(config.reward_capture),
                    table[np.asarray(case, dtype=np.intp)])


class Assessment(NamedTuple):
    """Outcome of the reward rules of §3.2 for one set of positions and one capture draw."""

    reward: np.ndarray
    """reward to each chaser (the same for both)"""
    captured: np.ndarray
    """case 1.1: the capture draw succeeded and the episode ends"""
    case: np.ndarray
    """reward-case code, see :func:`reward_case`"""
    capture_probability: np.ndarray
    """``exp{-(D_pA + D_pB)}`` in case 1, else 0"""


def _assess(g: _Geometry, capture_u: np.ndarray, config: ChaseConfig) -> Assessment:
    case = _case_from_geometry(g, config)
    p = _capture_probability(g, case)
    captured = (case == CASE_1) & (np.asarray(capture_u, dtype=np.float64) < p)
    if case.shape != captured.shape:            # more draws than positions: writable copies
        case = np.broadcast_to(case, captured.shape).copy()
        p = np.broadcast_to(p, captured.shape).copy()
    return Assessment(rewards_from_case(case, captured, config), captured, case, p)


def assess(positions: np.ndarray, capture_u: np.ndarray, config: ChaseConfig) -> Assessment:
    """The reward rules of §3.2 of Tamakoshi & Ishii (2002) as a pure function.

    Case 1.1 ("at possibility exp{-(D_pA + D_pB)}, the goal is achieved") happens when the
    uniform draw ``capture_u`` is below the capture probability.

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]`` after both chasers have moved.
    capture_u : array_like
        Uniform draws in ``[0, 1)``, broadcast against the batch shape ``(...)``.
    config : ChaseConfig

    Returns
    -------
    Assessment
        ``(reward, captured, case, capture_probability)``, each of the broadcast batch shape.
    """
    return _assess(_geometry(positions, config.world_size), capture_u, config)


# -------------------------------------------------------------------------------------- prey
def prey_step(positions: np.ndarray, radius_u: np.ndarray, angle_u: np.ndarray,
              config: ChaseConfig) -> np.ndarray:
    """The prey's move: random, within a unit circle, approaching neither chaser (§3.1).

    Open choice 7 (``ChaseConfig.prey_candidates``): the ``K`` uniform pairs give ``K`` candidate
    points uniform in the disc of radius ``prey_max_move`` around the prey; a candidate is
    acceptable if, with minimal-image distances, it is not closer to A than the prey is now and
    not closer to B.  The prey takes the first acceptable candidate in order, or stays if none is.

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
        Rows ``[prey, A, B]``.
    radius_u, angle_u : array_like, shape (..., K)
        Uniform draws: candidate ``k`` is ``prey + prey_max_move * sqrt(radius_u[k]) *
        (cos, sin)(2 pi angle_u[k])``.
    config : ChaseConfig

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        The prey's new position, wrapped into ``[0, L)``.
    """
    p = _check_positions(positions)
    world_size = config.world_size
    prey = p[..., PREY, :]
    chasers = p[..., CHASER_A:, :]                                                # (..., 2, 2)
    offsets = uniform_disc_from_uniforms(radius_u, angle_u, config.prey_max_move)
    candidates = wrap_position(prey[..., None, :] + offsets, world_size)          # (..., K, 2)
    # distances to A and B (axis -2) now and from every candidate (axis -1)
    d_now = vector_norm(minimal_image(prey[..., None, :] - chasers, world_size))  # (..., 2)
    d_new = vector_norm(minimal_image(candidates[..., None, :, :] - chasers[..., :, None, :],
                                      world_size))                               # (..., 2, K)
    acceptable = np.all(d_new >= d_now[..., None], axis=-2)                       # (..., K)
    first = np.argmax(acceptable, axis=-1)
    chosen = np.take_along_axis(candidates, first[..., None, None], axis=-2)[..., 0, :]
    return np.where(np.any(acceptable, axis=-1)[..., None], chosen, prey)


# ----------------------------------------------------------------------- the random stream
def split_step_uniforms(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split one step's uniform draws ``(..., 1 + 2K)`` into their roles.

    Returns
    -------
    capture_u : numpy.ndarray, shape (...)
        ``u[..., 0]``, the capture draw of :func:`assess`.
    radius_u, angle_u : numpy.ndarray, shape (..., K)
        ``u[..., 1::2]`` and ``u[..., 2::2]``, the prey's candidate moves of :func:`prey_step`.
    """
    u = np.asarray(u, dtype=np.float64)
    return u[..., 0], u[..., 1::2], u[..., 2::2]


def initial_positions(rng: np.random.Generator, config: ChaseConfig) -> np.ndarray:
    """Uniform start positions of ``[prey, A, B]``: ``rng.random((3, 2)) * L``."""
    return wrap_position(rng.random((3, 2)) * config.world_size, config.world_size)


STEP_DRAWS_EXTRA = 2
"""uniform draws of a step before ``u``: the two that make the moves' normal noise ``z``"""


def draw_step_randomness(rng: np.random.Generator, config: ChaseConfig
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Every random number one step uses, in the order of the stream contract.

    One call ``w = rng.random(3 + 2 * prey_candidates)``: ``w[0]`` and ``w[1]`` give the two
    standard normal draws by the Box-Muller transform
    (:func:`chasebook.detmath.normal_from_uniforms`; NumPy's own ``standard_normal`` calls the C
    library's ``exp`` and ``log1p``, whose last bits differ between machines), ``w[2:]`` is
    ``u``.  Always drawn whole, even when a capture makes the prey's draws unused, so each
    step consumes the same amount of the stream.

    Returns
    -------
    z : numpy.ndarray, shape (2,)
        The radial noise draws of A then B.
    u : numpy.ndarray, shape (1 + 2K,)
        ``w[2:]``, see :func:`split_step_uniforms`.
    """
    w = rng.random(STEP_DRAWS_EXTRA + 1 + 2 * config.prey_candidates)
    z = np.stack(detmath.normal_from_uniforms(w[0], w[1]))
    return z, w[STEP_DRAWS_EXTRA:]


class StepOutcome(NamedTuple):
    """Everything one step of the chase produces (see :func:`step_positions`)."""

    positions: np.ndarray
    """``(..., 3, 2)`` after the step: chasers moved, prey moved unless captured"""
    assessed_positions: np.ndarray
    """``(..., 3, 2)`` after both chasers moved, before the prey's move (where the reward is)"""
    reward: np.ndarray
    """reward to each chaser"""
    captured: np.ndarray
    """case 1.1 happened: the episode ends"""
    case: np.ndarray
    """reward-case code at assessment"""
    capture_probability: np.ndarray
    """capture probability at assessment"""
    d_pa: np.ndarray
    """D_pA at assessment"""
    d_pb: np.ndarray
    """D_pB at assessment"""
    d_ab: np.ndarray
    """D_AB at assessment"""
    executed: np.ndarray
    """``(..., 2, 2)`` the moves A and B actually made (:func:`executed_move`), before wrapping"""


def step_positions(positions: np.ndarray, actions: np.ndarray, z: np.ndarray, u: np.ndarray,
                   config: ChaseConfig) -> StepOutcome:
    """One step of the chase as a pure function of the positions, actions and draws.

    Our reading of the movement order of §3.1 of Tamakoshi & Ishii (2002) (open choice 6): the
    chasers have decided simultaneously; A moves, then B (:func:`apply_move` for each; the two
    moves do not depend on each other, so "A then B" and "both at once" are the same numbers, and
    both rows move at once); the reward and
    the capture are assessed on the positions after both moves (:func:`assess` with ``u[..., 0]``);
    if there was no capture the prey moves (:func:`prey_step` with ``u[..., 1:]``).  The
    paper's "first the prey moves, then A, then B" is the same cycle seen from the prey's move.

    Parameters
    ----------
    positions : array_like, shape (..., 3, 2)
    actions : array_like, shape (..., 2, 2)
        Rows ``[a_A, a_B]``, already validated.
    z : array_like, shape (..., 2)
        Standard normal draws for A then B.
    u : array_like, shape (..., 1 + 2K)
        Uniform draws, see :func:`split_step_uniforms`.
    config : ChaseConfig

    Returns
    -------
    StepOutcome
    """
    executed = executed_move(actions, z, config)
    moved = _moved(positions, executed, config)
    capture_u, radius_u, angle_u = split_step_uniforms(u)
    g = _geometry(moved, config.world_size)
    result = _assess(g, capture_u, config)
    new_prey = prey_step(moved, radius_u, angle_u, config)
    final = np.array(moved, copy=True)
    final[..., PREY, :] = np.where(result.captured[..., None], moved[..., PREY, :], new_prey)
    return StepOutcome(final, moved, result.reward, result.captured, result.case,
                       result.capture_probability, g.d_pa, g.d_pb, g.d_ab, executed)


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float64 array if every entry is a real number, else ``ValueError``.

    Real means a Python or numpy integer or float: strings, bools, complex numbers, None and
    other objects are refused (``np.asarray(..., float)`` would turn ``"1"`` and ``True`` into
    1.0 and drop a complex number's imaginary part).  ``what`` names the input in the message.
    """
    if isinstance(value, np.ndarray) and value.dtype != object:
        if value.dtype.kind not in "iuf":
            raise ValueError(f"{what} must be a numeric array of real numbers, got dtype "
                             f"{value.dtype}")
        return np.asarray(value, dtype=np.float64)
    try:
        entries = np.asarray(value, dtype=object)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not a numeric array: {exc}") from None
    for entry in entries.reshape(-1):
        if isinstance(entry, (list, tuple, np.ndarray)):
            raise ValueError(f"{what} is not a numeric array: its rows have different lengths")
        if isinstance(entry, (bool, np.bool_)) or not isinstance(
                entry, (int, float, np.integer, np.floating)):
            raise ValueError(f"{what} must be a numeric array of real numbers; it holds "
                             f"{entry!r:.40} ({type(entry).__name__})")
    try:
        return np.asarray(entries.astype(np.float64), dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{what} is not a numeric array: {exc}") from None


def _generator(seed: Any) -> np.random.Generator:
    """``np.random.default_rng(seed)`` for a seed the docstrings allow: None, a non-negative
    integer (not a bool) or a ``SeedSequence``; anything else raises ``ValueError``."""
    if not (seed is None or isinstance(seed, np.random.SeedSequence)
            or (isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_))
                and seed >= 0)):
        raise ValueError(f"seed must be None, a non-negative integer or a "
                         f"numpy.random.SeedSequence, got {seed!r} ({type(seed).__name__})")
    return np.random.default_rng(seed)


def checked_action(action: Any, agent: str) -> tuple[np.ndarray, float]:
    """One chaser's action checked: a fresh float64 array of shape ``(2,)`` of finite real
    numbers, and its length ``|a|`` (:func:`vector_norm`; ``inf`` where ``x*x`` overflows, beyond
    about 1e154).  Whether the length is allowed is the caller's rule.

    Raises
    ------
    ValueError
        Naming the agent: not real numbers (see :func:`real_array`), not of shape ``(2,)``, or
        not finite.
    """
    a = np.array(real_array(action, f"action for {agent}"), dtype=np.float64)
    if a.shape != (2,):
        raise ValueError(f"action for {agent} must have shape (2,), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action for {agent} must be finite, got {a.tolist()}")
    with np.errstate(over="ignore"):
        length = float(vector_norm(a))
    return a, length


def validate_actions(actions: Any, config: ChaseConfig) -> np.ndarray:
    """Check a dict of actions and stack it as ``(2, 2)`` rows ``[a_A, a_B]``.

    Parameters
    ----------
    actions : dict of str to array_like (2,)
        Exactly one entry per agent of :data:`AGENTS`.
    config : ChaseConfig
        Uses ``max_move``.

    Returns
    -------
    numpy.ndarray, shape (2, 2)
        float64 rows ``[a_A, a_B]``.

    Raises
    ------
    TypeError
        If ``actions`` is not a mapping.
    ValueError
        Naming the agent: a missing or unknown key, an action that is not an array of shape
        ``(2,)`` of real numbers (strings, bools and complex numbers are refused, see
        :func:`real_array`), a non-finite action, or ``|a| > max_move + ACTION_TOLERANCE``
        (§3.1 restricts ``|a| <= 1``).  Actions are never clipped.
    """
    if not isinstance(actions, Mapping):
        raise TypeError(f"actions must be a dict keyed by agent name {list(AGENTS)}, "
                        f"got {type(actions).__name__}")
    missing = [agent for agent in AGENTS if agent not in actions]
    extra = sorted(str(key) for key in actions if key not in AGENTS)
    if missing:
        raise ValueError(f"actions has no entry for agent(s) {missing}; "
                         f"expected exactly the keys {list(AGENTS)}")
    if extra:
        raise ValueError(f"actions has unknown agent key(s) {extra}; "
                         f"expected exactly the keys {list(AGENTS)}")
    return np.stack([legal_action(actions[agent], agent, config) for agent in AGENTS])


def legal_action(action: Any, agent: str, config: ChaseConfig) -> np.ndarray:
    """One chaser's move checked by :func:`checked_action` and against ``max_move``, as a
    float64 array ``(2,)``; ``ValueError`` naming the agent otherwise (never clipped)."""
    a, length = checked_action(action, agent)
    if length > config.max_move + ACTION_TOLERANCE:
        raise ValueError(f"action for {agent} has length |a| = {math.hypot(*a):.12g} > "
                         f"max_move = {config.max_move:g} (§3.1: |a| <= 1); actions are "
                         f"not clipped")
    return a


def require_simultaneous(config: ChaseConfig, api: str) -> None:
    """``ValueError`` unless both chasers decide from one observation: an API that takes both
    actions in one call cannot give B the positions after A's move (open choice 6)."""
    if config.decision_order != "simultaneous":
        raise ValueError(f"{api} takes both chasers' actions in one call, so it cannot show B "
                         f"A's move: ChaseConfig.decision_order must be 'simultaneous', got "
                         f"{config.decision_order!r} (ChaseEnv.observe_after_a and the training "
                         f"functions run 'a_then_b')")


# ----------------------------------------------------------------------------- environment
class ChaseEnv:
    """The chase problem of §3.1-3.2 of Tamakoshi & Ishii (2002) as a parallel environment.

    Follows the PettingZoo *parallel* API without importing PettingZoo (the adapter
    :class:`chasebook.pettingzoo_env.ChaseParallelEnv` does): ``reset`` returns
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
        if config is None:
            config = ChaseConfig()
        if not isinstance(config, ChaseConfig):
            raise TypeError(f"config must be a ChaseConfig, got {type(config).__name__}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.possible_agents: list[str] = list(AGENTS)
        self.agents: list[str] = list(AGENTS)
        self.np_random = _generator(seed)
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
            self.np_random = _generator(seed)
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
        g = _geometry(positions[None], self.config.world_size)
        case = _case_from_geometry(g, self.config)
        p = _capture_probability(g, case)
        info = self._info(case[0], p[0], False, (g.d_pa[0], g.d_pb[0], g.d_ab[0]))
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
