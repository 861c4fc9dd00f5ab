"""Tests of the normalized Gaussian network (§2.3, eqs. 2-8 of Tamakoshi & Ishii (2002))."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from chasebook.model.ngnet import NGnet, activations, gradients, log_gaussians, predict, sgd_step

HYP = settings(max_examples=80, deadline=None)


def random_net(seed: int, m: int = 6, n: int = 3, d: int = 1) -> NGnet:
    """A network with random centres, widths and weights (non-zero weights: with w = 0 the
    centre and alpha gradients vanish and a gradient check would prove nothing)."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1.0, 1.0, size=(m, n))
    alphas = rng.uniform(0.5, 4.0, size=m)
    weights = rng.normal(0.0, 1.0, size=(m, d))
    return NGnet(centres, alphas, weights)


def energy(net: NGnet, x, d) -> float:
    """E = |d - y|^2 / 2 of eq. 4, from the forward pass only."""
    y = predict(x[None], net.centres, net.alphas, net.weights)[0]
    return 0.5 * float(np.sum((d - y) ** 2))


def central_difference(net: NGnet, x, d, name: str, h: float = 1e-6) -> np.ndarray:
    param = getattr(net, name)
    grad = np.zeros_like(param)
    for idx in np.ndindex(param.shape):
        old = param[idx]
        param[idx] = old + h
        e_plus = energy(net, x, d)
        param[idx] = old - h
        e_minus = energy(net, x, d)
        param[idx] = old
        grad[idx] = (e_plus - e_minus) / (2 * h)
    return grad


# ------------------------------------------------------------------------- eqs. 6-8 vs FD
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("d_out", [1, 2])
def test_gradients_of_eqs_6_to_8_match_central_differences(seed, d_out):
    """Analytic eqs. 6-8 against central differences of E = |d - y|^2 / 2.

    With h = 1e-6 the truncation error of a central difference is O(h^2 E''') ~ 1e-12 and the
    rounding error O(eps E / h) ~ 1e-10, so a relative tolerance of 1e-6 (with an absolute
    floor of 1e-8 times the largest gradient) leaves three orders of magnitude of margin while
    any wrong sign, factor or missing term (e.g. the N / alpha of eq. 7) fails by O(1).
    """
    net = random_net(seed, m=6, n=3, d=d_out)
    rng = np.random.default_rng(100 + seed)
    x = rng.uniform(-1.0, 1.0, size=3)
    d = rng.normal(0.0, 1.0, size=d_out)
    g = net.gradients(x, d)
    for name, analytic in (("centres", g.centres), ("alphas", g.alphas),
                           ("weights", g.weights)):
        numeric = central_difference(net, x, d, name)
        scale = np.max(np.abs(numeric))
        assert scale > 1e-4, f"{name}: gradient too small for the check to mean anything"
        np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-8 * scale,
                                   err_msg=name)


def test_gradient_formulas_written_out_as_in_the_paper():
    """Eqs. 6-8 term by term, with N_i and y from the forward pass."""
    net = random_net(7, m=5, n=4, d=2)
    rng = np.random.default_rng(8)
    x, d = rng.normal(size=4) * 0.5, rng.normal(size=2)
    n_i = net.activations(x)
    y = net.predict(x)
    g = net.gradients(x, d)
    s = (net.weights - y) @ (y - d)                 # sum_j (y_j - d_j)(w_ij - y_j)
    diff = x - net.centres
    np.testing.assert_allclose(g.centres, (diff * n_i[:, None] * net.alphas[:, None])
                               * s[:, None], rtol=1e-12)                         # eq. 6
    np.testing.assert_allclose(g.alphas, 0.5 * n_i * (np.sum(diff ** 2, axis=1)
                                                      - 4 / net.alphas) * (-s), rtol=1e-12)
    np.testing.assert_allclose(g.weights, np.outer(n_i, y - d), rtol=1e-12)     # eq. 8
    np.testing.assert_allclose(g.output, y, rtol=1e-14)
    np.testing.assert_allclose(g.activations, n_i, rtol=1e-14)


# ------------------------------------------------------------------------- normalisation
@HYP
@given(seed=st.integers(0, 2 ** 32 - 1),
       x=arrays(np.float64, (5, 6), elements=st.floats(-1e3, 1e3, allow_nan=False)))
