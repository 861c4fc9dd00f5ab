"""Tests of the chase task (§3.1-3.2 of Tamakoshi & Ishii (2002)): geometry, reward, prey, env."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from chasebook.base import detmath
from chasebook.base.config import ChaseConfig
from chasebook.task.chase import (AGENTS, CASE_1, CASE_2, CASE_NEITHER, CASE_ONE_IN_ZONE,
                                  apply_move, assess, capture_probability, distances,
                                  draw_step_randomness, executed_move, initial_positions,
                                  minimal_image, observations, prey_step, reward_case,
                                  rewards_from_case, split_step_uniforms, step_positions,
                                  uniform_disc_from_uniforms, vector_norm, wrap_position)
from chasebook.task.env import ChaseEnv

CONFIG = ChaseConfig()
L = CONFIG.world_size
K = CONFIG.prey_candidates
HYP = settings(max_examples=150, deadline=None)


def pos(prey, a, b) -> np.ndarray:
    """Positions array (3, 2) with rows [prey, A, B]."""
    return np.array([prey, a, b], dtype=np.float64)


def polar(r, theta) -> np.ndarray:
    return np.array([r * math.cos(theta), r * math.sin(theta)])


coordinate = st.floats(0.0, L, exclude_max=True, allow_nan=False)
positions_strategy = arrays(np.float64, (3, 2), elements=coordinate)
unit_draws = arrays(np.float64, (K,), elements=st.floats(0.0, 1.0, exclude_max=True))


# ======================================================================= torus geometry (§3.1)
def test_minimal_image_across_the_edge():
    # prey at x = 0.1, chaser at x = 6.9: the prey is 0.2 ahead, not 6.8 behind
    assert minimal_image(0.1 - 6.9, L) == pytest.approx(0.2, abs=1e-12)
    assert minimal_image(6.9 - 0.1, L) == pytest.approx(-0.2, abs=1e-12)
    d_pa, _, _ = distances(pos([0.1, 3.0], [6.9, 3.0], [3.0, 3.0]), L)
    assert d_pa == pytest.approx(0.2, abs=1e-12)


def test_minimal_image_range_is_half_open():
    assert minimal_image(L / 2, L) == -L / 2            # +L/2 maps to -L/2
    assert minimal_image(-L / 2, L) == -L / 2
    assert minimal_image(0.0, L) == 0.0


def test_wrap_position_never_returns_L():
    # np.mod(-1e-17, 7.0) rounds to exactly 7.0; wrap_position maps it to 0
    assert np.mod(-1e-17, L) == L
    assert wrap_position(-1e-17, L) == 0.0
    x = wrap_position(np.array([-1e-300, -7.0, 7.0, 13.9, -0.5]), L)
    assert np.all((0 <= x) & (x < L))


@HYP
@given(st.floats(-60, 60), st.integers(-6, 6))
def test_minimal_image_invariant_under_whole_turns(delta, k):
    shifted = minimal_image(delta + k * L, L)
    base = minimal_image(delta, L)
    diff = abs(float(shifted - base))
    # equal up to rounding, or on opposite ends of [-L/2, L/2) when delta sits on the boundary
    assert min(diff, abs(diff - L)) < 1e-9
    assert -L / 2 <= base < L / 2
    # delta - image is a whole number of turns
    turns = (delta - base) / L
    assert abs(turns - round(turns)) < 1e-9


@HYP
@given(st.floats(-60, 60))
def test_minimal_image_antisymmetric(delta):
    m = float(minimal_image(delta, L))
    assume(abs(abs(m) - L / 2) > 1e-9)                  # the boundary maps to -L/2 both ways
    assert float(minimal_image(-delta, L)) == pytest.approx(-m, abs=1e-9)


@HYP
@given(positions_strategy)
def test_relative_vectors_are_short(p):
    obs = observations(p, L)
    assert obs.shape == (2, 4)
    assert np.all((-L / 2 <= obs) & (obs < L / 2))
    lengths = vector_norm(obs.reshape(4, 2))
    assert np.all(lengths <= L / math.sqrt(2) + 1e-12)
    d_pa, d_pb, d_ab = distances(p, L)
    assert d_ab == pytest.approx(vector_norm(minimal_image(p[1] - p[2], L)), abs=1e-12)
    assert max(d_pa, d_pb, d_ab) <= L / math.sqrt(2) + 1e-12


def test_observation_layout():
    p = pos([1.0, 1.0], [2.0, 1.5], [6.5, 0.5])
    obs = observations(p, L)
    np.testing.assert_allclose(obs[0], [-1.0, -0.5, -2.5, -1.0], atol=1e-12)   # [prey-A, B-A]
    np.testing.assert_allclose(obs[1], [1.5, 0.5, 2.5, 1.0], atol=1e-12)       # [prey-B, A-B]


# ============================================================================ reward (§3.2)
def test_case_neither():
    p = pos([3.5, 3.5], [1.0, 1.0], [6.0, 6.0])
    assert reward_case(p, CONFIG) == CASE_NEITHER
    assert capture_probability(p, CONFIG) == 0.0


def test_zone_boundary_is_open():
    # D_pA = 1.0 exactly: the zone is D < capture_radius
    p = pos([1.0, 1.0], [2.0, 1.0], [4.5, 4.5])
    assert distances(p, L)[0] == 1.0
    assert reward_case(p, CONFIG) == CASE_NEITHER


@pytest.mark.parametrize("p", [
    pos([3.5, 3.5], [3.0, 3.5], [6.0, 6.0]),             # A in the zone
    pos([3.5, 3.5], [0.5, 0.5], [3.5, 4.2]),             # B in the zone
    pos([0.1, 3.0], [6.9, 3.0], [3.5, 3.5]),             # A in the zone across the x edge
    pos([3.0, 6.95], [0.5, 0.5], [3.0, 0.3]),            # B in the zone across the y edge
])
def test_case_one_in_zone(p):
    assert reward_case(p, CONFIG) == CASE_ONE_IN_ZONE
    assert capture_probability(p, CONFIG) == 0.0


def test_case_2_both_in_zone_wrong_angle():
    p = pos([3.5, 3.5], [4.0, 3.5], [3.5, 4.0])          # angle at A is pi/4
    assert reward_case(p, CONFIG) == CASE_2
    assert capture_probability(p, CONFIG) == 0.0


@pytest.mark.parametrize("p, d_sum", [
    (pos([3.5, 3.5], [3.0, 3.5], [4.0, 3.5]), 1.0),      # A, prey, B on a line
    (pos([0.1, 3.0], [6.9, 3.0], [0.6, 3.0]), 0.7),      # the same across the x edge
    (pos([3.0, 6.95], [3.0, 0.2], [3.0, 6.5]), 0.7),     # and across the y edge
])
def test_case_1_and_its_capture_probability(p, d_sum):
    assert reward_case(p, CONFIG) == CASE_1
    assert capture_probability(p, CONFIG) == pytest.approx(math.exp(-d_sum), rel=1e-12)


def _angle_positions(theta, d_ab=0.9):
    prey = np.array([3.5, 3.5])
    a = prey - np.array([0.5, 0.0])
    return pos(prey, a, a + polar(d_ab, theta))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_case_1_angle_threshold(sign):
    # the angle at A between A->prey and A->B is unsigned; the threshold is pi/6 (strict)
    below = _angle_positions(sign * (math.pi / 6 - 1e-6))
    above = _angle_positions(sign * (math.pi / 6 + 1e-6))
    for p in (below, above):
        d_pa, d_pb, d_ab = distances(p, L)
        assert d_pa < 1 and d_pb < 1 and d_pa < d_ab
    assert reward_case(below, CONFIG) == CASE_1
    assert reward_case(above, CONFIG) == CASE_2


def test_case_1_needs_prey_nearer_to_A_than_B_is():
    assert reward_case(_angle_positions(0.0, d_ab=0.45), CONFIG) == CASE_2   # D_AB < D_pA
    assert reward_case(_angle_positions(0.0, d_ab=0.55), CONFIG) == CASE_1   # D_AB > D_pA


def test_case1_angle_is_configurable():
    p = _angle_positions(math.pi / 4)
    assert reward_case(p, CONFIG) == CASE_2
    assert reward_case(p, CONFIG.replace(case1_angle=math.pi / 3)) == CASE_1


def _b_side_triangle():
    """A triangle with angle 10 deg at B and 60 deg at A, |AB| = 1: case 1 from B's side only."""
    beta, alpha = math.radians(10), math.radians(60)
    gamma = math.pi - alpha - beta
    b = np.array([3.0, 3.0])
    a = b + np.array([1.0, 0.0])
    prey = b + polar(math.sin(alpha) / math.sin(gamma), beta)
    return pos(prey, a, b)


