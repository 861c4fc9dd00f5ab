"""The package's own elementary functions (chasebook.base.detmath) and their compiled twins
(chasebook.kernels.jitmath): bit for bit equal to each other, about 1 ulp from the C library, and
the only way the numerical core evaluates exp, log, sin, cos, powers and normal draws."""

from __future__ import annotations

import ast
import math
from decimal import Decimal, localcontext
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from chasebook.base import detmath
from chasebook.kernels import jitmath as nm
from chasebook.kernels import search as _numba_search
from chasebook.kernels import update as _numba_update
from chasebook.kernels import world as _numba_world

PACKAGE = Path(detmath.__file__).resolve().parent


@njit
def _apply(f, x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = f(x[i])
    return out


@njit
def _normals(u1, u2):
    out = np.empty((u1.size, 2))
    for i in range(u1.size):
        out[i, 0], out[i, 1] = nm.normal_pair(u1[i], u2[i])
    return out


def _bits_equal(a, b) -> bool:
    """Equal bit for bit, NaN payloads aside (every NaN counts as the same)."""
    a, b = np.asarray(a), np.asarray(b)
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    return bool(np.array_equal(nan_a, nan_b)
                and np.array_equal(a[~nan_a].view(np.int64), b[~nan_b].view(np.int64)))


SPECIAL = np.array([0.0, -0.0, 1.0, -1.0, 0.5, np.nan, np.inf, -np.inf, 5e-324, -5e-324,
                    1e-310, 2.2250738585072014e-308, 1.7976931348623157e308, detmath.EXP_MAX,
                    detmath.EXP_MIN, np.nextafter(detmath.EXP_MAX, np.inf),
                    np.nextafter(detmath.EXP_MIN, -np.inf), -708.4, -745.0, 709.0, -1e-17, 1e-17])


def _exp_args(rng):
    return np.concatenate([rng.uniform(-760, 720, 200_000), rng.uniform(-2, 2, 200_000),
                           SPECIAL])


def _log_args(rng):
    return np.concatenate([10.0 ** rng.uniform(-323, 308, 200_000), rng.uniform(0.5, 2, 200_000),
                           SPECIAL])


def _turn_args(rng):
    return np.concatenate([rng.random(200_000), rng.uniform(-1e4, 1e4, 100_000),
                           np.arange(-8, 9) / 8.0, SPECIAL])


# ------------------------------------------------------------------ twins, bit for bit
def test_compiled_exp_log_are_the_numpy_forms_bit_for_bit():
    rng = np.random.default_rng(20021)
    x = _exp_args(rng)
    assert _bits_equal(_apply(nm.exp, x), detmath.exp(x))
    y = _log_args(rng)
    assert _bits_equal(_apply(nm.log, y), detmath.log(y))


def test_vectorised_exp_is_the_scalar_exp_bit_for_bit():
    x = _exp_args(np.random.default_rng(7))
    out, t, s1, s2 = (np.empty_like(x) for _ in range(4))
    nm.vexp(x, out, t, s1, s2, x.size)
    assert _bits_equal(out, detmath.exp(x))


def test_compiled_turn_functions_and_normals_are_the_numpy_forms_bit_for_bit():
    rng = np.random.default_rng(3)
    u = _turn_args(rng)
    assert _bits_equal(_apply(nm.cos_turns, u), detmath.cos_turns(u))
    assert _bits_equal(_apply(nm.sin_turns, u), detmath.sin_turns(u))
    u1, u2 = rng.random(100_000), rng.random(100_000)
    z = _normals(u1, u2)
    ref = detmath.normal_from_uniforms(u1, u2)
    assert _bits_equal(z[:, 0], ref[0]) and _bits_equal(z[:, 1], ref[1])


def test_a_scalar_gives_the_bits_of_the_same_element_in_an_array():
    x = _exp_args(np.random.default_rng(11))[::997]
    whole = detmath.exp(x)
    assert all(_bits_equal(detmath.exp(v), whole[i]) for i, v in enumerate(x))


# ------------------------------------------------------------------ accuracy
def _ulps(a, ref):
    a, ref = np.asarray(a), np.asarray(ref)
    fin = np.isfinite(ref) & (ref != 0)
    return np.abs(a[fin] - ref[fin]) / np.spacing(np.abs(ref[fin]))


def test_exp_and_log_are_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(5)
    x = _exp_args(rng)
    ref = np.array([math.exp(v) if v <= detmath.EXP_MAX else (np.inf if v > 0 else np.nan)
                    for v in x])
    got = detmath.exp(x)
    assert _ulps(got, ref).max() <= 1.0
    assert np.all(got[np.isposinf(x)] == np.inf) and np.all(got[np.isneginf(x)] == 0.0)
    y = _log_args(rng)
    y = y[np.isfinite(y) & (y > 0)]
    assert _ulps(detmath.log(y), [math.log(v) for v in y]).max() <= 1.0
    assert detmath.log(0.0) == -np.inf and np.isnan(detmath.log(-1.0))
    assert detmath.log(np.inf) == np.inf


def test_turn_functions_are_accurate_and_exact_at_quarter_turns():
    rng = np.random.default_rng(9)
    u = rng.random(100_000)
    assert np.abs(detmath.cos_turns(u) - np.cos(2 * np.pi * u)).max() < 1e-15
    assert np.abs(detmath.sin_turns(u) - np.sin(2 * np.pi * u)).max() < 1e-15
    quarters = np.arange(-8, 9) / 4.0
    assert np.array_equal(detmath.cos_turns(quarters), np.round(np.cos(2 * np.pi * quarters)))
    assert np.array_equal(detmath.sin_turns(quarters), np.round(np.sin(2 * np.pi * quarters)))
    assert np.isnan(detmath.cos_turns(np.inf)) and np.isnan(detmath.sin_turns(np.nan))
    assert abs(float(detmath.cos(math.pi / 6)) - math.sqrt(3) / 2) <= 2.3e-16


def test_atan2_is_accurate_and_follows_numpy_at_zeros_and_infinities():
    rng = np.random.default_rng(13)
    y = rng.standard_normal(200_000) * np.exp(rng.uniform(-5, 5, 200_000))
    x = rng.standard_normal(200_000) * np.exp(rng.uniform(-5, 5, 200_000))
    assert _ulps(detmath.atan2(y, x), np.arctan2(y, x)).max() <= 4.0
    special = [0.0, -0.0, 1.0, -1.0, np.inf, -np.inf]
    yy, xx = np.meshgrid(special, special)
    assert _bits_equal(detmath.atan2(yy, xx), np.arctan2(yy, xx))
    assert np.isnan(detmath.atan2(np.nan, 1.0)) and np.isnan(detmath.atan2(1.0, np.nan))


def test_box_muller_draws_are_standard_normal():
    rng = np.random.default_rng(2002)
    z0, z1 = detmath.normal_from_uniforms(rng.random(200_000), rng.random(200_000))
    z = np.concatenate([z0, z1])
    assert abs(z.mean()) < 0.01 and abs(z.std() - 1.0) < 0.01
    assert abs(np.mean(z0 * z1)) < 0.01                  # the two of a pair uncorrelated
    assert np.mean(np.abs(z) > 1.959963984540054) == pytest.approx(0.05, abs=0.003)
    # 1 - u is exact, so u = 0 gives radius 0, not an infinite draw
    assert detmath.normal_from_uniforms(0.0, 0.3)[0] == 0.0


def test_constants_are_the_correctly_rounded_values():
    with localcontext() as ctx:
        ctx.prec = 50
        pi = Decimal("3.14159265358979323846264338327950288419716939937510")
        for value, exact in ((detmath.LOG_2PI, (2 * pi).ln()), (detmath.INV_2PI, 1 / (2 * pi)),
                             (detmath.LOG2E, 1 / Decimal(2).ln())):
            low, high = Decimal(np.nextafter(value, -1)), Decimal(np.nextafter(value, 2))
            assert abs(Decimal(value) - exact) <= min(abs(low - exact), abs(high - exact))
        assert Decimal(detmath.LN2_HI) + Decimal(detmath.LN2_LO) == pytest.approx(
            Decimal(2).ln(), abs=Decimal("3e-26"))
    assert (float(detmath.LN2_HI) * 2 ** 32).is_integer()          # n * LN2_HI is exact


def test_geometric_term_is_the_recursion():
    eta, gamma = 0.1, 0.996
    x = eta
    for t in range(1, 1500):
        x = gamma * x
        assert detmath.geometric_term(eta, gamma, t) == x
    assert detmath.geometric_term(0.3, 1.0, 999) == 0.3
    with pytest.raises(ValueError, match="index"):
        detmath.geometric_term(0.1, 0.9, -1)


# ------------------------------------------------------------------ the cache digests
def test_recorded_source_digests_are_current():
    """numba's cache does not see a change in another module: every kernel module records the
    digest of the math it was compiled against, and editing that string re-stamps the file."""
    stale = []
    if nm.DETMATH_DIGEST != nm.source_digest("base.detmath"):
        stale.append(f"kernels.jitmath.DETMATH_DIGEST = {nm.source_digest('base.detmath')!r}")
    want = nm.source_digest("base.detmath", "kernels.jitmath")
    for module in (_numba_search, _numba_update, _numba_world):
        if module.MATH_DIGEST != want:
            stale.append(f"{module.__name__}.MATH_DIGEST = {want!r}")
    assert not stale, ("stale: " + "; ".join(stale)
                       + " -- run python tools/update_kernel_digests.py")


# ------------------------------------------------------------------ what the core may call
CORE = ("base/config", "model/mesh", "base/detmath", "model/ngnet", "task/chase", "task/actions",
        "task/env", "learner/argmax", "task/baselines", "learner/qlearning", "learner/rollout",
        "learning/training", "learning/evaluation", "learning/engine", "learner/tabular",
        "task/grid_pursuit", "envs/pettingzoo_env", "envs/gym_env", "kernels/jitmath",
        "kernels/search", "kernels/update", "kernels/world", "task/situations",
        "study/experiments", "study/diagnostics", "envs/options", "envs/policies", "study/fig7",
        "study/drl")
"""the modules whose floating-point values reach a trajectory, an evaluation or a reported
direction"""

BANNED = {"exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "sin", "cos", "tan",
          "arctan", "arctan2", "atan", "atan2", "hypot", "power", "pow", "float_power",
          "standard_normal", "normal", "matmul", "dot", "einsum", "tensordot", "inner",
          "vdot"}
"""functions whose last bit depends on the machine (C library, NumPy's SIMD dispatch, BLAS)"""


INTEGER_POWERS = {"self.size ** 4", "bins ** state_dims"}
"""powers of integers (table sizes), exact"""


def _violations(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    in_messages = {id(n) for s in ast.walk(tree) if isinstance(s, ast.JoinedStr)
                   for n in ast.walk(s)}          # f-strings: error messages, no results
    found = []
    for node in ast.walk(tree):
        if id(node) in in_messages:
            continue
        if isinstance(node, ast.Attribute) and node.attr in BANNED and isinstance(
                node.value, ast.Name) and node.value.id in ("np", "math", "numpy", "rng"):
            found.append(f"{path.name}:{node.lineno} {node.value.id}.{node.attr}")
        if isinstance(node, ast.Attribute) and node.attr in ("standard_normal", "normal"):
            found.append(f"{path.name}:{node.lineno} .{node.attr}")
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Pow, ast.MatMult)):
            ints = all(isinstance(v, ast.Constant) and type(v.value) is int
                       for v in (node.left, node.right))
            if not ints and ast.unparse(node) not in INTEGER_POWERS:
                found.append(f"{path.name}:{node.lineno} {type(node.op).__name__}")
        if isinstance(node, ast.keyword) and node.arg == "fastmath":
            found.append(f"{path.name}:{node.lineno} fastmath")
    return found


