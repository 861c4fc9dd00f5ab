"""chasebook.study.stats: known answers (t and normal quantiles from the tables, Clopper-Pearson's
defining tail sums, Holm on the textbook example, sign flips counted by hand), the intervals
against straightforward re-implementations, coverage on normal data, and the stability
measures against the relapse rule of chasebook.study.experiments."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from chasebook.study import annealing as study
from chasebook.study import stats as S
from chasebook.study.experiments import relapse_count
from chasebook.study.sweep import bootstrap_ci


# ------------------------------------------------------------------------ special functions
@pytest.mark.parametrize("df, p, expected", [
    (1, 0.975, 12.706205), (2, 0.90, 1.885618), (4, 0.995, 4.604095), (9, 0.975, 2.262157),
    (19, 0.975, 2.093024), (30, 0.95, 1.697261), (120, 0.975, 1.979930), (9, 0.025, -2.262157),
])
def test_t_quantiles_match_the_printed_table(df, p, expected):
    assert S.t_quantile(p, df) == pytest.approx(expected, abs=1e-6)


def test_t_tends_to_the_normal_and_normal_quantiles_are_exact():
    assert S.t_quantile(0.975, 1e8) == pytest.approx(1.959963984540054, abs=1e-6)
    assert S.normal_quantile(0.975) == pytest.approx(1.959963984540054, abs=1e-14)
    assert S.normal_quantile(0.5) == 0.0
    assert S.normal_quantile(1e-10) == pytest.approx(-6.361340902404056, rel=1e-13)
    assert S.normal_cdf(1.959963984540054) == pytest.approx(0.975, abs=1e-15)


@settings(max_examples=60)
@given(st.floats(0.001, 0.999), st.floats(0.5, 200))
def test_t_cdf_inverts_t_quantile(p, df):
    assert S.t_cdf(S.t_quantile(p, df), df) == pytest.approx(p, abs=1e-11)


@settings(max_examples=60)
@given(st.floats(0.05, 30), st.floats(0.05, 30), st.floats(0, 1))
def test_incomplete_beta_symmetry(a, b, x):
    assert S.betainc(a, b, x) == pytest.approx(1 - S.betainc(b, a, 1 - x), abs=1e-12)


def test_incomplete_beta_closed_forms():
    for x in (0.0, 0.1, 0.5, 0.93, 1.0):
        assert S.betainc(1, 1, x) == pytest.approx(x, abs=1e-15)
        assert S.betainc(3.5, 1, x) == pytest.approx(x ** 3.5, abs=1e-14)
        assert S.betainc(1, 2.5, x) == pytest.approx(1 - (1 - x) ** 2.5, abs=1e-14)


def _binom_tail(k, n, p, upper):
    terms = range(k, n + 1) if upper else range(0, k + 1)
    return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in terms)


@settings(max_examples=60)
@given(st.integers(1, 40), st.data(), st.floats(0.01, 0.99))
def test_binomial_cdf_and_test_match_the_sums(n, data, p):
    k = data.draw(st.integers(0, n))
    assert S.binom_cdf(k, n, p) == pytest.approx(_binom_tail(k, n, p, False), abs=1e-12)
    assert S.binomial_test(k, n, p) == pytest.approx(_binom_tail(k, n, p, True), abs=1e-12)


# ----------------------------------------------------------------------------- rate intervals
def test_clopper_pearson_known_values():
    assert S.clopper_pearson_interval(0, 10) == pytest.approx((0.0, 1 - 0.025 ** 0.1))
    assert S.clopper_pearson_interval(10, 10) == pytest.approx((0.025 ** 0.1, 1.0))
    assert S.clopper_pearson_interval(5, 10) == pytest.approx((0.187086, 0.812914), abs=1e-6)
    assert S.clopper_pearson_interval(1, 10) == pytest.approx((0.002529, 0.445016), abs=1e-6)


@settings(max_examples=40)
@given(st.integers(1, 30), st.data(), st.sampled_from([0.9, 0.95, 0.99]))
def test_clopper_pearson_ends_solve_their_tail_equations(n, data, level):
    k = data.draw(st.integers(0, n))
    low, high = S.clopper_pearson_interval(k, n, level)
    alpha = 1 - level
    if k > 0:
        assert _binom_tail(k, n, low, True) == pytest.approx(alpha / 2, abs=1e-10)
    if k < n:
        assert _binom_tail(k, n, high, False) == pytest.approx(alpha / 2, abs=1e-10)
    w_low, w_high = S.wilson_interval(k, n, level)
    assert 0 <= low <= k / n <= high <= 1 and 0 <= w_low <= w_high <= 1


@pytest.mark.parametrize("level", [0.9, 0.95, 0.99])
def test_wilson_matches_the_study_at_its_levels(level):
    for k in (0, 3, 10):
        assert S.wilson_interval(k, 10, level) == pytest.approx(
            study.wilson_interval(k, 10, level), abs=1e-12)


def test_rate_inputs_are_checked():
    for bad in ((11, 10), (-1, 10), (1, 0)):
        with pytest.raises(ValueError):
            S.clopper_pearson_interval(*bad)
    for bad in ((1.5, 10), (True, 10), (1, 10.0)):
        with pytest.raises(TypeError):
            S.clopper_pearson_interval(*bad)
    with pytest.raises(ValueError, match="level"):
        S.wilson_interval(1, 10, 1.5)


# -------------------------------------------------------------------------- mean intervals
X = np.array([16.1, 19.4, 20.0, 20.4, 20.8, 22.6, 22.7, 24.7, 29.0, 41.6])


def test_t_interval_by_hand():
    half = 2.262157162798205 * X.std(ddof=1) / math.sqrt(10)
    assert S.t_interval(X) == pytest.approx((X.mean() - half, X.mean() + half), rel=1e-12)


def test_percentile_is_the_sweeps_bootstrap():
    assert S.percentile_interval(X, seed=3) == pytest.approx(bootstrap_ci(X, seed=3), rel=1e-12)


def _reference(x, method, level, n_boot, seed):
    """The textbook formulas, resample by resample (same draws as chasebook.study.stats)."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(n_boot, x.size))
    m, n, alpha = x.mean(), x.size, 1 - level
    means = x[idx].mean(axis=1)
    if method == "bca":
        z0 = S.normal_quantile((np.sum(means < m - 1e-12) + 0.5 * np.sum(
            np.abs(means - m) <= 1e-12)) / n_boot)
        d = x - m
        a = np.sum(d ** 3) / (6 * np.sum(d ** 2) ** 1.5)
        qs = [S.normal_cdf(z0 + (z0 + z) / (1 - a * (z0 + z)))
              for z in (S.normal_quantile(alpha / 2), S.normal_quantile(1 - alpha / 2))]
        return tuple(np.quantile(means, qs))
    se = x[idx].std(axis=1, ddof=1) / math.sqrt(n)
    t = (means - m) / se
    lo, hi = np.quantile(t, [alpha / 2, 1 - alpha / 2])
    s = x.std(ddof=1) / math.sqrt(n)
    return m - hi * s, m - lo * s