def test_activations_sum_to_one_anywhere_without_warnings(seed, x):
    """Sum_i N_i(x) = 1 (eq. 2) even where every g_i underflows (|x| ~ 1e3 in 6-D)."""
    net = random_net(seed % 1000, m=8, n=6)
    net.alphas[:] = np.random.default_rng(seed).uniform(0.5, 50.0, size=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            act = net.activations(x)
            y = net.predict(x)
    assert act.shape == (5, 8)
    assert np.all(np.isfinite(act)) and np.all(act >= 0)
    np.testing.assert_allclose(act.sum(axis=-1), 1.0, rtol=0, atol=1e-12)
    # y is a convex combination of the w_i
    assert np.all(np.isfinite(y))
    assert np.all(y >= net.weights.min() - 1e-12) and np.all(y <= net.weights.max() + 1e-12)


def test_far_input_picks_the_unit_with_the_largest_log_gaussian():
    """Far from every centre the naive ratio is 0/0; the log-domain ratio is the unit whose
    exponent decays slowest (one-hot), not NaN."""
    net = random_net(3, m=4, n=6)
    x = np.full(6, 1e3)
    with np.errstate(under="ignore"):
        assert np.all(np.exp(net.log_gaussians(x)) == 0.0)     # every g_i underflows
    act = net.activations(x)
    assert np.argmax(act) == np.argmax(net.log_gaussians(x))
    assert act.max() == pytest.approx(1.0)


def naive_predict(net: NGnet, x: np.ndarray) -> np.ndarray:
    """Eqs. 2-3 typed out: (2 pi)^(-N/2) sigma^-N exp(-|x - mu|^2 / 2 sigma^2), ratio, sum."""
    n = net.input_dim
    sigma = net.alphas ** -0.5
    out = []
    for xk in x:
        g = np.array([(2 * np.pi) ** (-n / 2) * sigma[i] ** (-n)
                      * np.exp(-np.sum((xk - net.centres[i]) ** 2) / (2 * sigma[i] ** 2))
                      for i in range(net.n_units)])
        out.append((g / g.sum()) @ net.weights)
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("n_in", [1, 2, 6])
def test_predict_equals_the_naive_formula_of_eqs_2_3(seed, n_in):
    net = random_net(seed, m=7, n=n_in, d=2)
    x = np.random.default_rng(seed + 10).uniform(-1.5, 1.5, size=(20, n_in))
    np.testing.assert_allclose(net.predict(x), naive_predict(net, x), rtol=1e-12, atol=1e-14)
    # log_gaussians is log of the naive g_i
    sigma = net.sigmas
    g0 = ((2 * np.pi) ** (-n_in / 2) * sigma ** (-n_in)
          * np.exp(-np.sum((x[0] - net.centres) ** 2, axis=1) / (2 * sigma ** 2)))
    np.testing.assert_allclose(net.log_gaussians(x[0]), np.log(g0), rtol=1e-12)


def test_shapes_of_batched_inputs():
    net = random_net(0, m=5, n=2, d=3)
    x = np.zeros((4, 7, 2))
    assert net.predict(x).shape == (4, 7, 3)
    assert net.activations(x).shape == (4, 7, 5)
    assert net.predict(np.zeros(2)).shape == (3,)
    np.testing.assert_array_equal(net(x), net.predict(x))


# ------------------------------------------------------------------------------ learning
@pytest.mark.parametrize("seed", range(5))
def test_update_decreases_error_for_small_rho(seed):
    net = random_net(seed, m=6, n=3, d=2)
    rng = np.random.default_rng(seed + 50)
    x, d = rng.uniform(-1, 1, 3), rng.normal(size=2) * 2
    e0 = net.error(x, d)
    g = net.gradients(x, d)
    sq_norm = sum(float(np.sum(a ** 2)) for a in (g.centres, g.alphas, g.weights))
    rho = 1e-5
    y_before = net.update(x, d, rho).output
    np.testing.assert_array_equal(y_before, g.output)
    e1 = net.error(x, d)
    assert e1 < e0
    # first order: E decreases by rho |grad E|^2 (eq. 5 is steepest descent)
    assert (e0 - e1) / rho == pytest.approx(sq_norm, rel=1e-3)


def test_repeated_updates_fit_one_target():
    net = random_net(11, m=5, n=2, d=1)
    x, d = np.array([0.3, -0.2]), np.array([2.5])
    errors = [net.error(x, d)]
    for _ in range(200):
        net.update(x, d, 0.1)
        errors.append(net.error(x, d))
    assert errors[-1] < 1e-3 * errors[0]


def test_alpha_floor_holds_and_floored_units_are_counted():
    net = random_net(5, m=8, n=3, d=1)
    rng = np.random.default_rng(6)
    x, d = rng.uniform(-1, 1, 3), np.array([10.0])
    floor, rho = 0.2, 50.0
    g = net.gradients(x, d)
    proposed = net.alphas - rho * g.alphas
    expected_floored = int(np.sum(proposed < floor))
    assert 0 < expected_floored < net.n_units, "test set-up must floor some but not all units"
    before = net.alphas.copy()
    step = net.update(x, d, rho, alpha_floor=floor)
    assert np.all(net.alphas >= floor)
    assert step.floored == expected_floored
    low = proposed < floor
    np.testing.assert_array_equal(net.alphas[low], floor)
    np.testing.assert_array_equal(net.alphas[~low], proposed[~low])
    assert not np.array_equal(before, net.alphas)


def test_no_flooring_reports_zero():
    net = random_net(5, m=8, n=3, d=1)
    assert net.update(np.zeros(3), np.array([0.1]), 1e-4, alpha_floor=1e-3).floored == 0


@pytest.mark.parametrize("learn_centres, learn_alphas", [(False, True), (True, False),
                                                         (False, False)])
def test_learn_flags_freeze_centres_or_alphas(learn_centres, learn_alphas):
    net = random_net(9, m=6, n=3, d=1)
    c0, a0, w0 = net.centres.copy(), net.alphas.copy(), net.weights.copy()
    step = net.update(np.array([0.1, 0.2, -0.3]), np.array([3.0]), 0.5,
                      learn_centres=learn_centres, learn_alphas=learn_alphas)
    assert np.array_equal(net.centres, c0) == (not learn_centres)
    assert np.array_equal(net.alphas, a0) == (not learn_alphas)
    assert not np.array_equal(net.weights, w0)        # eq. 8 always applies
    if not learn_alphas:
        assert step.floored == 0


def test_update_uses_gradients_at_the_old_parameters():
    net = random_net(12, m=5, n=3, d=1)
    x, d, rho = np.array([0.2, 0.1, -0.4]), np.array([1.5]), 0.3
    g = net.gradients(x, d)
    expected = (net.centres - rho * g.centres, net.alphas - rho * g.alphas,
                net.weights - rho * g.weights)
    net.update(x, d, rho, alpha_floor=1e-12)
    for got, want in zip((net.centres, net.alphas, net.weights), expected):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)