def test_symmetric_option():
    p = _b_side_triangle()
    d_pa, d_pb, d_ab = distances(p, L)
    assert d_pa < 1 and d_pb < 1 and d_pb < d_ab
    assert reward_case(p, CONFIG) == CASE_2
    symmetric = CONFIG.replace(case1_symmetric=True)
    assert reward_case(p, symmetric) == CASE_1
    assert capture_probability(p, symmetric) == pytest.approx(math.exp(-(d_pa + d_pb)))
    # swapping the chasers' roles turns it into case 1 from A's side in either setting
    swapped = p[[0, 2, 1]]
    assert reward_case(swapped, CONFIG) == CASE_1


@pytest.mark.parametrize("config", [CONFIG, CONFIG.replace(case1_symmetric=True)])
@pytest.mark.parametrize("p", [
    pos([2.0, 2.0], [2.0, 2.0], [2.5, 2.0]),             # A on the prey: angle undefined
    pos([2.0, 2.0], [2.5, 2.0], [2.0, 2.0]),             # B on the prey
    pos([2.0, 2.0], [2.5, 2.0], [2.5, 2.0]),             # A on B
    pos([2.0, 2.0], [2.0, 2.0], [2.0, 2.0]),             # everyone in one point
])
def test_zero_length_vectors_are_not_case_1(p, config):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert reward_case(p, config) == CASE_2
        assert capture_probability(p, config) == 0.0


