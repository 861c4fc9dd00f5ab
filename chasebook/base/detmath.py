"""Elementary functions that give the same bits on every machine (NumPy form).

IEEE 754 fixes the result of +, -, *, /, sqrt, the comparisons and a few exact operations
(``frexp``, ``floor``) to the last bit; it does not fix ``exp``, ``log``, ``sin``,
``cos`` or ``pow``.  NumPy evaluates those with SIMD code chosen for the CPU it runs on (AVX-512,
AVX2, baseline, NEON), and the C library has variants of its own (with and without FMA), all
accurate to an ulp or so and not equal to one another.  Training is chaotic: one last-bit
difference in one Q value flips a greedy choice and the trial goes elsewhere.  So everything
whose value reaches a trajectory is evaluated here, from the exact operations only, in an order
the code fixes:

* :func:`exp` -- ``x = n ln2 + r`` (Cody-Waite, ``|r| <= ln2 / 2``), a degree-13 Taylor
  polynomial for ``exp(r)``, and ``2^n`` applied as two exact powers of two (so that a subnormal
  result is rounded once);
* :func:`log` -- ``x = 2^k m`` with ``m`` in ``[sqrt(1/2), sqrt(2))`` by ``frexp``, and
  ``log(m) = 2 atanh(s)``, ``s = (m - 1) / (m + 1)``, by its series in ``s^2``;
* :func:`cos_turns`, :func:`sin_turns` -- ``cos(2 pi u)`` and ``sin(2 pi u)`` of an angle given in
  turns, the form every angle of the task takes (``2 pi`` times a uniform draw): the fraction
  of a turn ``u - floor(u)`` times 4 is split exactly into a quadrant ``q`` and ``|r| <= 1/2``, and
  ``sin``/``cos`` of ``(pi/2) r`` come from their Taylor series, so no multiple of ``pi`` is ever
  rounded (``sin_turns(0.5)`` is 0);
* :func:`cos` in radians, as ``cos_turns(x / 2 pi)``, for the one angle a configuration gives
  (``case1_angle``), and :func:`atan2`, the direction of a move the book reports (Fig. 7);
* :func:`normal_from_uniforms` -- standard normal draws by the Box-Muller transform of two
  uniform draws, ``sqrt(-2 log(1 - u1)) (cos 2 pi u2, sin 2 pi u2)``; NumPy's own
  ``standard_normal`` calls the C library's ``exp`` and ``log1p``;
* :func:`geometric_term` -- a power ``a r^t`` as the recursion ``x_t = r x_{t-1}`` (the annealed
  learning coefficient of §2.4, eta_t = gamma eta_{t-1}).

Each function is accurate to about 1 ulp (tested against the C library over many points); the
point is not accuracy beyond that but that the result is a function of the argument alone.
:mod:`chasebook.kernels.jitmath` holds the compiled twins, the same operations in the same order,
and the tests hold the two bit for bit equal.  NumPy evaluates each ``+`` and ``*`` here as its
own correctly rounded ufunc (no fused multiply-add), as the compiled twins do (numba contracts
nothing without fast-math flags).

The constants are derived below from exact rationals and from ``decimal`` arithmetic at 50
digits (pi, ln 2), each rounded once to float64.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np

__all__ = ["exp", "log", "cos_turns", "sin_turns", "cos", "normal_from_uniforms",
           "geometric_term", "atan2", "PI", "HALF_PI", "QUARTER_PI", "TAN_PI_8", "ATAN_C",
           "LOG_2PI", "INV_2PI", "LOG2E", "LN2_HI", "LN2_LO", "SIN_C", "COS_C",
           "EXP_C", "LOG_C", "MAGIC", "EXP_MAX", "EXP_MIN", "SQRT_HALF", "POW2", "POW2_OFFSET"]

# ------------------------------------------------------------------------------ constants
_PI_50 = Decimal("3.14159265358979323846264338327950288419716939937510582097494")
with localcontext() as _ctx:
    _ctx.prec = 60
    _LN2_D = Decimal(2).ln()
    LOG_2PI = float((2 * _PI_50).ln())
    """log(2 pi), correctly rounded (the normalisation of every Gaussian of the NGnet)"""
    INV_2PI = float(1 / (2 * _PI_50))
    """1 / (2 pi), correctly rounded"""
    LOG2E = float(1 / _LN2_D)
    """log2(e), correctly rounded"""
    # ln 2 split so that n * LN2_HI is exact for |n| < 2^21 (LN2_HI: 32 significant bits)
    _ln2 = Fraction(_LN2_D)
    _ln2_hi = Fraction(math.floor(_ln2 * 2 ** 32), 2 ** 32)
    LN2_HI = float(_ln2_hi)
    LN2_LO = float(_ln2 - _ln2_hi)
    _HALF_PI = _PI_50 / 2
    # sin((pi/2) r) = sum_k SIN_C[k] r^(2k+1), cos((pi/2) r) = sum_k COS_C[k] r^(2k), k = 0..10
    SIN_C = tuple(float((-1) ** k * _HALF_PI ** (2 * k + 1) / math.factorial(2 * k + 1))
                  for k in range(11))
    COS_C = tuple(float((-1) ** k * _HALF_PI ** (2 * k) / math.factorial(2 * k))
                  for k in range(11))
    PI = float(_PI_50)
    """pi, correctly rounded"""
    HALF_PI = float(_HALF_PI)
    QUARTER_PI = float(_PI_50 / 4)
    TAN_PI_8 = float(Decimal(2).sqrt() - 1)
    """tan(pi/8) = sqrt(2) - 1: above it :func:`atan2` reduces by pi/4"""
del _ctx, _ln2, _ln2_hi

EXP_C = tuple(1.0 / math.factorial(k) for k in range(14))
"""Taylor coefficients 1/k! of exp, k = 0..13 (each an exact integer divided once)"""

LOG_C = tuple(2.0 / (2 * k + 1) for k in range(1, 12))
"""coefficients 2/(2k+1), k = 1..11, of 2 atanh(s) = 2s + s (sum_k LOG_C[k-1] s^(2k))"""

ATAN_C = tuple((1.0 if k % 2 == 0 else -1.0) / (2 * k + 1) for k in range(1, 22))
"""Taylor coefficients (-1)^k/(2k+1), k = 1..21, of atan(u) = u + u (sum_k ATAN_C[k-1] u^(2k))"""

MAGIC = 6755399441055744.0
"""1.5 * 2^52: adding it to |t| < 2^51 rounds t to an integer (the exponent of exp)"""

EXP_MAX = 709.782712893384
"""above this exp overflows: :func:`exp` returns inf"""

EXP_MIN = -745.1332191019412
"""below this exp underflows past the smallest subnormal: :func:`exp` returns 0"""

SQRT_HALF = 0.7071067811865476
"""sqrt(1/2) rounded; the mantissa of :func:`log` is brought into [SQRT_HALF, 2 SQRT_HALF)"""

POW2_OFFSET = 540
POW2 = np.array([math.ldexp(1.0, n - POW2_OFFSET) for n in range(2 * POW2_OFFSET)])
"""exact powers of two 2^(i - POW2_OFFSET), for the two halves of exp's 2^n (|n / 2| <= 538)"""