# ------------------------------------------------------------------------- batched kernel
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_sgd_step_equals_single_updates_bitwise(seed):
    p, m, n, dd = 7, 10, 6, 1
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1, 1, (p, m, n))
    alphas = rng.uniform(0.05, 5.0, (p, m))
    weights = rng.normal(size=(p, m, dd))
    x = rng.uniform(-1, 1, (p, n))
    d = rng.normal(size=(p, dd)) * 3
    rho = rng.uniform(0.05, 2.0, p)       # one learning coefficient per network
    singles = [NGnet(centres[k], alphas[k], weights[k]) for k in range(p)]
    y, floored = sgd_step(x, d, centres, alphas, weights, rho, alpha_floor=0.1)
    for k, net in enumerate(singles):
        y_k, floored_k = net.update(x[k], d[k], float(rho[k]), alpha_floor=0.1)
        assert np.array_equal(y[k], y_k)
        assert np.array_equal(centres[k], net.centres)
        assert np.array_equal(alphas[k], net.alphas)
        assert np.array_equal(weights[k], net.weights)
        assert floored[k] == floored_k
    assert floored.sum() > 0, "the set-up should exercise the floor"


def test_kernels_accept_any_leading_batch_shape():
    rng = np.random.default_rng(3)
    centres = rng.uniform(-1, 1, (2, 3, 5, 4))
    alphas = rng.uniform(0.5, 3.0, (2, 3, 5))
    weights = rng.normal(size=(2, 3, 5, 2))
    x = rng.uniform(-1, 1, (2, 3, 4))
    d = rng.normal(size=(2, 3, 2))
    flat = [a.reshape((6,) + a.shape[2:]).copy() for a in (centres, alphas, weights)]
    out = predict(x[..., None, :], centres, alphas, weights)
    assert out.shape == (2, 3, 1, 2)
    np.testing.assert_array_equal(
        out.reshape(6, 1, 2), predict(x.reshape(6, 1, 4), *flat))
    g = gradients(x, d, centres, alphas, weights)
    assert g.centres.shape == centres.shape and g.alphas.shape == alphas.shape
    sgd_step(x, d, centres, alphas, weights, 0.1, alpha_floor=1e-2)
    sgd_step(x.reshape(6, 4), d.reshape(6, 2), *flat, 0.1, alpha_floor=1e-2)
    for a, b in zip((centres, alphas, weights), flat):
        assert np.array_equal(a.reshape(b.shape), b)
    assert activations(x[..., None, :], centres, alphas).shape == (2, 3, 1, 5)
    assert log_gaussians(x[..., None, :], centres, alphas).shape == (2, 3, 1, 5)