def test_rewards_from_case_table():
    cases = np.array([0, 1, 2, 3, 3])
    captured = np.array([False, False, False, False, True])
    np.testing.assert_array_equal(rewards_from_case(cases, captured, CONFIG),
                                  [-0.2, -0.1, -0.1, 0.0, 1.0])
    other = CONFIG.replace(reward_one_in_zone=-0.15)
    assert rewards_from_case(1, False, other) == -0.15


def test_assess_captures_only_in_case_1():
    batch = np.stack([pos([3.5, 3.5], [1.0, 1.0], [6.0, 6.0]),      # neither
                      pos([3.5, 3.5], [3.0, 3.5], [6.0, 6.0]),      # one
                      pos([3.5, 3.5], [4.0, 3.5], [3.5, 4.0]),      # case 2
                      pos([3.5, 3.5], [3.0, 3.5], [4.0, 3.5])])     # case 1, p = e^-1
    result = assess(batch, np.zeros(4), CONFIG)                     # u = 0 < p only if p > 0
    np.testing.assert_array_equal(result.case, [0, 1, 2, 3])
    np.testing.assert_array_equal(result.captured, [False, False, False, True])
    np.testing.assert_array_equal(result.reward, [-0.2, -0.1, -0.1, 1.0])
    missed = assess(batch[3], 0.5, CONFIG)                          # 0.5 > e^-1: case 1.2
    assert not missed.captured and missed.reward == 0.0 and missed.case == CASE_1
    assert missed.capture_probability == pytest.approx(math.exp(-1.0))


def test_capture_frequency_matches_probability():
    """Capture rate over n = 20000 seeded draws: within 4 s.e. of exp(-(D_pA + D_pB))."""
    p = pos([3.5, 3.5], [3.2, 3.4], [3.9, 3.6])
    d_pa, d_pb, _ = distances(p, L)
    expected = math.exp(-(d_pa + d_pb))
    n = 20000
    captured = assess(p, np.random.default_rng(20020).random(n), CONFIG).captured
    se = math.sqrt(expected * (1 - expected) / n)
    assert abs(captured.mean() - expected) < 4 * se


def test_capture_probability_formula_on_random_clusters():
    rng = np.random.default_rng(7)
    n = 3000
    prey = rng.random((n, 2)) * L
    chasers = prey[:, None, :] + uniform_disc_from_uniforms(rng.random((n, 2)),
                                                            rng.random((n, 2)), 1.0)
    p = wrap_position(np.concatenate([prey[:, None, :], chasers], axis=1), L)
    case = reward_case(p, CONFIG)
    prob = capture_probability(p, CONFIG)
    d_pa, d_pb, _ = distances(p, L)
    assert 0 < np.sum(case == CASE_1) < n                           # the test sees both kinds
    # the package's own exp (the same bits on every machine), within an ulp of NumPy's
    np.testing.assert_array_equal(prob[case == CASE_1],
                                  detmath.exp(-(d_pa + d_pb))[case == CASE_1])
    np.testing.assert_allclose(prob[case == CASE_1], np.exp(-(d_pa + d_pb))[case == CASE_1],
                               rtol=3e-16, atol=0)
    assert np.all(prob[case != CASE_1] == 0.0)


# =========================================================================== chaser moves
def test_apply_move_without_noise_follows_the_action():
    cfg = CONFIG.replace(action_noise=0.0)
    new = apply_move(np.array([6.8, 0.1]), np.array([0.3, -0.4]), 1.7, cfg)
    np.testing.assert_allclose(new, [0.1, 6.7], atol=1e-12)         # wrapped across both edges


def test_apply_move_zero_action_stays_put():
    start = np.array([1.25, 6.5])
    for z in (-3.0, 0.0, 3.0):
        np.testing.assert_array_equal(apply_move(start, np.zeros(2), z, CONFIG), start)


def test_apply_move_radius_is_clipped():
    start = np.array([3.0, 3.0])
    action = np.array([0.6, 0.8])                                   # |a| = 1 = max_move
    np.testing.assert_array_equal(apply_move(start, action * 0.5, -100.0, CONFIG), start)
    far = apply_move(start, action, 100.0, CONFIG)
    assert vector_norm(far - start) == pytest.approx(CONFIG.max_move, abs=1e-12)


@HYP
@given(arrays(np.float64, (2,), elements=coordinate),
       st.floats(0.0, 1.0), st.floats(-math.pi, math.pi), st.floats(-8.0, 8.0))