def test_the_core_calls_no_machine_dependent_function():
    found = []
    for name in CORE:
        found += _violations(PACKAGE.parent / f"{name}.py")
    allowed = {"detmath.py"}          # defines the functions (math.ldexp of exact powers only)
    found = [f for f in found if f.split(":")[0] not in allowed]
    assert not found, found


def test_no_fastmath_anywhere_in_the_package():
    """Nor in the tools, whose probes run beside the trials they check."""
    tools = PACKAGE.parent / "tools"
    found = [f for p in sorted([*PACKAGE.rglob("*.py"), *tools.rglob("*.py")])
             for f in _violations(p) if f.endswith("fastmath")]
    assert not found, found


def test_the_source_check_catches_planted_calls(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import numpy as np\nimport math\n"
                   "a = np.exp(1.0)\nb = math.cos(2.0)\nc = 2.0 ** 0.5\nd = x @ y\n"
                   "e = rng.standard_normal(2)\nf = 10 ** 6\n"
                   "from numba import njit\n@njit(fastmath=True)\ndef g(x):\n    return x\n")
    found = sorted(f.split(" ", 1)[1] for f in _violations(bad))
    assert found == sorted(["np.exp", "math.cos", "Pow", "MatMult", "rng.standard_normal",
                            ".standard_normal", "fastmath"]), found