@pytest.mark.parametrize("method", ["bca", "studentized"])
@pytest.mark.parametrize("level", [0.9, 0.95])
def test_bca_and_studentized_follow_the_textbook(method, level):
    x = np.random.default_rng(7).lognormal(size=12)
    got = S.mean_interval(x, method, level, n_boot=4000, seed=5)
    assert got == pytest.approx(_reference(x, method, level, 4000, 5), rel=1e-9)


@settings(max_examples=25)
@given(st.lists(st.floats(-50, 50), min_size=3, max_size=12), st.floats(0.1, 10),
       st.floats(-100, 100), st.sampled_from(S.METHODS))
@example([0.0, 0.0, 1.0], 1.0, 2.0, "studentized")   # resamples of one value: no spread
@example([0.0, 0.0, 1.0], 1.875, 0.0, "studentized")  # ... and an end near the t* clip
def test_intervals_move_with_the_data(values, scale, shift, method):
    x = np.array(values)
    if np.ptp(x) < 1e-3:
        return
    lo, hi = S.mean_interval(x, method, n_boot=300, seed=1)
    lo2, hi2 = S.mean_interval(scale * x + shift, method, n_boot=300, seed=1)
    # absolute on the data's scale, and relative to the interval's own size (a sample with
    # ties can send the bootstrap-t's ends out to its clip of 1e12 standard errors)
    tol = 1e-6 * (1 + abs(shift) + scale * np.abs(x).max()) + 1e-12 * max(abs(lo2), abs(hi2))
    assert lo <= hi
    assert lo2 == pytest.approx(scale * lo + shift, abs=tol)
    assert hi2 == pytest.approx(scale * hi + shift, abs=tol)