# ------------------------------------------------------------------------------ functions
def _f64(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def exp(x):
    """``e^x`` for every element of ``x``, the same bits on every machine (about 1 ulp).

    inf above :data:`EXP_MAX`, 0 below :data:`EXP_MIN`, NaN for NaN.  Returns an array
    (a 0-d array for a scalar).
    """
    x = _f64(x)
    nan = x != x
    big = x > EXP_MAX
    small = x < EXP_MIN
    xs = np.where(nan | big | small, 0.0, x)
    nf = (xs * LOG2E + MAGIC) - MAGIC                  # nearest integer to x / ln 2
    r = (xs - nf * LN2_HI) - nf * LN2_LO               # |r| <= ln2 / 2 (to rounding)
    p = np.full_like(r, EXP_C[13])
    for c in EXP_C[12::-1]:
        p = p * r + c
    n = nf.astype(np.int64)
    n1 = n >> 1                                        # floor(n / 2)
    n2 = n - n1
    out = (p * POW2[n1 + POW2_OFFSET]) * POW2[n2 + POW2_OFFSET]
    out = np.where(big, np.inf, out)
    out = np.where(small, 0.0, out)
    return np.where(nan, x, out)


def log(x):
    """Natural logarithm of every element of ``x``, the same bits on every machine (about 1 ulp).

    -inf at 0, NaN below 0 and for NaN, inf at inf.  Returns an array.
    """
    x = _f64(x)
    ok = (x > 0.0) & (x < np.inf)
    xs = np.where(ok, x, 1.0)
    m, e = np.frexp(xs)                                # xs = m 2^e, m in [1/2, 1)
    low = m < SQRT_HALF
    m = np.where(low, m + m, m)                        # m in [sqrt(1/2), sqrt(2))
    k = (e - low).astype(np.float64)
    f = m - 1.0                                        # exact
    s = f / (2.0 + f)
    z = s * s
    q = np.full_like(z, LOG_C[-1])
    for c in LOG_C[-2::-1]:
        q = q * z + c
    big_r = z * q                                      # 2 atanh(s) = 2 s + s big_r
    hfsq = 0.5 * f * f
    out = k * LN2_HI - ((hfsq - (s * (hfsq + big_r) + k * LN2_LO)) - f)
    out = np.where(x == 0.0, -np.inf, out)
    out = np.where(x == np.inf, np.inf, out)
    return np.where((x < 0.0) | (x != x), np.nan, out)


def _quadrant(u):
    """Split the turn u exactly: f = u - floor(u) in [0, 1), q = floor(4f + 1/2) in 0..4,
    r = 4f - q in about [-1/2, 1/2], and the quadrant q mod 4."""
    u = _f64(u)
    v = 4.0 * (u - np.floor(u))                        # both steps exact
    q = np.floor(v + 0.5)
    r = v - q
    return r, q.astype(np.int64) & 3


def _sin_cos_poly(r):
    z = r * r
    s = np.full_like(z, SIN_C[10])
    c = np.full_like(z, COS_C[10])
    for k in range(9, -1, -1):
        s = s * z + SIN_C[k]
        c = c * z + COS_C[k]
    return r * s, c


def _turn(u, shift):
    """sin(2 pi u) for shift 0, cos(2 pi u) for shift 1 (a quarter turn ahead): the value of
    the reduced angle's sine or cosine with the sign of its quadrant; NaN for a non-finite u."""
    u = _f64(u)
    fin = np.isfinite(u)
    r, quad = _quadrant(np.where(fin, u, 0.0))
    s, c = _sin_cos_poly(r)
    quad = (quad + shift) & 3
    out = np.where(quad == 0, s, np.where(quad == 1, c, np.where(quad == 2, -s, -c)))
    return np.where(fin, out, np.nan)


def cos_turns(u):
    """``cos(2 pi u)`` for every element of ``u`` (an angle in turns), the same bits on every
    machine; exact at multiples of a quarter turn.  NaN for a non-finite ``u``."""
    return _turn(u, 1)


def sin_turns(u):
    """``sin(2 pi u)`` for every element of ``u`` (an angle in turns), the same bits on every
    machine; exact at multiples of a quarter turn.  NaN for a non-finite ``u``."""
    return _turn(u, 0)


def cos(x):
    """``cos(x)`` in radians as :func:`cos_turns` of ``x / 2 pi`` (a few ulp for |x| up to a few
    turns; the same bits on every machine)."""
    return cos_turns(_f64(x) * INV_2PI)


def atan2(y, x):
    """The angle of the point (x, y) in (-pi, pi], as ``np.arctan2`` (signed zeros and
    infinities included), the same bits on every machine (a few ulp).  The ratio of the smaller
    to the larger coordinate ``t`` in [0, 1] is reduced to ``|u| <= tan(pi/8)`` by
    ``atan t = pi/4 + atan((t - 1)/(t + 1))`` and ``atan u`` comes from its Taylor series."""
    y, x = np.broadcast_arrays(_f64(y), _f64(x))
    ay, ax = np.abs(y), np.abs(x)
    swap = ay > ax
    num, den = np.where(swap, ax, ay), np.where(swap, ay, ax)
    both_inf = np.isinf(num) & np.isinf(den)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(den == 0.0, 0.0, np.where(both_inf, 1.0, num / np.where(den == 0.0, 1.0,
                                                                            den)))
    high = t > TAN_PI_8
    u = np.where(high, (t - 1.0) / (t + 1.0), t)
    z = u * u
    p = np.full_like(z, ATAN_C[-1])
    for c in ATAN_C[-2::-1]:
        p = p * z + c
    a = u + u * (z * p)
    a = np.where(high, QUARTER_PI + a, a)
    a = np.where(swap, HALF_PI - a, a)
    a = np.where(np.signbit(x), PI - a, a)
    out = np.where(np.signbit(y), -a, a)
    return np.where(np.isnan(x) | np.isnan(y), np.nan, out)


def normal_from_uniforms(u1, u2):
    """Two independent standard normal draws from two uniform draws in [0, 1) (Box-Muller):
    ``sqrt(-2 log(1 - u1)) cos(2 pi u2)`` and ``... sin(2 pi u2)``.  ``1 - u1`` is exact and in
    (0, 1] for the draws of ``Generator.random``."""
    radius = np.sqrt(-2.0 * log(1.0 - _f64(u1)))
    return radius * cos_turns(u2), radius * sin_turns(u2)


_SCHEDULES: dict[tuple[float, float], list[float]] = {}


def geometric_term(first: float, ratio: float, index: int) -> float:
    """``first * ratio**index`` as the recursion ``x_t = ratio * x_{t-1}``, ``x_0 = first``:
    one correctly rounded product per step (``**`` goes to the C library's ``pow``, whose last
    bit differs between machines).  The terms are kept per ``(first, ratio)``, so a schedule
    read episode by episode costs one product per episode."""
    if index < 0:
        raise ValueError(f"index must be >= 0, got {index}")
    terms = _SCHEDULES.setdefault((float(first), float(ratio)), [float(first)])
    if len(_SCHEDULES) > 256:                          # many schedules seen: start afresh
        _SCHEDULES.clear()
        terms = _SCHEDULES.setdefault((float(first), float(ratio)), [float(first)])
    ratio = float(ratio)
    while len(terms) <= index:
        terms.append(ratio * terms[-1])
    return terms[index]