def test_apply_move_radius_bounds_and_direction(start, length, theta, z):
    action = polar(length, theta)
    # the oracle uses the action as stored: for a tiny (subnormal) length the components keep
    # only a few bits, so |action| and its direction differ from (length, theta).  Scaling by a
    # power of two is exact, so the stored action's direction and length are computed at a
    # scale where hypot does not underflow
    exponent = math.frexp(float(np.max(np.abs(action))))[1]
    scaled = np.ldexp(action, -exponent)
    stored = math.ldexp(math.hypot(*scaled), exponent)
    direction = scaled / math.hypot(*scaled) if stored > 0 else None
    new = apply_move(start, action, z, CONFIG)
    assert np.all((0 <= new) & (new < L))
    step = minimal_image(new - start, L)
    r = float(vector_norm(step))
    assert r <= CONFIG.max_move + 1e-12
    expected = min(max(stored + CONFIG.action_noise * z, 0.0), CONFIG.max_move) if stored > 0 else 0
    assert r == pytest.approx(expected, abs=1e-9)
    if r > 1e-6:
        # along the action: unit vectors agree
        np.testing.assert_allclose(step / r, direction, atol=1e-6)


def test_the_chasers_move_before_the_assessment_and_the_prey_waits():
    p = pos([1.0, 2.0], [3.0, 3.0], [5.0, 5.0])
    out = step_positions(p, np.array([[0.5, 0.0], [0.0, -0.5]]), np.zeros(2),
                         np.full(1 + 2 * K, 0.5), CONFIG.replace(action_noise=0.0))
    np.testing.assert_allclose(out.assessed_positions, [[1.0, 2.0], [3.5, 3.0], [5.0, 4.5]],
                               atol=1e-12)
    assert np.array_equal(p, pos([1.0, 2.0], [3.0, 3.0], [5.0, 5.0]))


# ==================================================================================== prey
@HYP
@given(positions_strategy, unit_draws, unit_draws)
def test_prey_never_approaches_and_stays_in_its_disc(p, radius_u, angle_u):
    new_prey = prey_step(p, radius_u, angle_u, CONFIG)
    after = p.copy()
    after[0] = new_prey
    before_d = distances(p, L)
    after_d = distances(after, L)
    assert after_d[0] >= before_d[0] and after_d[1] >= before_d[1]   # exact: same float ops
    assert np.all((0 <= new_prey) & (new_prey < L))
    assert vector_norm(minimal_image(new_prey - p[0], L)) <= CONFIG.prey_max_move + 1e-12


def test_prey_takes_first_acceptable_candidate():
    p = pos([3.0, 3.0], [4.5, 3.0], [3.0, 1.0])                     # A east, B south
    radius_u = np.full(K, 0.25)                                     # moves of length 0.5
    angle_u = np.zeros(K)                                           # east: towards A
    angle_u[3] = 0.25                                               # north: acceptable
    angle_u[5] = 0.375                                              # north-west: acceptable
    np.testing.assert_allclose(prey_step(p, radius_u, angle_u, CONFIG), [3.0, 3.5], atol=1e-12)


def test_prey_stays_when_every_candidate_approaches():
    p = pos([3.0, 3.0], [4.5, 3.0], [3.0, 1.0])
    new_prey = prey_step(p, np.full(K, 0.25), np.zeros(K), CONFIG)
    np.testing.assert_array_equal(new_prey, p[0])


def test_prey_candidates_uniform_in_disc():
    rng = np.random.default_rng(3)
    pts = uniform_disc_from_uniforms(rng.random(20000), rng.random(20000), 1.0)
    r = vector_norm(pts)
    assert np.all(r <= 1.0 + 1e-12)
    assert np.mean(r) == pytest.approx(2 / 3, abs=0.01)             # E|x| = 2/3 in a disc
    assert np.mean(r < 0.5) == pytest.approx(0.25, abs=0.015)