def test_degenerate_samples_bounds_and_checks():
    for method in S.METHODS:
        assert S.mean_interval([3.0, 3.0, 3.0], method) == (3.0, 3.0)
    tied = np.array([200.0] * 9 + [20.0])
    lo, hi = S.mean_interval(tied, "studentized", bounds=(0, 200))
    assert 0 <= lo <= tied.mean() <= hi == 200
    for bad in ([1.0], [1.0, math.nan], [[1.0, 2.0]]):
        with pytest.raises(ValueError):
            S.mean_interval(bad)
    with pytest.raises(ValueError, match="method"):
        S.mean_interval(X, "wald")
    with pytest.raises(ValueError, match="bounds"):
        S.mean_interval(X, bounds=(0, 10))


# ---------------------------------------------------------------------- coverage simulation
def test_t_interval_covers_normal_data_at_its_level():
    truth = {"normal": np.random.default_rng(0).normal(size=5000)}
    out = S.coverage_simulation(truth, "t", n=10, reps=4000, seed=1)
    assert out["coverage"].iloc[0] == pytest.approx(0.95, abs=0.012)


def test_bootstrap_methods_on_normal_and_skewed_truths():
    rng = np.random.default_rng(2)
    cells = {"normal": rng.normal(size=3000), "lognormal": rng.lognormal(0, 1, size=3000)}
    out = S.coverage_simulation(cells, n=10, reps=1500, n_boot=500, seed=3).set_index(
        ["cell", "method"])["coverage"]
    # the percentile bootstrap is too narrow at n = 10 (about 0.91 on normal data) ...
    assert out["normal", "percentile"] < 0.935 < out["normal", "t"]
    assert out["normal", "studentized"] == pytest.approx(0.95, abs=0.02)
    # ... and right skew costs every method, the bootstrap-t least
    assert out["lognormal", "studentized"] > out["lognormal", "t"] > \
        out["lognormal", "percentile"]


def test_coverage_simulation_is_seeded_and_reads_tables():
    table = study.load_table("annealing_map")
    a = S.coverage_simulation(table, n=10, reps=40, n_boot=100, seed=4)
    b = S.coverage_simulation(table, n=10, reps=40, n_boot=100, seed=4)
    pd.testing.assert_frame_equal(a, b)
    assert len(a) == table["cell"].nunique() * len(S.METHODS)
    assert set(a["class"]) <= set(S.CELL_CLASSES)
    assert np.all((a["miss_low"] + a["miss_high"] + a["coverage"]).round(12) == 1)
    by_class = S.coverage_by_class(a)
    assert by_class["cells"].sum() == len(a)
    with pytest.raises(ValueError, match="method"):
        S.coverage_simulation({"x": X}, "wald")
    with pytest.raises(ValueError, match="reps"):
        S.coverage_simulation({"x": X}, reps=0)


def test_the_recommended_method_is_the_simulations_choice():
    """Re-run on the committed map's right-skewed cells: the chosen method covers best."""
    samples, classes = S.cell_samples(study.load_table("annealing_map"))
    skewed = {k: v for k, v in samples.items() if classes[k] == "right-skewed"}
    if not skewed:
        pytest.skip("no right-skewed cell in the committed map")
    runs = [S.coverage_simulation(skewed, n=n, reps=300, n_boot=500, seed=n, classes=classes)
            for n in (10, 20)]
    by_class = S.coverage_by_class(*runs)
    for n, group in by_class.groupby("n"):
        assert group.sort_values("coverage")["method"].iloc[-1] == S.RECOMMENDED, n
    reaching = S.methods_reaching(by_class, target=0.0)
    assert reaching[10][0] == S.RECOMMENDED and set(reaching[20]) == set(S.METHODS)


