"""The statistics under the study's verdicts: intervals that hold their coverage at ten or
twenty trials, the simulation that checks them, exact paired tests, Holm's adjustment within a
named family of comparisons, and stability measures counted only where a relapse is possible.

Everything is NumPy (pandas only in the functions that take or return a table; no SciPy: the
t, normal, beta and binomial quantiles are computed here from the regularized incomplete beta
function and ``math.erfc``).  Every random draw comes from ``np.random.default_rng(seed)``.

Intervals of a mean (:data:`METHODS`)
    ``"t"`` Student's t-interval; ``"percentile"`` the percentile bootstrap (the resamples of
    :func:`chasebook.study.sweep.bootstrap_ci`); ``"bca"`` the bias-corrected and accelerated
    bootstrap (Efron 1987); ``"studentized"`` the bootstrap-t.  Rates: :func:`wilson_interval`
    and the exact :func:`clopper_pearson_interval`.
Checking them
    :func:`coverage_simulation` takes each cell of a table as the truth (its trials' empirical
    distribution; the truth is their mean), draws ``n`` trials with replacement and counts how
    often the nominal interval covers the truth; :func:`classify_cell` sorts the cells into
    the shapes of :data:`CELL_CLASSES` and :func:`coverage_by_class` averages per shape.
Comparisons
    :func:`sign_flip_test` (exact for up to 20 pairs), :func:`paired_difference`,
    :func:`holm` and :func:`holm_table` (unadjusted and adjusted p side by side, the verdict
    word from the adjusted one).
Stability
    :func:`collapsed`, :func:`relapse_exposure` (relapses after a trial first learned, and the
    windows in which one could start), :func:`stability_effects` and
    :func:`stability_sensitivity`.

References: Efron, B. (1987) Better bootstrap confidence intervals, *JASA* 82, 171-185;
Davison, A. C. & Hinkley, D. V. (1997) *Bootstrap Methods and their Application*, ch. 5;
Holm, S. (1979) A simple sequentially rejective multiple test procedure, *Scand. J. Statist.*
6, 65-70; Clopper, C. J. & Pearson, E. S. (1934) *Biometrika* 26, 404-413.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence

import numpy as np

from chasebook.base.checks import check_int, check_real, check_type

__all__ = [
    "METHODS", "RECOMMENDED", "CELL_CLASSES", "SKEW_THRESHOLD", "SIGN_FLIP_EXACT_MAX",
    "SIGN_FLIP_MC", "betainc", "beta_quantile", "t_cdf", "t_quantile", "normal_cdf",
    "normal_quantile", "binom_cdf", "skewness", "t_interval", "percentile_interval",
    "bca_interval", "studentized_interval", "mean_interval", "wilson_interval",
    "clopper_pearson_interval", "binomial_test", "classify_cell", "cell_samples",
    "coverage_simulation", "coverage_by_class", "methods_reaching", "cell_summary",
    "sign_flip_test", "paired_difference", "holm", "holm_table", "annealing_pairs",
    "sensitivity_pairs", "paired_family", "collapsed", "relapse_exposure", "stability_effects",
    "stability_sensitivity",
]

METHODS = ("t", "percentile", "bca", "studentized")
"""the interval methods of a mean, in the order the simulation reports them"""

RECOMMENDED = "studentized"
"""the interval method chosen by :func:`coverage_simulation` on the committed map: of
:data:`METHODS`, the one whose coverage on the right-skewed cells comes closest to the nominal
level at n = 10 and at n = 20 (tests/test_stats.py re-checks the choice on the committed
tables; :func:`methods_reaching` says which methods reach a target coverage)"""

CELL_CLASSES = ("near-normal", "right-skewed", "left-skewed", "bimodal", "degenerate")
SKEW_THRESHOLD = 1.0
"""|adjusted sample skewness G1| above this is 'skewed' (Bulmer's 'highly skewed')"""

SIGN_FLIP_EXACT_MAX = 20
"""up to this many pairs the sign-flip test enumerates all 2^n flips"""
SIGN_FLIP_MC = 100_000
"""beyond it: this many seeded random flips, p = (1 + hits) / (1 + SIGN_FLIP_MC)"""


# ----------------------------------------------------------------------------------- checks
def _sample(values, name: str = "values", minimum: int = 1) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size < minimum:
        raise ValueError(f"{name} must be a 1-D sequence of at least {minimum} values, got "
                         f"shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite")
    return x


def _level(level) -> float:
    return check_real("level", level, 0.0, 1.0, low_open=True, high_open=True)


def _count(name: str, value, minimum: int) -> int:
    return check_int(name, value, minimum)


def _method(method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    return method


# ------------------------------------------------------------------------ special functions
def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny, qab, qap, qam = 1e-300, a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 1000):
        m2 = 2 * m
        for aa in (m * (b - m) * x / ((qam + m2) * (a + m2)),
                   -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))):
            d = 1.0 + aa * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + aa / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-16:
            break
    return h


def _betainc_pair(a: float, b: float, x: float) -> tuple[float, float]:
    """(I_x(a, b), 1 - I_x(a, b)), each without cancellation."""
    if x <= 0.0:
        return 0.0, 1.0
    if x >= 1.0:
        return 1.0, 0.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x)
                     + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        low = front * _betacf(a, b, x) / a
        return low, 1.0 - low
    high = front * _betacf(b, a, 1.0 - x) / b
    return 1.0 - high, high


def betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b) (a, b > 0, x in [0, 1])."""
    if not (a > 0 and b > 0) or not 0.0 <= x <= 1.0:
        raise ValueError(f"betainc needs a, b > 0 and x in [0, 1], got {a!r}, {b!r}, {x!r}")
    return _betainc_pair(float(a), float(b), float(x))[0]


def _bisect(f, lo: float, hi: float) -> float:
    """Root of an increasing ``f`` on [lo, hi], to the last bits of a double."""
    for _ in range(1100):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def beta_quantile(q: float, a: float, b: float) -> float:
    """x with I_x(a, b) = q (bisection on :func:`betainc`)."""
    if not 0.0 <= q <= 1.0 or not (a > 0 and b > 0):
        raise ValueError(f"beta_quantile needs q in [0, 1] and a, b > 0, got {q!r}, {a!r}, "
                         f"{b!r}")
    if q in (0.0, 1.0):
        return float(q)
    if q > 0.5:   # solve the upper tail: no cancellation near 1
        return _bisect(lambda x: (1.0 - q) - _betainc_pair(a, b, x)[1], 0.0, 1.0)
    return _bisect(lambda x: _betainc_pair(a, b, x)[0] - q, 0.0, 1.0)


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with ``df`` > 0 degrees of freedom."""
    if not df > 0:
        raise ValueError(f"df must be > 0, got {df!r}")
    tail = 0.5 * _betainc_pair(0.5 * df, 0.5, df / (df + t * t))[0]
    return 1.0 - tail if t > 0 else tail


@functools.lru_cache(maxsize=256)
def t_quantile(p: float, df: float) -> float:
    """The ``p`` quantile of Student's t with ``df`` degrees of freedom."""
    if not 0.0 < p < 1.0 or not df > 0:
        raise ValueError(f"t_quantile needs p in (0, 1) and df > 0, got {p!r}, {df!r}")
    if p == 0.5:
        return 0.0
    tail = 2.0 * min(p, 1.0 - p)            # I_x(df/2, 1/2) = tail at x = df / (df + t^2)
    x = beta_quantile(tail, 0.5 * df, 0.5)
    t = math.sqrt(df * (1.0 - x) / x)
    return t if p > 0.5 else -t


def normal_cdf(x):
    """Standard normal CDF (``math.erfc``), elementwise."""
    f = np.vectorize(lambda v: 0.5 * math.erfc(-v / math.sqrt(2.0)), otypes=[float])
    out = f(np.asarray(x, dtype=float))
    return float(out) if out.ndim == 0 else out


def _normal_quantile(p: float) -> float:
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must lie in (0, 1), got {p!r}")
    # Acklam's rational approximation, then one Halley step on erfc: full double precision
    a = (-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
         1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00)
    b = (-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
         6.680131188771972e+01, -1.328068155288572e+01)
    c = (-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
         -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00)
    d = (7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
         3.754408661907416e+00)
    q = min(p, 1.0 - p)
    if q < 0.02425:
        r = math.sqrt(-2.0 * math.log(q))
        x = (((((c[0] * r + c[1]) * r + c[2]) * r + c[3]) * r + c[4]) * r + c[5]) / \
            ((((d[0] * r + d[1]) * r + d[2]) * r + d[3]) * r + 1.0)
    else:
        r = q - 0.5
        s = r * r
        x = (((((a[0] * s + a[1]) * s + a[2]) * s + a[3]) * s + a[4]) * s + a[5]) * r / \
            (((((b[0] * s + b[1]) * s + b[2]) * s + b[3]) * s + b[4]) * s + 1.0)
    e = 0.5 * math.erfc(-x / math.sqrt(2.0)) - q          # x is the q quantile, q <= 1/2
    u = e * math.sqrt(2.0 * math.pi) * math.exp(0.5 * x * x)
    x -= u / (1.0 + 0.5 * x * u)
    return x if p <= 0.5 else -x


def normal_quantile(p):
    """Standard normal quantile, elementwise (``p`` in (0, 1))."""
    out = np.vectorize(_normal_quantile, otypes=[float])(np.asarray(p, dtype=float))
    return float(out) if out.ndim == 0 else out


def binom_cdf(k: int, n: int, p: float) -> float:
    """P(X <= k) for X ~ Binomial(n, p): I_{1-p}(n - k, k + 1)."""
    n = _count("n", n, 1)
    if k < 0:
        return 0.0
    if k >= n:
        return 1.0
    return _betainc_pair(n - k, k + 1.0, 1.0 - p)[0]


def skewness(values) -> float:
    """Adjusted Fisher-Pearson sample skewness G1 (0 for constant values; needs n >= 3)."""
    x = _sample(values, minimum=3)
    d = x - x.mean()
    m2 = float(np.mean(d * d))
    if m2 == 0.0:
        return 0.0
    n = x.size
    return float(np.mean(d ** 3) / m2 ** 1.5 * math.sqrt(n * (n - 1)) / (n - 2))


# -------------------------------------------------------------------- intervals of a mean
def _boot_counts(rng, n: int, n_boot: int) -> np.ndarray:
    """How often each of n values appears in each of n_boot resamples, drawn as
    ``rng.integers(0, n, size=(n_boot, n))`` (the draws of
    :func:`chasebook.study.sweep.bootstrap_ci`)."""
    idx = rng.integers(0, n, size=(n_boot, n))
    flat = (np.arange(n_boot)[:, None] * n + idx).ravel()
    return np.bincount(flat, minlength=n_boot * n).reshape(n_boot, n).astype(float)


