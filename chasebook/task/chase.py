"""The chase task of §3.1-3.2 of Tamakoshi & Ishii (2002): torus geometry, moves, prey, reward.

Two chasers, A and B, and a prey are points on an ``L x L`` square world whose edges are joined
(a torus, §3.1).  Every step each chaser picks a move ``a`` with ``|a| <= max_move``; a small
Gaussian noise is added to the radius of the move; the reward depends on where the chasers stand
relative to the prey's *capture zone* (§3.2); a capture ends the episode; otherwise the prey takes
a random step that approaches neither chaser.

The rules are **pure, vectorised functions** of the three positions (arrays ``(..., 3, 2)``, rows
  ``[prey, A, B]``) and of uniform or normal draws.  Any leading batch shape works, and every
  function applies the same floating-point operations in the same order to each batch element
  (elementwise operations and a few reductions over a short last axis, no matrix products), so a
  batch of ``B`` trials gives bitwise the same numbers as ``B`` separate calls.  The only
  operations that are not correctly rounded, ``cos``, ``sin`` and ``exp``, are applied to
  C-contiguous arrays, so numpy runs the same inner loop whatever the caller's memory layout (on
  some CPUs numpy's SIMD and strided loops differ in the last bit).  A batched training engine,
  the tests and the book all share these functions.  The environment that plays them one step at
  a time, :class:`chasebook.task.env.ChaseEnv`, calls them with batch shape ``(1,)``; the checks
  of the actions a user gives are in :mod:`chasebook.task.actions`.

The batched training engine runs a compiled twin of :func:`step_positions`
(:mod:`chasebook.kernels.world`) that is bitwise the same (tested): it repeats these operations in
this order and leaves ``cos``, ``sin`` and ``exp`` to NumPy.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from chasebook.base import detmath
from chasebook.base.config import ChaseConfig

__all__ = [
    "AGENTS",
    "PREY", "CHASER_A", "CHASER_B",
    "CASE_NEITHER", "CASE_ONE_IN_ZONE", "CASE_2", "CASE_1", "CASE_NAMES",
    "Assessment", "StepOutcome",
    "wrap_position", "minimal_image", "vector_norm", "observations", "distances",
    "uniform_disc_from_uniforms", "executed_move", "apply_move", "after_a_move",
    "reward_case", "capture_probability", "rewards_from_case", "assess",
    "prey_step", "split_step_uniforms", "initial_positions", "draw_step_randomness",
    "STEP_DRAWS_EXTRA",
    "step_positions",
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
        sine by :func:`chasebook.base.detmath.cos_turns` and
        :func:`~chasebook.base.detmath.sin_turns`.
    """
    r = radius * np.sqrt(np.asarray(radius_u, dtype=np.float64))
    # cos and sin of 2 pi u from the turns themselves (chasebook.base.detmath: the same bits on
    # every machine, and no rounding of 2 pi u)
    angle_u = np.asarray(angle_u, dtype=np.float64)
    return np.stack([r * detmath.cos_turns(angle_u), r * detmath.sin_turns(angle_u)], axis=-1)


def executed_move(action: np.ndarray, z: np.ndarray, config: ChaseConfig) -> np.ndarray:
    """The move a chaser actually makes for its chosen action (§3.1 of Tamakoshi & Ishii (2002)).

    "When the agent takes an action, a small Gaussian noise is added to the radial of the action
    selected."  The actual move has direction ``a / |a|`` and length ``clip(|a| + action_noise * z,
    0, max_move)`` (open choice 8, see ``ChaseConfig.action_noise``); a zero action stays put, its
    direction being undefined.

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
    (:func:`chasebook.base.detmath.normal_from_uniforms`; NumPy's own ``standard_normal`` calls the
    C library's ``exp`` and ``log1p``, whose last bits differ between machines), ``w[2:]`` is
    ``u``.  Always drawn whole, even when a capture makes the prey's draws unused, so each step
    consumes the same amount of the stream.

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
    both rows move at once); the reward and the capture are assessed on the positions after both
    moves (:func:`assess` with ``u[..., 0]``); if there was no capture the prey moves
    (:func:`prey_step` with ``u[..., 1:]``).  The paper's "first the prey moves, then A, then B" is
    the same cycle seen from the prey's move.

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