def test_classification_rule():
    assert S.classify_cell([5, 5, 5]) == "degenerate"
    assert S.classify_cell(X, [False] * 9 + [True]) == "bimodal"
    assert S.classify_cell([20, 22, 25, 190], cap=200) == "bimodal"
    assert S.classify_cell(X) == "right-skewed"           # G1 = 1.97
    assert S.classify_cell(-X) == "left-skewed"
    assert S.classify_cell([1, 2, 3, 4, 5]) == "near-normal"
    assert S.skewness([0, 0, 0, 1]) == pytest.approx(2.0, abs=1e-14)   # g1 = 2/sqrt(3)


def test_cell_summary_splits_the_failed_trials():
    table = study.load_table("annealing_map")
    out = S.cell_summary(table)
    assert len(out) == table["cell"].nunique()
    assert np.all(out["failed"] >= out["collapses"])
    assert np.all((out["ci_low"] >= 0) & (out["ci_high"] <= 200))
    assert np.all(out["collapse_low"] <= out["collapses"] / out["n"])


# ---------------------------------------------------------------------------- paired tests
def test_sign_flip_by_hand():
    assert S.sign_flip_test([1, 2, 3]) == 0.25           # |sum| 6 of +-1 +-2 +-3: 2 of 8
    assert S.sign_flip_test([1, 2, 3, 4]) == 0.125
    assert S.sign_flip_test([-1, 2, 3, 4]) == 0.25       # 8 and 10, either sign: 4 of 16
    assert S.sign_flip_test([1, 2, -3]) == 1.0
    assert S.sign_flip_test([0, 0, 0]) == 1.0
    assert S.sign_flip_test([1] * 7 + [0] * 3) == 2 / 2 ** 7    # exact McNemar, 7 discordant


@settings(max_examples=40)
@given(st.lists(st.integers(-6, 6), min_size=1, max_size=9))
def test_sign_flip_matches_enumeration(values):
    d = np.array(values, dtype=float)
    target = abs(d.sum())
    sums = [abs(np.dot(s, d)) for s in itertools.product((1, -1), repeat=d.size)]
    expected = 1.0 if not np.any(d) else np.mean(np.array(sums) >= target - 1e-9)
    assert S.sign_flip_test(d) == pytest.approx(expected, abs=1e-15)
    assert S.sign_flip_test(-d[::-1]) == S.sign_flip_test(d)


def test_sign_flip_monte_carlo_agrees_with_exact():
    d = np.random.default_rng(5).normal(0.4, 1, size=24)
    exact = S.sign_flip_test(d, exact_max=24)
    mc = S.sign_flip_test(d, seed=1)
    assert mc == pytest.approx(exact, abs=0.005)
    assert S.sign_flip_test(d, seed=1) == mc


def test_paired_difference():
    a, b = X + 1.0, X
    out = S.paired_difference(a + np.linspace(-0.1, 0.1, 10), b)
    assert out["mean"] == pytest.approx(1.0) and out["n"] == 10
    assert out["low"] < 1.0 < out["high"] and out["p"] == 2 / 1024
    with pytest.raises(ValueError, match="pair"):
        S.paired_difference(X, X[:5])


# ----------------------------------------------------------------------------- multiplicity
def test_holm_textbook_example():
    # Wikipedia's example: H1..H4 with p = 0.01, 0.04, 0.03, 0.005 at 0.05: reject H1, H4
    adj = S.holm([0.01, 0.04, 0.03, 0.005])
    assert adj == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert list(adj <= 0.05) == [True, False, False, True]
    assert S.holm([0.2]) == pytest.approx([0.2])


@settings(max_examples=60)
@given(st.lists(st.floats(0, 1), min_size=1, max_size=30), st.randoms())
def test_holm_properties(p, random):
    p = np.array(p)
    adj = S.holm(p)
    assert np.all(adj >= p - 1e-15) and np.all(adj <= 1)
    assert np.all(adj <= np.minimum(1, p.size * p) + 1e-15)     # never worse than Bonferroni
    order = np.argsort(p, kind="stable")
    assert np.all(np.diff(adj[order]) >= -1e-15)
    perm = list(range(p.size))
    random.shuffle(perm)
    assert S.holm(p[perm]) == pytest.approx(adj[perm])