def test_vector_dot_is_the_scalar_lane_order_bit_for_bit():
    """The search's dot products (LLVM <8 x double> operations) sum in the eight lanes that the
    scalar statement writes out, whatever the CPU's vector width."""
    rng = np.random.default_rng(8)
    for m in list(range(0, 70)) + [50] * 100:
        xw, x, y = rng.standard_normal((3, m)) * np.exp(rng.uniform(-30, 30, (3, m)))
        assert nm.dot2_lanes(xw, x, y, m) == nm.dot2_lanes_scalar(xw, x, y, m), m


def test_four_row_dot_is_four_single_dots_bit_for_bit():
    """The search contracts four valid points of a row at once; each result is bitwise the
    one-point dot product (the same lanes, only the accumulators are independent)."""
    rng = np.random.default_rng(9)
    for m in list(range(0, 70)) + [50] * 50:
        mp = (m + 7) // 8 * 8
        xw, x = rng.standard_normal((2, mp)) * np.exp(rng.uniform(-30, 30, (2, mp)))
        yf = rng.standard_normal((9, mp)) * np.exp(rng.uniform(-30, 30, (9, mp)))
        rows = [int(r) for r in rng.integers(0, 9, 4)]
        got = nm.dot2_rows4(xw, x, yf, *rows, m)
        want = sum((nm.dot2_lanes(xw, x, np.ascontiguousarray(yf[r]), m) for r in rows), ())
        assert np.array_equal(np.array(got).view(np.int64), np.array(want).view(np.int64)), m