def _row_quantile(sorted_rows: np.ndarray, q) -> np.ndarray:
    """Linear-interpolation quantile (NumPy's default) of each sorted row at q (per row)."""
    b = sorted_rows.shape[1]
    pos = np.clip(np.broadcast_to(np.asarray(q, dtype=float), sorted_rows.shape[:1]), 0, 1) \
        * (b - 1)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, b - 1)
    frac = pos - lo
    v_lo = np.take_along_axis(sorted_rows, lo[:, None], 1)[:, 0]
    v_hi = np.take_along_axis(sorted_rows, hi[:, None], 1)[:, 0]
    return v_lo + frac * (v_hi - v_lo)


_BIG = 1e12


def _intervals(x: np.ndarray, methods, level: float, counts: np.ndarray | None) -> dict:
    """Intervals of each row's mean for each method: {method: (low, high)}, rows of x (R, n);
    ``counts`` (n_boot, n) are the bootstrap resamples (shared by the rows)."""
    r, n = x.shape
    mean = x.mean(axis=1)
    xc = x - mean[:, None]
    ss = np.sum(xc * xc, axis=1)
    sd = np.sqrt(ss / (n - 1))
    flat = ss <= 1e-24 * np.maximum(1.0, np.sum(x * x, axis=1))   # all values equal
    alpha = 1.0 - level
    out = {}
    if any(m != "t" for m in methods):
        b = counts.shape[0]
        bm = np.einsum("rn,bn->rb", xc, counts) / n                  # resampled mean - mean
        tol = 1e-9 * (np.abs(xc).max(axis=1) + 1e-300)[:, None]
        if "percentile" in methods or "bca" in methods:
            srt = np.sort(bm, axis=1)
        if "percentile" in methods:
            out["percentile"] = (mean + _row_quantile(srt, alpha / 2),
                                 mean + _row_quantile(srt, 1 - alpha / 2))
        if "bca" in methods:
            prop = (np.sum(bm < -tol, axis=1) + 0.5 * np.sum(np.abs(bm) <= tol, axis=1)) / b
            z0 = normal_quantile(np.clip(prop, 0.5 / b, 1 - 0.5 / b))
            acc = np.sum(xc ** 3, axis=1) / (6.0 * np.where(flat, 1.0, ss) ** 1.5)
            ends = []
            for z in (_normal_quantile(alpha / 2), _normal_quantile(1 - alpha / 2)):
                shifted = z0 + z
                q = normal_cdf(z0 + shifted / np.maximum(1.0 - acc * shifted, 1e-12))
                ends.append(mean + _row_quantile(srt, q))
            out["bca"] = tuple(ends)
        if "studentized" in methods:
            var = np.maximum(np.einsum("rn,bn->rb", xc * xc, counts) / n - bm * bm,
                             0.0) * n / (n - 1)
            se = np.sqrt(var / n)
            # a resample that drew one value only has no spread: decided on the values
            # themselves (exact, and the same after any shift or scaling of the data), not on
            # its computed spread, which rounding leaves a little above zero
            picked = counts[None, :, :] > 0
            top = np.where(picked, x[:, None, :], -np.inf).max(axis=2)
            bottom = np.where(picked, x[:, None, :], np.inf).min(axis=2)
            spread = (top > bottom) & (se > 0.0)
            tstar = np.where(spread, bm / np.where(spread, se, 1.0),
                             np.where(np.abs(bm) <= tol, 0.0, np.sign(bm) * _BIG))
            tstar = np.clip(tstar, -_BIG, _BIG)
            srt_t = np.sort(tstar, axis=1)
            half = sd / math.sqrt(n)
            out["studentized"] = (mean - _row_quantile(srt_t, 1 - alpha / 2) * half,
                                  mean - _row_quantile(srt_t, alpha / 2) * half)
    if "t" in methods:
        half = t_quantile(1 - alpha / 2, n - 1) * sd / math.sqrt(n)
        out["t"] = (mean - half, mean + half)
    for m in out:                                   # constant samples: the point itself
        lo, hi = out[m]
        out[m] = (np.where(flat, mean, lo), np.where(flat, mean, hi))
    return out


def mean_interval(values, method: str = RECOMMENDED, level: float = 0.95,
                  n_boot: int = 10_000, seed: int = 0,
                  bounds: tuple[float, float] | None = None) -> tuple[float, float]:
    """Interval of the mean of ``values`` (at least two) by ``method`` (:data:`METHODS`).
    The bootstrap methods draw ``n_boot`` resamples from ``np.random.default_rng(seed)``;
    ``"percentile"`` is :func:`chasebook.study.sweep.bootstrap_ci`'s interval (the same resamples).
    ``bounds`` (low, high), the range the mean can take (0 and the cap for steps), clips the
    interval to it; clipping never uncovers a true mean, and it tames the bootstrap-t's
    unbounded ends on heavily tied samples."""
    x = _sample(values, minimum=2)
    method, level = _method(method), _level(level)
    counts = None
    if method != "t":
        counts = _boot_counts(np.random.default_rng(seed), x.size, _count("n_boot", n_boot, 2))
    lo, hi = _intervals(x[None, :], (method,), level, counts)[method]
    lo, hi = float(lo[0]), float(hi[0])
    if bounds is not None:
        a, b = (float(v) for v in bounds)
        if not a <= x.mean() <= b:
            raise ValueError(f"bounds {bounds!r} must hold the sample mean {x.mean()!r}")
        lo, hi = max(lo, a), min(hi, b)
    return lo, hi