def test_holm_checks_and_table():
    for bad in ([], [1.2], [math.nan], [[0.1]]):
        with pytest.raises(ValueError):
            S.holm(bad)
    fam = {"a": {"p": 0.01, "mean": -2.0}, "b": {"p": 0.04, "mean": 3.0},
           "c": {"p": 0.03, "mean": 1.0}, "d": 0.005}
    out = S.holm_table(fam, name="toy", words=("better", "no clear difference", "worse"))
    assert list(out["verdict"]) == ["better", "no clear difference", "no clear difference",
                                    "worse"]
    assert list(out["verdict_unadjusted"]) == ["better", "worse", "worse", "worse"]
    assert set(out["family_size"]) == {4} and set(out["family"]) == {"toy"}


def test_families_of_the_committed_tables():
    table = study.load_table("annealing_map")
    pairs = S.annealing_pairs(table)
    assert len(pairs) == 21 and all(a.shape == b.shape == (10,) for a, b in pairs.values())
    fam = S.paired_family(pairs, name="steps", bounds=(-200, 200))
    assert np.all(fam["p_holm"] >= fam["p"]) and set(fam["family_size"]) == {21}
    reference = table[(table["eta"] == 0.1) & (table["gamma"] == 1.0)]
    flipped = {f: study.load_table(f"sensitivity_{f}") for f in ("init_sigma", "state_scale")}
    assert set(S.sensitivity_pairs(reference, flipped)) == {"init_sigma", "state_scale"}


# -------------------------------------------------------------------------------- stability
def test_relapse_exposure_by_hand():
    curve = [200, 40, 30, 100, 90, 20, 70]
    # learned at 40 (window 1); crossings above 2x best at windows 3 and 6; at risk 2, 3, 6
    assert S.relapse_exposure(curve, 2.0, 50) == (2, 3)
    assert S.relapse_exposure(curve, 2.0, 10) == (0, 0)
    assert S.relapse_exposure(curve, 2.0) == (relapse_count(curve, 2.0), 4)   # 1, 2, 3, 6


@settings(max_examples=60)
@given(st.lists(st.floats(1, 200), min_size=1, max_size=40), st.sampled_from([1.5, 2.0, 3.0]),
       st.floats(5, 200))
def test_relapse_exposure_counts_relapse_counts_rule(curve, factor, learned):
    count, risk = S.relapse_exposure(curve, factor)
    assert count == relapse_count(curve, factor) and 0 <= count <= risk < max(len(curve), 2)
    late, late_risk = S.relapse_exposure(curve, factor, learned)
    assert late <= count and late_risk <= risk and late <= late_risk


def test_collapsed_is_the_sweeps_flag():
    table = study.load_table("annealing_map")
    assert np.array_equal(S.collapsed(table), table["collapsed"].to_numpy())
    assert np.all(S.collapsed(table, 50) <= S.collapsed(table, 100))


def _toy_map(seeds=12):
    """Two eta: at 0.5 the constant step learns and collapses in every trial, annealing never;
    at 1.0 the constant step never learns."""
    rows, curves = [], {}
    good = np.r_[np.linspace(200, 20, 10), np.full(20, 20.0)]
    lost = np.r_[np.linspace(200, 20, 10), np.full(20, 200.0)]
    for cell, (eta, gamma, curve) in enumerate([(0.5, 0.99, good), (0.5, 1.0, lost),
                                                (1.0, 0.99, good), (1.0, 1.0, np.full(30, 200.))]):
        curves[cell] = np.tile(curve, (seeds, 1))
        for seed in range(seeds):
            rows.append({"cell": cell, "eta": eta, "gamma": gamma, "seed": seed,
                         "best_window_steps": curve.min(),
                         "eval_capture_rate": 0.0 if curve[-1] == 200 else 1.0,
                         "relapses_2x": relapse_count(curve, 2.0)})
    return pd.DataFrame(rows), curves


def test_stability_effects_on_a_toy_map():
    table, curves = _toy_map()
    for c in (curves, None):
        out = S.stability_effects(table, c).set_index("eta")
        assert out.loc[0.5, "collapses_constant"] == 12 and out.loc[0.5, "collapse_p"] == 2 / 4096
        assert out.loc[0.5, "stability"] == "more stable"
        assert out.loc[1.0, "stability"] == "not comparable"
    sens = S.stability_sensitivity(table, curves)
    assert len(sens) == 6 and set(sens["more_stable"]) == {1}
    with pytest.raises(ValueError, match="factor"):
        S.stability_effects(table, None, factor=2.5)