# ======================================================== vectorised = per element, bitwise
def _random_batch(n, seed=11):
    rng = np.random.default_rng(seed)
    prey = rng.random((n, 2)) * L
    near = prey[:, None, :] + uniform_disc_from_uniforms(rng.random((n, 2)), rng.random((n, 2)),
                                                         1.3)
    positions = wrap_position(np.concatenate([prey[:, None, :], near], axis=1), L)
    positions[: n // 4] = rng.random((n // 4, 3, 2)) * L            # some far apart
    actions = uniform_disc_from_uniforms(rng.random((n, 2)), rng.random((n, 2)), 1.0)
    actions[::7] = 0.0
    z = rng.standard_normal((n, 2))
    u = rng.random((n, 1 + 2 * K))
    return positions, actions, z, u


@pytest.mark.parametrize("config", [CONFIG, CONFIG.replace(case1_symmetric=True)])
def test_batched_functions_equal_per_element_bitwise(config):
    positions, actions, z, u = _random_batch(200)
    assert 0 < np.sum(reward_case(positions, config) == CASE_1)
    capture_u, radius_u, angle_u = split_step_uniforms(u)
    batched = {
        "observations": observations(positions, L),
        "distances": np.stack(distances(positions, L), axis=-1),
        "case": reward_case(positions, config),
        "probability": capture_probability(positions, config),
        "assess": np.stack([np.asarray(x, dtype=float)
                            for x in assess(positions, capture_u, config)], axis=-1),
        "prey": prey_step(positions, radius_u, angle_u, config),
    }
    out = step_positions(positions, actions, z, u, config)
    batched["step"] = np.concatenate([out.positions.reshape(-1, 6),
                                      out.assessed_positions.reshape(-1, 6),
                                      np.stack([np.asarray(x, dtype=float) for x in out[2:-1]],
                                               axis=-1),
                                      out.executed.reshape(-1, 4)], axis=-1)

    def single(i, lead):
        """Per element with batch shape () (lead = False) or (1,) (lead = True)."""
        idx = (slice(i, i + 1),) if lead else (i,)
        p, a, zz, uu = positions[idx], actions[idx], z[idx], u[idx]
        cu, ru, au = split_step_uniforms(uu)
        o = step_positions(p, a, zz, uu, config)
        values = {
            "observations": observations(p, L),
            "distances": np.stack(distances(p, L), axis=-1),
            "case": reward_case(p, config),
            "probability": capture_probability(p, config),
            "assess": np.stack([np.asarray(x, dtype=float) for x in assess(p, cu, config)],
                               axis=-1),
            "prey": prey_step(p, ru, au, config),
            "step": np.concatenate([o.positions.reshape(*p.shape[:-2], 6),
                                    o.assessed_positions.reshape(*p.shape[:-2], 6),
                                    np.stack([np.asarray(x, dtype=float) for x in o[2:-1]],
                                             axis=-1),
                                    o.executed.reshape(*p.shape[:-2], 4)], axis=-1),
        }
        return {k: (v[0] if lead else v) for k, v in values.items()}

    for lead in (False, True):
        per_element = [single(i, lead) for i in range(len(positions))]
        for key, value in batched.items():
            stacked = np.stack([np.asarray(e[key]) for e in per_element])
            assert np.array_equal(stacked, value), key


def test_batched_and_transposed_inputs_agree():
    # a caller's non-contiguous views give the same numbers as contiguous arrays
    positions, actions, z, u = _random_batch(64, seed=5)
    _, radius_u, angle_u = split_step_uniforms(u)
    strided = np.asfortranarray(angle_u)
    assert np.array_equal(prey_step(positions, radius_u, strided, CONFIG),
                          prey_step(positions, radius_u, angle_u.copy(), CONFIG))


# ===================================================================================== env
def _contract_replay(seed, actions_seq, config=CONFIG):
    """Replay the documented random stream by hand with the pure functions."""
    rng = np.random.default_rng(seed)
    positions = rng.random((3, 2)) * config.world_size
    trajectory = [positions]
    for a in actions_seq:
        w = rng.random(3 + 2 * config.prey_candidates)     # two for the noise, then u
        r = math.sqrt(-2.0 * float(detmath.log(1.0 - w[0])))           # Box-Muller
        z = np.array([r * float(detmath.cos_turns(w[1])), r * float(detmath.sin_turns(w[1]))])
        u = w[2:]
        out = step_positions(positions[None], a[None], z[None], u[None], config)
        positions = out.positions[0]
        trajectory.append(positions)
        if out.captured[0]:
            break
    return trajectory


def test_env_follows_the_random_stream_contract():
    rng = np.random.default_rng(0)
    actions_seq = [uniform_disc_from_uniforms(*rng.random((2, 2)).T, 1.0) for _ in range(30)]
    env = ChaseEnv(seed=123)
    env.reset()
    trajectory = [env.state()]
    for a in actions_seq:
        env.step({"chaser_A": a[0], "chaser_B": a[1]})
        trajectory.append(env.state())
        if env.done:
            break
    expected = _contract_replay(123, actions_seq)
    assert len(trajectory) == len(expected)
    for got, want in zip(trajectory, expected):
        assert np.array_equal(got, want)


def test_env_equals_a_batched_simulation_bitwise():
    """B independent envs and one batched pure simulation give identical trajectories."""
    from chasebook.task.baselines import heuristic_policy

    seeds = list(range(100, 116))
    envs = [ChaseEnv(seed=s) for s in seeds]
    obs = [env.reset()[0] for env in envs]
    rngs = [np.random.default_rng(s) for s in seeds]
    batch = np.stack([initial_positions(r, CONFIG) for r in rngs])
    alive = np.ones(len(seeds), dtype=bool)
    for _ in range(40):
        actions = heuristic_policy(observations(batch, L), CONFIG)
        draws = [draw_step_randomness(r, CONFIG) for r in rngs]
        z = np.stack([d[0] for d in draws])
        u = np.stack([d[1] for d in draws])
        out = step_positions(batch, actions, z, u, CONFIG)
        for i, env in enumerate(envs):
            if not alive[i]:
                continue
            single = heuristic_policy(obs[i], CONFIG)
            assert np.array_equal(np.stack([single[a] for a in AGENTS]), actions[i])
            obs[i], rewards, term, trunc, infos = env.step(single)
            assert np.array_equal(env.state(), out.positions[i])
            assert rewards["chaser_A"] == out.reward[i]
            assert infos["chaser_A"]["capture_probability"] == out.capture_probability[i]
            assert term["chaser_A"] == bool(out.captured[i])
            alive[i] = not env.done
        batch = out.positions
        if not alive.any():
            break
    assert not alive.all()                                          # some captures happened


def test_reset_and_step_api():
    env = ChaseEnv(seed=0)
    assert env.agents == env.possible_agents == list(AGENTS)
    obs, infos = env.reset(seed=1)
    assert set(obs) == set(infos) == set(AGENTS)
    info_keys = {"case", "capture_probability", "captured", "distances", "positions", "step"}
    for agent in AGENTS:
        assert obs[agent].shape == (4,) and obs[agent].dtype == np.float64
        assert set(infos[agent]) == info_keys and infos[agent]["step"] == 0
    np.testing.assert_array_equal(np.stack([obs[a] for a in AGENTS]),
                                  observations(env.state(), L))
    result = env.step({agent: np.array([0.1, 0.2]) for agent in AGENTS})
    assert len(result) == 5
    obs, rewards, terms, truncs, infos = result
    for d in result:
        assert set(d) == set(AGENTS)
    assert rewards["chaser_A"] == rewards["chaser_B"] and isinstance(rewards["chaser_A"], float)
    info = infos["chaser_A"]
    assert set(info) == info_keys | {"executed_action"} and info["step"] == 1 and env.steps == 1
    assert info["positions"].shape == (3, 2)
    assert info["positions"] is not infos["chaser_B"]["positions"]
    np.testing.assert_array_equal(info["positions"], env.state())
    np.testing.assert_array_equal(obs["chaser_B"], observations(env.state(), L)[1])
    assert rewards["chaser_A"] == rewards_from_case(info["case"], info["captured"], CONFIG)
    s = env.state()
    s[:] = -1
    assert np.all(env.positions >= 0)                               # copies, not views


def test_determinism_and_seeding():
    def trajectory(env, seed):
        env.reset(seed=seed)
        states = [env.state()]
        for _ in range(20):
            env.step({agent: np.array([0.3, -0.2]) for agent in AGENTS})
            states.append(env.state())
            if env.done:
                break
        return np.stack(states)

    env = ChaseEnv()
    first = trajectory(env, 42)
    assert np.array_equal(first, trajectory(env, 42))
    assert np.array_equal(first, trajectory(ChaseEnv(seed=7), 42))
    assert not np.array_equal(first[:2], trajectory(env, 43)[:2])
    # reset() without a seed keeps the generator: the constructor's seed, then onwards
    env = ChaseEnv(seed=5)
    rng = np.random.default_rng(5)
    env.reset()
    assert np.array_equal(env.state(), rng.random((3, 2)) * L)
    env.reset()
    assert np.array_equal(env.state(), rng.random((3, 2)) * L)


def test_reset_options_positions():
    env = ChaseEnv(seed=9)
    wanted = pos([7.5, -0.5], [1.0, 2.0], [3.0, 4.0])
    obs, infos = env.reset(options={"positions": wanted})
    np.testing.assert_allclose(env.state(), wrap_position(wanted, L))
    assert np.array_equal(infos["chaser_A"]["positions"], env.state())
    # no draw was made: the first step uses the generator's first numbers
    actions = {agent: np.zeros(2) for agent in AGENTS}
    env.step(actions)
    fresh = np.random.default_rng(9)
    z, u = draw_step_randomness(fresh, CONFIG)
    expected = step_positions(wrap_position(wanted, L)[None], np.zeros((1, 2, 2)), z[None],
                              u[None], CONFIG).positions[0]
    assert np.array_equal(env.state(), expected)
    for bad in (np.zeros((2, 2)), np.zeros(6), [[0, 0], [1, np.nan], [2, 2]],
                [[0, 0], [1, np.inf], [2, 2]]):
        with pytest.raises(ValueError, match="positions"):
            env.reset(options={"positions": bad})
    with pytest.raises(TypeError, match="positions"):           # not numbers: a wrong type
        env.reset(options={"positions": "abc"})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"position": wanted})