def t_interval(values, level: float = 0.95) -> tuple[float, float]:
    """Student's t-interval: mean +- t_{n-1, (1+level)/2} s / sqrt(n)."""
    return mean_interval(values, "t", level)


def percentile_interval(values, level: float = 0.95, n_boot: int = 10_000,
                        seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap: the (1-level)/2 and (1+level)/2 quantiles of resampled means."""
    return mean_interval(values, "percentile", level, n_boot, seed)


def bca_interval(values, level: float = 0.95, n_boot: int = 10_000,
                 seed: int = 0) -> tuple[float, float]:
    """BCa bootstrap: percentile levels moved by the bias z0 = Phi^-1(share of resampled means
    below the mean, ties half) and the jackknife acceleration a = sum d^3 / (6 (sum d^2)^1.5),
    d = x - mean (Efron 1987)."""
    return mean_interval(values, "bca", level, n_boot, seed)


def studentized_interval(values, level: float = 0.95, n_boot: int = 10_000,
                         seed: int = 0) -> tuple[float, float]:
    """Bootstrap-t: [mean - q_hi s/sqrt(n), mean - q_lo s/sqrt(n)], q the quantiles of
    t* = (mean* - mean) / (s*/sqrt(n)) over the resamples (a resample with s* = 0 counts as
    t* = +-infinity, or 0 when its mean is the sample's)."""
    return mean_interval(values, "studentized", level, n_boot, seed)


# --------------------------------------------------------------------------- intervals of a rate
def _rate_args(successes, trials, level) -> tuple[int, int, float]:
    trials = _count("trials", trials, 1)
    return check_int("successes", successes, 0, trials), trials, _level(level)


def wilson_interval(successes: int, trials: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of the rate ``successes / trials`` (any level)."""
    k, n, level = _rate_args(successes, trials, level)
    z = _normal_quantile(0.5 + level / 2)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def clopper_pearson_interval(successes: int, trials: int,
                             level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval: the beta quantiles B((1-level)/2; k, n-k+1) and
    B((1+level)/2; k+1, n-k); 0 at k = 0 and 1 at k = n.  It covers at least ``level`` for
    every true rate."""
    k, n, level = _rate_args(successes, trials, level)
    alpha = 1.0 - level
    low = 0.0 if k == 0 else beta_quantile(alpha / 2, k, n - k + 1)
    high = 1.0 if k == n else beta_quantile(1 - alpha / 2, k + 1, n - k)
    return low, high


def binomial_test(successes: int, trials: int, rate: float) -> float:
    """One-sided exact p-value of ``successes`` of ``trials`` against a chance ``rate``:
    P(X >= successes) for X ~ Binomial(trials, rate) (Fig. 7's 'above chance')."""
    k, n, _ = _rate_args(successes, trials, 0.5)
    if not 0 < rate < 1:
        raise ValueError(f"rate must lie in (0, 1), got {rate!r}")
    return 1.0 if k == 0 else _betainc_pair(k, n - k + 1.0, rate)[0]   # I_rate(k, n-k+1)


# ------------------------------------------------------------------------ coverage simulation
def classify_cell(values, collapsed=None, *, cap: float | None = None,
                  skew_threshold: float = SKEW_THRESHOLD) -> str:
    """The shape of a cell's trials, one of :data:`CELL_CLASSES`, by this rule, in order:

    ``degenerate`` all values equal; ``bimodal`` some trial ``collapsed`` (a flag per trial),
    or, with ``cap`` given, trials on both sides of half the cap (some learned, some did not);
    ``right-skewed`` / ``left-skewed`` adjusted sample skewness G1 above ``skew_threshold`` /
    below minus it; else ``near-normal``."""
    x = _sample(values, minimum=3)
    if np.all(x == x[0]):
        return "degenerate"
    if collapsed is not None and np.any(np.asarray(collapsed, dtype=bool)):
        return "bimodal"
    if cap is not None and np.any(x >= cap / 2) and np.any(x < cap / 2):
        return "bimodal"
    g1 = skewness(x)
    return ("right-skewed" if g1 > skew_threshold else
            "left-skewed" if g1 < -skew_threshold else "near-normal")


def cell_samples(table, measure: str = "eval_mean_steps", max_steps: float | None = 200):
    """{cell name: values} and {cell name: class} (:func:`classify_cell`) of a per-trial
    table with columns ``cell``, ``cell_name``, ``measure`` and ``collapsed``."""
    for col in ("cell", "cell_name", measure):
        if col not in table.columns:
            raise ValueError(f"the table has no column {col!r}")
    samples, classes = {}, {}
    for _, group in table.groupby("cell", sort=True):
        name = str(group["cell_name"].iloc[0])
        samples[name] = group.sort_values("seed")[measure].to_numpy(dtype=float)
        flags = group["collapsed"].to_numpy(dtype=bool) if "collapsed" in group else None
        classes[name] = classify_cell(samples[name], flags, cap=max_steps)
    return samples, classes


def coverage_simulation(cells, method=METHODS, n: int = 10, reps: int = 1000,
                        level: float = 0.95, seed: int = 0, *, n_boot: int = 1000,
                        classes: Mapping[str, str] | None = None, block: int = 250,
                        max_steps: float | None = 200):
    """Coverage of the nominal ``level`` intervals of a mean of ``n`` trials, with each cell
    as the truth.

    ``cells`` is ``{name: values}`` or a per-trial table (then :func:`cell_samples` gives the
    values of ``eval_mean_steps`` and the classes).  For each cell, ``reps`` samples of ``n``
    are drawn with replacement from its values (its empirical distribution; the truth is
    their mean) and each ``method`` (a name or a sequence of :data:`METHODS`) makes its
    interval from each sample; every method sees the same samples.  The bootstrap methods use
    ``n_boot`` resamples, one set shared by each ``block`` of samples.  All draws come from
    ``np.random.default_rng(seed)``.

    Returns a DataFrame, one row per (cell, method): ``cell``, ``class``, ``skewness``,
    ``method``, ``n``, ``coverage``, ``coverage_se`` (binomial, over reps), ``miss_low`` /
    ``miss_high`` (the share of intervals wholly below / above the truth) and
    ``median_width``.
    """
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    if hasattr(cells, "columns"):
        cells, found = cell_samples(cells, max_steps=max_steps)
        classes = found if classes is None else classes
    methods = (method,) if isinstance(method, str) else tuple(method)
    if not methods:
        raise ValueError("method must name at least one of " + str(METHODS))
    for m in methods:
        _method(m)
    n, reps = _count("n", n, 2), _count("reps", reps, 1)
    n_boot, block, level = _count("n_boot", n_boot, 2), _count("block", block, 1), _level(level)
    check_type("cells", cells, Mapping, "a {name: values} mapping or a table")
    if not cells:
        raise ValueError("cells must be a non-empty {name: values} mapping or a table")
    rng = np.random.default_rng(seed)
    rows = []
    for name, values in cells.items():
        v = _sample(values, f"cell {name!r}", minimum=3)
        truth = v.mean()
        hits = {m: np.zeros(3) for m in methods}
        widths = {m: [] for m in methods}
        for start in range(0, reps, block):
            size = min(block, reps - start)
            x = v[rng.integers(0, v.size, size=(size, n))]
            counts = _boot_counts(rng, n, n_boot) if methods != ("t",) else None
            for m, (lo, hi) in _intervals(x, methods, level, counts).items():
                below, above = hi < truth, lo > truth
                hits[m] += [size - below.sum() - above.sum(), below.sum(), above.sum()]
                widths[m].append(hi - lo)
        cls = classes.get(name) if classes is not None else classify_cell(v)
        for m in methods:
            cov = hits[m][0] / reps
            rows.append({"cell": name, "class": cls, "skewness": skewness(v), "method": m,
                         "n": n, "coverage": cov,
                         "coverage_se": math.sqrt(max(cov * (1 - cov), 1e-12) / reps),
                         "miss_low": hits[m][1] / reps, "miss_high": hits[m][2] / reps,
                         "median_width": float(np.median(np.concatenate(widths[m])))})
    out = pd.DataFrame(rows)
    out.attrs.update(level=level, reps=reps, n_boot=n_boot, seed=seed)
    return out


def coverage_by_class(*results):
    """Per (class, method, n) of one or more :func:`coverage_simulation` results: the number
    of cells, the mean and the lowest coverage, and the mean median width."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    frame = pd.concat(results, ignore_index=True)
    return (frame.groupby(["class", "n", "method"], sort=True)
            .agg(cells=("cell", "size"), coverage=("coverage", "mean"),
                 min_coverage=("coverage", "min"), median_width=("median_width", "mean"))
            .reset_index())


def methods_reaching(by_class, target: float = 0.93, cls: str = "right-skewed") -> dict:
    """{n: methods whose mean coverage on the cells of class ``cls`` is at least ``target``},
    from a :func:`coverage_by_class` table, best first (empty where none reaches it)."""
    rows = by_class[by_class["class"] == cls].sort_values("coverage", ascending=False)
    return {int(n): list(g.loc[g["coverage"] >= target, "method"])
            for n, g in rows.groupby("n", sort=True)}


def cell_summary(table, measure: str = "eval_mean_steps", method: str = RECOMMENDED,
                 level: float = 0.95, seed: int = 0, max_steps: float = 200):
    """One row per cell: its class, the mean of ``measure`` with the ``method`` interval, and
    for bimodal cells the summary that describes them: the collapse count with its exact
    interval, the trials that failed (collapsed, or evaluated steps at or above half the cap)
    and the mean over the trials that did not fail, with its interval (NaN below two)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    samples, classes = cell_samples(table, measure, max_steps)
    rows = []
    for (cell, group), name in zip(table.groupby("cell", sort=True), samples):
        x = samples[name]
        flags = group.sort_values("seed")["collapsed"].to_numpy(dtype=bool)
        failed = flags | (group.sort_values("seed")["eval_mean_steps"].to_numpy(dtype=float)
                          >= max_steps / 2)
        rest = x[~failed]
        lo, hi = mean_interval(x, method, level, seed=seed, bounds=(0, max_steps))
        clo, chi = clopper_pearson_interval(int(flags.sum()), x.size, level)
        rlo, rhi = (mean_interval(rest, method, level, seed=seed, bounds=(0, max_steps))
                    if rest.size >= 2
                    else (math.nan, math.nan))
        rows.append({"cell": int(cell), "cell_name": name, "class": classes[name],
                     "n": x.size, "mean": float(x.mean()), "ci_low": lo, "ci_high": hi,
                     "collapses": int(flags.sum()), "collapse_low": clo, "collapse_high": chi,
                     "failed": int(failed.sum()),
                     "rest_mean": float(rest.mean()) if rest.size else math.nan,
                     "rest_low": rlo, "rest_high": rhi})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- paired tests
def _signed_sums(d: np.ndarray) -> np.ndarray:
    sums = np.zeros(1)
    for v in d:
        sums = np.concatenate([sums + v, sums - v])
    return sums


def sign_flip_test(differences, *, exact_max: int = SIGN_FLIP_EXACT_MAX,
                   n_mc: int = SIGN_FLIP_MC, seed: int = 0) -> float:
    """Two-sided p-value of the paired mean difference against 'no difference' (each pair's
    sign as likely flipped as not): the share of sign flips whose |sum| reaches the observed
    |sum| (ties within 1e-9 of it count).  Exact over all 2^n flips up to ``exact_max`` pairs
    (two halves of 2^(n/2) sums met by sorting); beyond, ``n_mc`` seeded random flips and
    p = (1 + hits) / (1 + n_mc).  On 0/1 outcomes it is the exact McNemar test."""
    d = _sample(differences, "differences")
    exact_max, n_mc = _count("exact_max", exact_max, 1), _count("n_mc", n_mc, 1)
    target = abs(float(d.sum()))
    scale = float(np.abs(d).sum())
    if scale == 0.0:
        return 1.0
    threshold = target - 1e-9 * scale
    if d.size <= exact_max:
        half = d.size // 2
        a, b = _signed_sums(d[:half]), np.sort(_signed_sums(d[half:]))
        hits = (b.size - np.searchsorted(b, threshold - a, side="left")) \
            + np.searchsorted(b, -threshold - a, side="right")
        return float(min(1.0, hits.sum() / (a.size * b.size)))
    rng = np.random.default_rng(seed)
    hits = 0
    for start in range(0, n_mc, 10_000):
        signs = rng.integers(0, 2, size=(min(10_000, n_mc - start), d.size)) * 2 - 1
        hits += int(np.sum(np.abs(signs @ d) >= threshold))
    return (1 + hits) / (1 + n_mc)


def paired_difference(a, b, *, method: str = RECOMMENDED, level: float = 0.95,
                      n_boot: int = 10_000, seed: int = 0,
                      bounds: tuple[float, float] | None = None) -> dict:
    """a - b paired element by element: ``mean``, its ``low``/``high`` interval by ``method``
    (clipped to ``bounds``, see :func:`mean_interval`), the sign-flip ``p`` and ``n``."""
    a, b = _sample(a, "a", 2), _sample(b, "b", 2)
    if a.shape != b.shape:
        raise ValueError(f"a and b must pair one to one, got {a.size} and {b.size} values")
    d = a - b
    low, high = mean_interval(d, method, level, n_boot, seed, bounds)
    return {"mean": float(d.mean()), "low": low, "high": high,
            "p": sign_flip_test(d, seed=seed), "n": int(d.size)}


# ----------------------------------------------------------------------------- multiplicity
def holm(pvalues) -> np.ndarray:
    """Holm's step-down adjusted p-values (in the input order): the i-th smallest times
    (m - i + 1), made non-decreasing, capped at 1.  Reject where adjusted <= level: this
    controls the family-wise error rate at that level."""
    p = np.asarray(pvalues, dtype=float)
    if p.ndim != 1 or p.size == 0 or not np.all((p >= 0) & (p <= 1)):
        raise ValueError("pvalues must be a non-empty 1-D sequence of numbers in [0, 1]")
    order = np.argsort(p, kind="stable")
    steps = np.maximum.accumulate((p.size - np.arange(p.size)) * p[order])
    out = np.empty_like(p)
    out[order] = np.minimum(steps, 1.0)
    return out


def holm_table(family: Mapping, *, name: str = "", level: float = 0.05,
               words: Sequence[str] = ("lower", "no clear difference", "higher")):
    """A named family of comparisons, Holm-adjusted within it.

    ``family`` maps each comparison to its p-value, or to a dict with ``p`` and optionally
    ``mean``, ``low``, ``high`` (the estimate and its interval, shown beside).  ``words`` are
    the verdicts for a significant negative estimate, no significant result, a significant
    positive one (a comparison without ``mean`` counts as positive).  Returns a DataFrame: the
    comparison, its estimate, ``p``, ``p_holm``, ``family``, ``family_size``,
    ``verdict`` (from ``p_holm <= level``) and ``verdict_unadjusted`` (from ``p``)."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    check_type("family", family, Mapping, "a mapping of comparisons")
    if not family:
        raise ValueError("family must be a non-empty mapping of comparisons")
    if len(words) != 3:
        raise ValueError("words must be (negative, no difference, positive)")
    level = _level(level)
    rows = [dict(v) if isinstance(v, Mapping) else {"p": v} for v in family.values()]
    adjusted = holm([r["p"] for r in rows])

    def word(p, est):
        return words[1] if p > level else words[0] if est < 0 else words[2]

    out = []
    for key, r, adj in zip(family, rows, adjusted):
        est = r.get("mean", math.inf)
        out.append({"comparison": key, **{k: r[k] for k in ("mean", "low", "high", "n")
                                          if k in r},
                    "p": float(r["p"]), "p_holm": float(adj), "family": name,
                    "family_size": len(rows), "verdict": word(adj, est),
                    "verdict_unadjusted": word(r["p"], est)})
    return pd.DataFrame(out)


def _by_seed(frame, column: str):
    return frame.set_index("seed")[column].astype(float).sort_index()


def _pair_cells(table, reference_gamma: float):
    """(eta, gamma, annealed rows, reference rows) of each annealed cell of a map table."""
    for eta in sorted(set(table["eta"])):
        ref = table[(table["eta"] == eta) & (table["gamma"] == reference_gamma)]
        for gamma in sorted(set(table["gamma"]) - {reference_gamma}):
            alt = table[(table["eta"] == eta) & (table["gamma"] == gamma)]
            if len(ref) and len(alt):
                if sorted(alt["seed"]) != sorted(ref["seed"]):
                    raise ValueError(f"eta={eta:g}: cells gamma={gamma:g} and "
                                     f"{reference_gamma:g} need the same seeds")
                yield eta, gamma, alt, ref


def annealing_pairs(table, column: str = "eval_mean_steps", reference_gamma: float = 1.0):
    """{'eta=.. gamma=..': (annealed, constant)} of a map table: each annealed cell against
    the cell of the same eta with ``reference_gamma``, values of ``column`` paired by seed."""
    return {f"eta={eta:g} gamma={gamma:g}": (_by_seed(alt, column).to_numpy(),
                                             _by_seed(ref, column).to_numpy())
            for eta, gamma, alt, ref in _pair_cells(table, reference_gamma)}


def sensitivity_pairs(reference, flipped: Mapping, column: str = "eval_mean_steps"):
    """{field: (flipped, reference)} of the sensitivity tables, paired by seed."""
    ref = _by_seed(reference, column)
    out = {}
    for field, table in flipped.items():
        alt = _by_seed(table, column)
        if list(alt.index) != list(ref.index):
            raise ValueError(f"sensitivity table {field!r} has seeds {list(alt.index)}, the "
                             f"reference {list(ref.index)}")
        out[field] = (alt.to_numpy(), ref.to_numpy())
    return out


def paired_family(pairs: Mapping, *, name: str = "", words=("lower", "no clear difference",
                                                            "higher"),
                  method: str = RECOMMENDED, level: float = 0.05, seed: int = 0,
                  bounds: tuple[float, float] | None = None):
    """:func:`paired_difference` of each (a, b) of ``pairs`` (interval at 1 - ``level``,
    clipped to ``bounds``), then :func:`holm_table` over the family."""
    return holm_table({k: paired_difference(a, b, method=method, level=1 - level, seed=seed,
                                            bounds=bounds)
                       for k, (a, b) in pairs.items()}, name=name, level=level, words=words)


# -------------------------------------------------------------------------------- stability
def collapsed(table, learned_steps: float = 100.0, capture_threshold: float = 0.5) -> np.ndarray:
    """Per trial: it *learned* (some training window averaged at most ``learned_steps``) and
    then evaluated with a capture rate below ``capture_threshold``.  At 100 and 0.5 this is
    the sweep's ``collapsed`` column (half the cap of 200,
    :data:`chasebook.study.sweep.COLLAPSE_CAPTURE`)."""
    best = table["best_window_steps"].to_numpy(dtype=float)
    return (best <= learned_steps) & (table["eval_capture_rate"].to_numpy(dtype=float)
                                      < capture_threshold)


def relapse_exposure(curve, factor: float = 2.0,
                     learned_steps: float = math.inf) -> tuple[int, int]:
    """(relapses, windows at risk) of a windowed learning curve after it first reached
    ``learned_steps``: a relapse is a crossing from at-or-below to above ``factor`` times the
    best window so far (:func:`chasebook.study.experiments.relapse_count`'s rule); a window is at
    risk when the window before it was not above (a crossing could start there).  A trial
    that never learned has (0, 0); with ``learned_steps = inf`` the relapses are
    ``relapse_count``'s."""
    c = _sample(curve, "curve")
    if not factor > 1:
        raise ValueError(f"factor must be > 1, got {factor!r}")
    reached = np.flatnonzero(c <= learned_steps)
    if reached.size == 0:
        return 0, 0
    best = np.minimum.accumulate(c)
    above = np.zeros(c.size, dtype=bool)
    above[1:] = c[1:] > factor * best[:-1]
    start = int(reached[0]) + 1
    risk = ~above[start - 1:-1]
    return int(np.sum(risk & above[start:])), int(np.sum(risk))


def _stability_measures(table, curves, learned_steps, capture_threshold, factor):
    """Per trial: collapsed (bool) and the relapse measure (NaN where no relapse is possible)."""
    flags = collapsed(table, learned_steps, capture_threshold)
    learned = table["best_window_steps"].to_numpy(dtype=float) <= learned_steps
    if curves is None:        # relapses of the table among trials that learned and held on
        col = {1.5: "relapses_1_5x", 2.0: "relapses_2x", 3.0: "relapses_3x"}.get(float(factor))
        if col is None:
            raise ValueError(f"without curves the factor must be 1.5, 2 or 3, got {factor!r}")
        rel = np.where(learned & ~flags, table[col].to_numpy(dtype=float), np.nan)
    else:                     # relapses per window at risk, among trials that learned
        rel = np.full(len(table), np.nan)
        for cell, group in table.groupby("cell", sort=True):
            rows = curves[int(cell)]            # in seed order
            if len(rows) != len(group):
                raise ValueError(f"cell {cell}: {len(rows)} curves for {len(group)} trials")
            for i, k in zip(group.index, np.argsort(np.argsort(group["seed"].to_numpy()))):
                count, risk = relapse_exposure(rows[k], factor, learned_steps)
                rel[i] = count / risk if risk else np.nan
    return flags, rel, learned


def stability_effects(table, curves=None, *, learned_steps: float = 100.0,
                      capture_threshold: float = 0.5, factor: float = 2.0,
                      adjust: str | None = "holm", level: float = 0.05,
                      reference_gamma: float = 1.0):
    """Each annealed cell of a map table against its constant-step twin, on two measures
    counted only where they can happen, each a family over the pairs:

    collapse
        the trials' :func:`collapsed` flags at ``learned_steps`` and ``capture_threshold``,
        paired by seed (exact McNemar by :func:`sign_flip_test`);
    relapse
        with ``curves`` (``{cell: (seeds, windows)}``,
        :func:`chasebook.study.annealing.load_curves_table`):
        relapses per window at risk after the trial learned (:func:`relapse_exposure`); without:
        the table's relapses at ``factor`` among trials that learned and did not collapse;
        paired over the seeds where both trials have a value.

    ``adjust="holm"`` adjusts each measure within its family (None: unadjusted).  ``stability``
    is ``"more stable"`` if annealing is significantly lower on one measure and higher on none,
    ``"less stable"`` the other way, ``"mixed"`` if both, ``"not comparable"`` if no constant
    trial learned, else ``"no clear difference"``."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    if adjust not in ("holm", None):
        raise ValueError(f"adjust must be 'holm' or None, got {adjust!r}")
    table = table.reset_index(drop=True)
    flags, rel, learned = _stability_measures(table, curves, learned_steps, capture_threshold,
                                              factor)
    frame = table.assign(_c=flags.astype(float), _r=rel, _l=learned)
    rows = []
    for eta, gamma, alt, ref in _pair_cells(frame, reference_gamma):
        a, b = _by_seed(alt, "_c").to_numpy(), _by_seed(ref, "_c").to_numpy()
        ra, rb = _by_seed(alt, "_r").to_numpy(), _by_seed(ref, "_r").to_numpy()
        both = ~np.isnan(ra) & ~np.isnan(rb)
        rd = ra[both] - rb[both]
        rows.append({"eta": eta, "gamma": gamma, "collapses_annealed": int(a.sum()),
                     "collapses_constant": int(b.sum()), "collapse_diff": float(np.mean(a - b)),
                     "collapse_p": sign_flip_test(a - b), "relapse_pairs": int(both.sum()),
                     "relapse_diff": float(rd.mean()) if rd.size else math.nan,
                     "relapse_p": sign_flip_test(rd) if rd.size else 1.0,
                     "constant_learned": int(ref["_l"].sum())})
    out = pd.DataFrame(rows)
    for m in ("collapse", "relapse"):
        out[f"{m}_p_adj"] = holm(out[f"{m}_p"]) if adjust == "holm" else out[f"{m}_p"]
    sig = {m: np.sign(out[f"{m}_diff"].fillna(0)) * (out[f"{m}_p_adj"] <= level)
           for m in ("collapse", "relapse")}
    lower = (sig["collapse"] < 0) | (sig["relapse"] < 0)
    higher = (sig["collapse"] > 0) | (sig["relapse"] > 0)
    out["stability"] = np.select(
        [out["constant_learned"] == 0, lower & higher, lower, higher],
        ["not comparable", "mixed", "more stable", "less stable"], "no clear difference")
    out.attrs.update(learned_steps=learned_steps, capture_threshold=capture_threshold,
                     factor=factor, adjust=adjust, family_size=len(out))
    return out


def stability_sensitivity(table, curves=None, *, learned_steps=(50.0, 100.0),
                          capture_thresholds=(0.25, 0.5, 0.75), factor: float = 2.0,
                          level: float = 0.05):
    """The stability verdict's sensitivity to the 'learned' and collapse thresholds: one row
    per (learned_steps, capture_threshold) with the number of pairs of each
    :func:`stability_effects` verdict, Holm-adjusted and (``*_unadjusted``) not, and the pairs
    that come out more stable after adjustment."""
    import pandas as pd  # optional dependency: pandas (the [sweep] extra)

    rows = []
    for ls in learned_steps:
        for ct in capture_thresholds:
            row = {"learned_steps": ls, "capture_threshold": ct}
            for adjust, suffix in (("holm", ""), (None, "_unadjusted")):
                eff = stability_effects(table, curves, learned_steps=ls, capture_threshold=ct,
                                        factor=factor, adjust=adjust, level=level)
                counts = eff["stability"].value_counts()
                for verdict in ("more stable", "less stable", "mixed", "not comparable"):
                    row[verdict.replace(" ", "_") + suffix] = int(counts.get(verdict, 0))
                if adjust:
                    row["pairs"] = len(eff)
                    more = eff[eff["stability"] == "more stable"]
                    row["more_stable_pairs"] = ", ".join(
                        f"eta={e:g} gamma={g:g}" for e, g in zip(more["eta"], more["gamma"]))
            rows.append(row)
    return pd.DataFrame(rows)