# ---------------------------------------------------------------------- construction, errors
def test_random_constructor():
    net = NGnet.random(4, 3, 2, rng=np.random.default_rng(0), low=-2, high=2, sigma=0.25,
                       weight=0.5)
    assert (net.n_units, net.input_dim, net.output_dim) == (4, 3, 2)
    assert np.all((net.centres >= -2) & (net.centres <= 2))
    np.testing.assert_allclose(net.alphas, 16.0)
    np.testing.assert_allclose(net.sigmas, 0.25)
    assert np.all(net.weights == 0.5)
    same = NGnet.random(4, 3, 2, rng=np.random.default_rng(0), low=-2, high=2, sigma=0.25)
    assert np.array_equal(net.centres, same.centres)


def test_copy_and_state_dict_are_independent():
    net = random_net(0)
    clone = NGnet.from_state_dict(net.state_dict())
    other = net.copy()
    net.weights += 1.0
    assert not np.array_equal(net.weights, clone.weights)
    assert np.array_equal(clone.weights, other.weights)
    with pytest.raises(ValueError, match="missing"):
        NGnet.from_state_dict({"centres": net.centres, "alphas": net.alphas})


@pytest.mark.parametrize("centres, alphas, weights, match", [
    (np.zeros(3), np.ones(3), np.zeros(3), "centres"),
    (np.zeros((0, 2)), np.ones(0), np.zeros(0), "centres"),
    (np.zeros((3, 2)), np.ones(2), np.zeros(3), "alphas"),
    (np.zeros((3, 2)), np.ones(3), np.zeros((2, 1)), "weights"),
    (np.zeros((3, 2)), np.ones(3), np.zeros((3, 0)), "weights"),
    (np.full((3, 2), np.nan), np.ones(3), np.zeros(3), "centres"),
    (np.zeros((3, 2)), np.array([1.0, np.inf, 1.0]), np.zeros(3), "alphas"),
    (np.zeros((3, 2)), np.ones(3), np.array([0.0, np.nan, 0.0]), "weights"),
    (np.zeros((3, 2)), np.array([1.0, 0.0, 1.0]), np.zeros(3), "alphas"),
    (np.zeros((3, 2)), np.array([1.0, -1.0, 1.0]), np.zeros(3), "alphas"),
])
def test_constructor_rejects_bad_parameters(centres, alphas, weights, match):
    with pytest.raises(ValueError, match=match):
        NGnet(centres, alphas, weights)


def test_bad_inputs_raise_value_error():
    net = random_net(0, m=4, n=3, d=1)
    for bad in (np.zeros(2), np.zeros((5, 4)), 1.0, np.array([0.0, np.nan, 0.0]),
                np.array([[0.0, 0.0, np.inf]])):
        with pytest.raises(ValueError):
            net.predict(bad)
        with pytest.raises(ValueError):
            net.activations(bad)
    with pytest.raises(ValueError, match="x must have shape"):
        net.update(np.zeros(4), np.zeros(1), 0.1)
    with pytest.raises(ValueError, match="d must have shape"):
        net.update(np.zeros(3), np.zeros(2), 0.1)
    with pytest.raises(ValueError, match="finite"):
        net.update(np.zeros(3), np.array([np.nan]), 0.1)
    with pytest.raises(ValueError, match="finite"):
        net.gradients(np.array([0.0, np.nan, 0.0]), np.zeros(1))
    for rho in (0.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="rho"):
            net.update(np.zeros(3), np.zeros(1), rho)
    with pytest.raises(ValueError, match="n_units"):
        NGnet.random(0, 3, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="sigma"):
        NGnet.random(3, 3, rng=np.random.default_rng(0), sigma=0.0)
    with pytest.raises(ValueError, match="high"):
        NGnet.random(3, 3, rng=np.random.default_rng(0), low=1.0, high=1.0)