def test_truncation_at_max_steps():
    cfg = CONFIG.replace(max_steps=5)
    env = ChaseEnv(cfg, seed=0)
    # chasers far away and standing still: the prey never approaches them, so no capture
    env.reset(options={"positions": pos([3.5, 3.5], [0.0, 0.0], [0.2, 0.1])})
    zero = {agent: np.zeros(2) for agent in AGENTS}
    for step in range(1, 6):
        _, rewards, terms, truncs, infos = env.step(zero)
        assert not any(terms.values())
        assert all(truncs.values()) == (step == 5)
        assert rewards["chaser_A"] == CONFIG.reward_neither
    assert env.done and infos["chaser_A"]["step"] == 5
    with pytest.raises(RuntimeError, match="truncated"):
        env.step(zero)
    env.reset()                                                     # a new episode is fine
    env.step(zero)


def test_capture_ends_the_episode():
    # p = exp(-0.02) = 0.98: the first step captures for almost every seed
    start = pos([3.5, 3.5], [3.49, 3.5], [3.51, 3.5])
    zero = {agent: np.zeros(2) for agent in AGENTS}
    env = ChaseEnv()
    for seed in range(50):
        env.reset(seed=seed, options={"positions": start})
        _, rewards, terms, truncs, infos = env.step(zero)
        if terms["chaser_A"]:
            break
    assert terms == {a: True for a in AGENTS} and truncs == {a: False for a in AGENTS}
    assert rewards == {a: CONFIG.reward_capture for a in AGENTS}
    info = infos["chaser_B"]
    assert info["captured"] and info["case"] == CASE_1
    assert info["capture_probability"] == pytest.approx(math.exp(-0.02))
    np.testing.assert_allclose(info["distances"], [0.01, 0.01, 0.02], atol=1e-12)
    np.testing.assert_array_equal(env.state(), start)               # nobody moved, prey caught
    with pytest.raises(RuntimeError, match="captured"):
        env.step(zero)