def test_vector_walks_are_the_per_unit_walks_bit_for_bit():
    """The search's factor walks, eight units at a time, give the per-unit walks' bits: random
    peaks, ratios down to the truncation, NaN, padding to whole blocks."""
    rng = np.random.default_rng(10)
    for case in range(300):
        m = int(rng.integers(1, 80))
        n = int(rng.integers(2, 12))
        mp = (m + 7) // 8 * 8

        def draw(power):
            return rng.random(m) ** rng.integers(1, power)

        j0 = rng.integers(0, n, m)
        j0f = j0.astype(np.float64)
        amp, rho, sig, q2 = draw(400), draw(300), draw(300), draw(200)
        if case % 7 == 0:
            amp[int(rng.integers(m))] = np.nan
        w = rng.standard_normal(m)
        out, outw = np.zeros((n, m)), np.zeros((n, m))
        _numba_search._walk_x(out, outw, w, j0, amp, rho, sig, q2, n, m)
        yout = np.zeros((n, m))
        _numba_search._walk_y(yout, j0, rho, sig, q2, n, m)

        def pad(a):
            b = np.zeros(mp, dtype=a.dtype)
            b[:m] = a
            return b

        vout, voutw, vy = (np.zeros((n, mp)) for _ in range(3))
        _numba_search.walks8(vout, voutw, pad(w), pad(j0f), pad(amp), pad(rho), pad(sig),
                             pad(q2))
        ones = np.ones(mp)
        _numba_search.walks8(vy, None, None, pad(j0f), ones, pad(rho), pad(sig), pad(q2))
        for scalar, vector in ((out, vout), (outw, voutw), (yout, vy)):
            assert np.array_equal(scalar.view(np.int64), vector[:, :m].view(np.int64)), case


def test_vector_log_is_the_scalar_log_bit_for_bit():
    rng = np.random.default_rng(11)
    x = np.concatenate([np.exp(rng.uniform(-709, 709, 20000)), rng.random(1000) * 1e-308,
                        [0.0, -0.0, -1.0, np.inf, -np.inf, np.nan, 5e-324, 2.2250738585072014e-308,
                         1.0, 0.5, detmath.SQRT_HALF, np.nextafter(detmath.SQRT_HALF, 0.0)]])
    out, mbuf, ebuf = (np.empty_like(x) for _ in range(3))
    nm.vlog(x, out, mbuf, ebuf, x.shape[0])
    want = np.array([nm.log(v) for v in x])
    assert np.array_equal(out.view(np.int64), want.view(np.int64))
