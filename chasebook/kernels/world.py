"""Numba kernels for the world step of §3.1-3.2 of Tamakoshi & Ishii (2002) (default backend).

The batched engine (:mod:`chasebook.learning.engine`) spends, outside the two searches and the
update, most of a step in NumPy's per-call overhead: dozens of small array operations for the
observations and the world step of :func:`chasebook.task.chase.step_positions`.  The kernels here
do the same work in a few compiled calls.  The NumPy functions of :mod:`chasebook.task.chase` stay
the readable reference; these are tested against them bitwise.

Bitwise the reference, on every machine
---------------------------------------
:func:`step_positions` (and the engine's :func:`engine_move` / :func:`engine_finish`) performs
the reference's operations in the reference's order: subtractions, products, square roots,
comparisons and ``np.mod`` (``fmod``, then the sign correction of NumPy's ``npy_divmod``, which
numba's float ``%`` shares with CPython), all correctly rounded, with no FMA contraction (numba
does not contract without fast-math flags).  The functions that are not correctly rounded --
``cos`` and ``sin`` of the prey's candidate angles, ``exp`` of the capture probability, and the
``log``, ``cos`` and ``sin`` of the Box-Muller transform that makes the moves' normal noise --
are the package's own (:mod:`chasebook.kernels.jitmath`, the compiled twins of
:mod:`chasebook.base.detmath`, which the reference calls), not the C library's or NumPy's.  So
every position, distance, case, capture and reward is bit for bit the reference's, on any CPU, and
the one-trial path (:class:`~chasebook.task.env.ChaseEnv`, which calls the reference) and the
engine (which calls these kernels) follow the same trajectories.

Dispatch: :func:`chasebook.base.backends.step_backend`.  The kernels are compiled once and cached
(``cache=True``); the functions they take from :mod:`chasebook.kernels.jitmath` are tracked by
:data:`MATH_DIGEST`, since numba's cache would not notice a change there.  Two constants are
taken from :mod:`chasebook.task.chase` (``CASE_1``, ``STEP_DRAWS_EXTRA``); the tests compare every
kernel with its reference.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from chasebook.base.config import ChaseConfig
from chasebook.base.detmath import cos as det_cos
from chasebook.kernels.jitmath import cos_turns, exp, normal_pair, sin_turns
from chasebook.task.chase import CASE_1, STEP_DRAWS_EXTRA, StepOutcome

__all__ = ["params", "step_positions", "observations", "engine_move", "engine_finish",
           "reset_trials", "GEOMETRY_SIZE", "MATH_DIGEST"]

MATH_DIGEST = "7382658734481da24a5434e2fb019f2fcbcd541d6f898bdc4715cdeeb99c7d9a"
"""``source_digest("base.detmath", "kernels.jitmath")`` this module was compiled against (see
:mod:`chasebook.kernels.jitmath`: numba's cache does not track other modules)"""

# layout of the float64 parameter vector of :func:`params`
(_L, _HALF, _NOISE, _MAX_MOVE, _RADIUS, _COS_MAX, _SYMMETRIC, _R_NEITHER, _R_ONE, _R_CASE2,
 _R_CASE1, _R_CAPTURE, _PREY_MOVE, _SCALE, _MAX_STEPS, _BOOT_TRUNC, _N_PARAMS) = range(17)

GEOMETRY_SIZE = 11
"""per trial: prey-A, prey-B, B-A, A-B (minimal images, x and y), D_pA, D_pB, D_AB"""


def params(config: ChaseConfig) -> np.ndarray:
    """The task's part of the configuration as the kernels take it (one float64 vector)."""
    p = np.zeros(_N_PARAMS)
    p[_L] = config.world_size
    p[_HALF] = 0.5 * config.world_size
    p[_NOISE] = config.action_noise
    p[_MAX_MOVE] = config.max_move
    p[_RADIUS] = config.capture_radius
    p[_COS_MAX] = float(det_cos(config.case1_angle))
    p[_SYMMETRIC] = bool(config.case1_symmetric)
    p[_R_NEITHER] = config.reward_neither
    p[_R_ONE] = config.reward_one_in_zone
    p[_R_CASE2] = config.reward_case2
    p[_R_CASE1] = config.reward_case1
    p[_R_CAPTURE] = float(config.reward_capture)
    p[_PREY_MOVE] = config.prey_max_move
    p[_SCALE] = config.input_scale
    p[_MAX_STEPS] = config.max_steps
    p[_BOOT_TRUNC] = bool(config.bootstrap_truncated)
    return p


_jit = njit(cache=True, error_model="numpy")


# ------------------------------------------------------------------------ geometry
@_jit
def _wrap(x, world):
    """``chase.wrap_position`` for one coordinate.  numba's float ``%`` is CPython's:
    ``fmod``, then ``+ world`` where the signs differ, and a zero takes the sign of
    ``world`` -- the same operations as NumPy's ``np.mod`` (``npy_divmod``); then a result
    rounded up to exactly ``world`` is mapped to 0."""
    m = x % world
    return 0.0 if m >= world else m

@_jit
def _image(delta, world, half):
    """``chase.minimal_image`` for one coordinate."""
    return _wrap(delta + half, world) - half

@_jit
def _norm(x, y):
    return np.sqrt(x * x + y * y)

@_jit
def _npmax(a, b):
    return a if (a >= b or a != a) else b

@_jit
def _npmin(a, b):
    return a if (a <= b or a != a) else b

@_jit
def _observe(pos, world, half, scale, sa, sb):
    """Scaled observations of chasers A (``sa``) and B (``sb``), each (4,):
    ``chase.observations(pos) * scale``."""
    for d in range(2):
        sa[d] = _image(pos[0, d] - pos[1, d], world, half) * scale
        sb[d] = _image(pos[0, d] - pos[2, d], world, half) * scale
        sa[2 + d] = _image(pos[2, d] - pos[1, d], world, half) * scale
        sb[2 + d] = _image(pos[1, d] - pos[2, d], world, half) * scale

@_jit
def _geometry(p, world, half, g):
    """``chase._geometry``: g[0:8] the minimal images prey-A, prey-B, B-A, A-B; g[8:11]
    D_pA, D_pB, D_AB."""
    for d in range(2):
        g[d] = _image(p[0, d] - p[1, d], world, half)
        g[2 + d] = _image(p[0, d] - p[2, d], world, half)
        g[4 + d] = _image(p[2, d] - p[1, d], world, half)
        g[6 + d] = _image(p[1, d] - p[2, d], world, half)
    g[8] = _norm(g[0], g[1])
    g[9] = _norm(g[2], g[3])
    g[10] = _norm(g[4], g[5])

@_jit
def _move_one(moved, row, pos, ax, ay, z, prm, executed):
    """``chase.apply_move`` for one chaser: moved[row] from pos[row], action, draw z; the move
    made (``chase.executed_move``) into executed (2,)."""
    world = prm[_L]
    largest = _npmax(abs(ax), abs(ay))
    moving = largest > 0.0
    div = largest if moving else 1.0
    sx = ax / div
    sy = ay / div
    scaled_length = _norm(sx, sy) if moving else 1.0
    dx = sx / scaled_length
    dy = sy / scaled_length
    length = largest * scaled_length
    radius = _npmin(_npmax(length + prm[_NOISE] * z, 0.0), prm[_MAX_MOVE])
    if not moving:
        radius = 0.0
    executed[0] = radius * dx
    executed[1] = radius * dy
    moved[row, 0] = _wrap(pos[row, 0] + executed[0], world)
    moved[row, 1] = _wrap(pos[row, 1] + executed[1], world)

@_jit
def _in_position(tpx, tpy, tox, toy, d_prey, d_other, cos_max):
    dot = tpx * tox + tpy * toy
    return ((d_prey > 0.0) and (d_other > 0.0) and (d_prey < d_other)
            and (dot > cos_max * d_prey * d_other))

@_jit
def _case(g, prm):
    """``chase._case_from_geometry`` for one trial."""
    radius = prm[_RADIUS]
    in_a = g[8] < radius
    in_b = g[9] < radius
    both = in_a and in_b
    cos_max = prm[_COS_MAX]
    case1 = both and _in_position(g[0], g[1], g[4], g[5], g[8], g[10], cos_max)
    if prm[_SYMMETRIC] != 0.0:
        case1 = case1 or (both and _in_position(g[2], g[3], g[6], g[7], g[9], g[10],
                                                cos_max))
    if case1:
        return 3
    if both:
        return 2
    if in_a or in_b:
        return 1
    return 0

@_jit
def _reward(case, captured, prm):
    """``chase.rewards_from_case``."""
    if captured:
        return prm[_R_CAPTURE]
    if case == 0:
        return prm[_R_NEITHER]
    if case == 1:
        return prm[_R_ONE]
    if case == 2:
        return prm[_R_CASE2]
    return prm[_R_CASE1]

@_jit
def _move_trial(k, pos, actions, a_row, z, prm, moved, geo, executed):
    """Both chasers' moves (as in ``chase.step_positions``), the moves made (rows a_row,
    a_row + 1 of executed) and the geometry after them."""
    moved[k, 0, 0] = pos[k, 0, 0]
    moved[k, 0, 1] = pos[k, 0, 1]
    _move_one(moved[k], 1, pos[k], actions[a_row, 0], actions[a_row, 1], z[k, 0], prm,
              executed[a_row])
    _move_one(moved[k], 2, pos[k], actions[a_row + 1, 0], actions[a_row + 1, 1], z[k, 1],
              prm, executed[a_row + 1])
    _geometry(moved[k], prm[_L], prm[_HALF], geo[k])

@_jit
def _finish_trial(k, moved, geo, u, u0, prm, out):
    """Capture draw, reward and prey move of ``chase.step_positions`` after the moves;
    writes out[k] (the positions after the step) and returns (case, p, captured, reward).
    ``u[k, u0:]`` are the step's uniforms of ``chase.split_step_uniforms``."""
    g = geo[k]
    case = _case(g, prm)
    p = exp(-(g[8] + g[9])) if case == CASE_1 else 0.0
    captured = (case == CASE_1) and (u[k, u0] < p)
    reward = _reward(case, captured, prm)
    mv = moved[k]
    for r in range(3):
        out[k, r, 0] = mv[r, 0]
        out[k, r, 1] = mv[r, 1]
    if not captured:
        world = prm[_L]
        half = prm[_HALF]
        px = mv[0, 0]
        py = mv[0, 1]
        ax = mv[1, 0]
        ay = mv[1, 1]
        bx = mv[2, 0]
        by = mv[2, 1]
        now_a = _norm(_image(px - ax, world, half), _image(py - ay, world, half))
        now_b = _norm(_image(px - bx, world, half), _image(py - by, world, half))
        prey_move = prm[_PREY_MOVE]
        for j in range((u.shape[1] - u0 - 1) // 2):
            rad = prey_move * np.sqrt(u[k, u0 + 1 + 2 * j])
            turn = u[k, u0 + 2 + 2 * j]
            cx = _wrap(px + rad * cos_turns(turn), world)
            cy = _wrap(py + rad * sin_turns(turn), world)
            new_a = _norm(_image(cx - ax, world, half), _image(cy - ay, world, half))
            new_b = _norm(_image(cx - bx, world, half), _image(cy - by, world, half))
            if new_a >= now_a and new_b >= now_b:
                out[k, 0, 0] = cx
                out[k, 0, 1] = cy
                break
    return case, p, captured, reward

# ----------------------------------------------------------------- world kernels
@_jit
def _world_move(pos, actions, z, prm, moved, geo, executed):
    for k in range(pos.shape[0]):
        _move_trial(k, pos, actions, 2 * k, z, prm, moved, geo, executed)

@_jit
def _engine_move(pos, actions, w, prm, z, moved, geo, executed):
    """The normal draws z (b, 2) from the first two uniforms of each trial's step draws w
    (``chase.draw_step_randomness``), then the moves."""
    for k in range(pos.shape[0]):
        z0, z1 = normal_pair(w[k, 0], w[k, 1])
        z[k, 0] = z0
        z[k, 1] = z1
    _world_move(pos, actions, z, prm, moved, geo, executed)

@_jit
def _world_finish(moved, geo, u, prm, out, case, prob, captured, reward):
    for k in range(moved.shape[0]):
        c, p, cap, r = _finish_trial(k, moved, geo, u, 0, prm, out)
        case[k] = c
        prob[k] = p
        captured[k] = cap
        reward[k] = r

@_jit
def _observe_batch(pos, prm, state):
    for k in range(pos.shape[0]):
        _observe(pos[k], prm[_L], prm[_HALF], prm[_SCALE], state[2 * k], state[2 * k + 1])

@_jit
def _reset_trials(rows, raw, prm, pos, state):
    """New episodes of trials ``rows``: pos[k] = ``chase.initial_positions`` from its draw
    raw[k] = rng.random((3, 2)), and the scaled observations into state."""
    world = prm[_L]
    for j in range(rows.shape[0]):
        k = rows[j]
        for r in range(3):
            for d in range(2):
                pos[k, r, d] = _wrap(raw[k, r, d] * world, world)
        _observe(pos[k], world, prm[_HALF], prm[_SCALE], state[2 * k], state[2 * k + 1])

@_jit
def _engine_finish(moved, geo, w, prm, pos, t, ret, reward, final, status, state):
    """The rest of the step for the engine: positions ``pos`` (in place), step counts,
    returns, reward, whether the update is terminal (``final``), ``status`` (0 running,
    1 captured, 2 truncated) and the next scaled observations ``state`` (2b, 4).
    Returns how many episodes ended."""
    ended = 0
    max_steps = prm[_MAX_STEPS]
    boot = prm[_BOOT_TRUNC] != 0.0
    for k in range(moved.shape[0]):
        c, p, cap, r = _finish_trial(k, moved, geo, w, STEP_DRAWS_EXTRA, prm, pos)
        t[k] += 1
        truncated = (t[k] >= max_steps) and not cap
        final[k] = cap if boot else (cap or truncated)
        reward[k] = r
        ret[k] += r
        if cap:
            status[k] = 1
            ended += 1
        elif truncated:
            status[k] = 2
            ended += 1
        else:
            status[k] = 0
        _observe(pos[k], prm[_L], prm[_HALF], prm[_SCALE], state[2 * k], state[2 * k + 1])
    return ended


# ------------------------------------------------------------------------ Python entry points
def engine_move(pos, actions, w, prm, z, moved, geo, executed):
    """First half of the step for b trials: the normal draws ``z`` (b, 2) from each trial's
    step draws ``w`` (b, 3 + 2K), moved positions (b, 3, 2), geometry (b, 11) and the moves
    made, ``executed`` (2b, 2).  ``actions`` is (2b, 2), rows A, B of each trial."""
    _engine_move(pos, actions, w, prm, z, moved, geo, executed)


def engine_finish(moved, geo, w, prm, pos, t, ret, reward, final, status, state) -> int:
    """Second half of the step for the engine (see ``_engine_finish``), with the step draws
    ``w``; returns the number of episodes that ended."""
    return _engine_finish(moved, geo, w, prm, pos, t, ret, reward, final, status, state)


def reset_trials(rows, raw, prm, pos, state):
    """Start new episodes for the trials ``rows`` (int array) from their draws ``raw``
    (b, 3, 2), each ``rng.random((3, 2))`` as in :func:`chasebook.task.chase.initial_positions`
    (bitwise); writes their positions and scaled observations."""
    _reset_trials(rows, raw, prm, pos, state)


def observations(positions, config: ChaseConfig) -> np.ndarray:
    """``chase.observations(positions, L) * input_scale`` for positions (b, 3, 2) -> (2b, 4),
    bitwise."""
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[1:] != (3, 2):
        raise ValueError(f"positions must have shape (b, 3, 2), got {pos.shape}")
    state = np.empty((2 * pos.shape[0], 4))
    _observe_batch(pos, params(config), state)
    return state


def step_positions(positions, actions, z, u, config: ChaseConfig) -> StepOutcome:
    """Compiled :func:`chasebook.task.chase.step_positions`: the same arguments (with matching
    leading shapes, no broadcasting) and bitwise the same :class:`StepOutcome`."""
    p = np.asarray(positions, dtype=np.float64)
    a = np.asarray(actions, dtype=np.float64)
    zz = np.asarray(z, dtype=np.float64)
    uu = np.asarray(u, dtype=np.float64)
    k = config.prey_candidates
    lead = p.shape[:-2]
    if (p.shape[-2:] != (3, 2) or a.shape != lead + (2, 2) or zz.shape != lead + (2,)
            or uu.shape != lead + (1 + 2 * k,)):
        raise ValueError(f"shapes must be (..., 3, 2), (..., 2, 2), (..., 2), (..., {1 + 2 * k})"
                         f" with one leading shape, got {p.shape}, {a.shape}, {zz.shape}, "
                         f"{uu.shape}")
    n = int(np.prod(lead, dtype=np.int64))
    p = np.ascontiguousarray(p.reshape(n, 3, 2))
    a = np.ascontiguousarray(a.reshape(2 * n, 2))
    zz = np.ascontiguousarray(zz.reshape(n, 2))
    uu = np.ascontiguousarray(uu.reshape(n, 1 + 2 * k))
    prm = params(config)
    moved = np.empty((n, 3, 2))
    geo = np.empty((n, GEOMETRY_SIZE))
    executed = np.empty((2 * n, 2))
    _world_move(p, a, zz, prm, moved, geo, executed)
    out = np.empty((n, 3, 2))
    case = np.empty(n, dtype=np.int64)
    prob = np.empty(n)
    captured = np.empty(n, dtype=np.bool_)
    reward = np.empty(n)
    _world_finish(moved, geo, uu, prm, out, case, prob, captured, reward)
    return StepOutcome(out.reshape(lead + (3, 2)), moved.reshape(lead + (3, 2)),
                       reward.reshape(lead), captured.reshape(lead), case.reshape(lead),
                       prob.reshape(lead), geo[:, 8].reshape(lead).copy(),
                       geo[:, 9].reshape(lead).copy(), geo[:, 10].reshape(lead).copy(),
                       executed.reshape(lead + (2, 2)))