def test_env_capture_rate_matches_probability():
    """Zero actions from a case-1 start: capture rate over n = 2000 seeds within 4 s.e. of e^-1."""
    start = pos([3.5, 3.5], [3.0, 3.5], [4.0, 3.5])
    env = ChaseEnv()
    zero = {agent: np.zeros(2) for agent in AGENTS}
    n = 2000
    captures = 0
    for seed in range(n):
        env.reset(seed=seed, options={"positions": start})
        captures += env.step(zero)[2]["chaser_A"]
    p = math.exp(-1.0)
    assert abs(captures / n - p) < 4 * math.sqrt(p * (1 - p) / n)


def test_step_before_reset_and_state_before_reset():
    env = ChaseEnv(seed=0)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step({agent: np.zeros(2) for agent in AGENTS})
    with pytest.raises(RuntimeError, match="reset"):
        env.state()


@pytest.mark.parametrize("actions, agent, problem", [
    ({"chaser_A": np.zeros(2)}, "chaser_B", "no entry"),
    ({"chaser_A": np.zeros(2), "chaser_B": np.zeros(2), "prey": np.zeros(2)}, "prey", "unknown"),
    ({"chaser_A": np.zeros(3), "chaser_B": np.zeros(2)}, "chaser_A", "shape"),
    ({"chaser_A": np.zeros(2), "chaser_B": np.zeros((1, 2))}, "chaser_B", "shape"),
    ({"chaser_A": np.zeros(2), "chaser_B": [np.nan, 0.0]}, "chaser_B", "finite"),
    ({"chaser_A": [np.inf, 0.0], "chaser_B": np.zeros(2)}, "chaser_A", "finite"),
    ({"chaser_A": [0.8, 0.7], "chaser_B": np.zeros(2)}, "chaser_A", "max_move"),
    ({"chaser_A": np.zeros(2), "chaser_B": ["a", "b"]}, "chaser_B", "numeric"),
])
def test_bad_actions_raise_and_leave_the_env_unchanged(actions, agent, problem):
    env = ChaseEnv(seed=3)
    env.reset()
    before = env.state()
    error = TypeError if problem == "numeric" else ValueError      # strings: a wrong type
    with pytest.raises(error, match=problem) as info:
        env.step(actions)
    assert agent in str(info.value)
    # nothing moved and no random number was used
    assert np.array_equal(env.state(), before) and env.steps == 0
    reference = ChaseEnv(seed=3)
    reference.reset()
    good = {a: np.array([0.2, 0.1]) for a in AGENTS}
    env.step(good)
    reference.step(good)
    assert np.array_equal(env.state(), reference.state())


def test_actions_on_the_rim_are_accepted_and_not_a_dict_rejected():
    env = ChaseEnv(seed=0)
    env.reset()
    env.step({"chaser_A": np.array([1.0 + 5e-10, 0.0]), "chaser_B": np.array([0.0, -1.0])})
    with pytest.raises(TypeError, match="dict"):
        env.step([np.zeros(2), np.zeros(2)])


def test_config_and_render_mode_are_checked():
    with pytest.raises(TypeError):
        ChaseEnv(config={"world_size": 7.0})
    with pytest.raises(ValueError, match="render_mode"):
        ChaseEnv(render_mode="human")
    env = ChaseEnv(seed=0, render_mode="ansi")
    env.reset()
    assert "prey" in env.render()
    assert ChaseEnv().render() is None


# ------------------------------------------------- the move made (open choice 14)
@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (2,), elements=st.floats(-1, 1)), st.floats(-5, 5),
       st.floats(0, 0.5))
def test_executed_move_is_the_displacement_of_apply_move(action, z, noise):
    config = ChaseConfig(action_noise=noise)
    assume(np.hypot(*action) <= 1.0)
    move = executed_move(action, z, config)
    length = float(np.hypot(*move))
    assert length <= config.max_move + 1e-12
    start = np.array([3.0, 3.5])          # far from the edges: no wrap for a move <= 1
    assert np.array_equal(apply_move(start, action, z, config), start + move)
    if np.any(action != 0) and length > 0:
        # the direction of the chosen action, the noisy length
        cos = float((move / length) @ (action / float(np.hypot(*action))))
        assert cos == pytest.approx(1.0, abs=1e-9)
        want = min(max(float(np.hypot(*action)) + noise * z, 0.0), 1.0)
        assert length == pytest.approx(want, abs=1e-12)
    if not np.any(action):
        assert np.array_equal(move, [0.0, 0.0])


def test_step_reports_the_moves_made():
    env = ChaseEnv(ChaseConfig(), seed=3)
    env.reset(options={"positions": [[3.0, 3.0], [1.5, 1.5], [5.0, 5.0]]})
    actions = {AGENTS[0]: np.array([0.6, 0.0]), AGENTS[1]: np.array([0.0, -0.3])}
    _, _, _, _, infos = env.step(actions)
    for name, start in zip(AGENTS, ([1.5, 1.5], [5.0, 5.0])):
        made = infos[name]["executed_action"]
        assert np.allclose(start + made, infos[name]["positions"][AGENTS.index(name) + 1])
        assert not np.array_equal(made, actions[name])          # the noise changed the length


# ------------------------------------------------- B sees A's move (open choice 6)
START = np.array([[3.0, 3.0], [1.5, 1.5], [5.0, 5.0]])


def test_b_decides_from_the_positions_after_a_s_move():
    env = ChaseEnv(ChaseConfig(decision_order="a_then_b"), seed=4)
    obs, _ = env.reset(options={"positions": START})
    a = np.array([0.7, 0.2])
    seen = env.observe_after_a(a)
    # B's own view of the prey has not changed; its view of A has
    assert np.array_equal(seen[:2], obs[AGENTS[1]][:2])
    assert not np.array_equal(seen[2:], obs[AGENTS[1]][2:])
    _, _, _, _, infos = env.step({AGENTS[0]: a, AGENTS[1]: np.array([0.0, 0.5])})
    after = infos[AGENTS[0]]["positions"]
    # A moved exactly where B saw it (A does not move again in the step)
    assert np.array_equal(seen[2:], minimal_image(after[1] - START[2], 7.0))


def test_b_sees_a_keeps_the_stream_contract():
    """The same draws in the same order: with the same actions, both orders give the same
    positions, rewards and moves, step after step."""
    rng = np.random.default_rng(0)
    together = ChaseEnv(ChaseConfig(), seed=9)
    in_turn = ChaseEnv(ChaseConfig(decision_order="a_then_b"), seed=9)
    together.reset()
    in_turn.reset()
    for _ in range(20):
        acts = {name: rng.uniform(-0.7, 0.7, 2) for name in AGENTS}
        in_turn.observe_after_a(acts[AGENTS[0]])
        one = together.step(acts)
        two = in_turn.step(acts)
        assert one[1] == two[1]
        assert np.array_equal(one[4][AGENTS[1]]["positions"], two[4][AGENTS[1]]["positions"])
        if together.done:
            break


def test_b_sees_a_protocol_errors_name_the_call():
    env = ChaseEnv(ChaseConfig(decision_order="a_then_b"), seed=1)
    with pytest.raises(RuntimeError, match="before reset"):
        env.observe_after_a([0.1, 0.0])
    env.reset()
    both = {AGENTS[0]: np.array([0.1, 0.0]), AGENTS[1]: np.array([0.0, 0.1])}
    with pytest.raises(RuntimeError, match="observe_after_a"):
        env.step(both)
    with pytest.raises(ValueError, match="max_move"):
        env.observe_after_a([2.0, 0.0])
    env.observe_after_a([0.1, 0.0])
    with pytest.raises(RuntimeError, match="twice"):
        env.observe_after_a([0.1, 0.0])
    with pytest.raises(ValueError, match="is not the action"):
        env.step({AGENTS[0]: np.array([0.2, 0.0]), AGENTS[1]: both[AGENTS[1]]})
    env.step(both)
    together = ChaseEnv(ChaseConfig(), seed=1)
    together.reset()
    with pytest.raises(RuntimeError, match="simultaneous"):
        together.observe_after_a([0.1, 0.0])


def test_parallel_apis_refuse_b_sees_a():
    pytest.importorskip("pettingzoo")
    from chasebook.envs.gym_env import ChaseSingleAgentEnv
    from chasebook.envs.pettingzoo_env import ChaseParallelEnv

    config = ChaseConfig(decision_order="a_then_b")
    for make in (ChaseParallelEnv, ChaseSingleAgentEnv):
        with pytest.raises(ValueError, match="decision_order must be 'simultaneous'"):
            make(config)
