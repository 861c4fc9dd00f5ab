"""Compiled twins of :mod:`chasebook.base.detmath`: elementary functions and sums that give the
same bits on every machine, for the kernels.

Every function performs the operations of its NumPy twin in the same order (numba contracts no
multiply-add and reorders no sum without fast-math flags, and none is used anywhere in the
package), so the kernels and the NumPy reference share their last bits; the tests compare them
bit for bit.  What is here:

* scalar :func:`exp`, :func:`log`, :func:`cos_turns`, :func:`sin_turns`, :func:`normal_pair`;
* :func:`vexp`, the exponential of a whole buffer, written so that LLVM vectorises it (the
  power of two is assembled from the bits of the rounded exponent) and equal bit for bit to
  :func:`exp` element by element; :func:`vlog` likewise for :func:`log`;
* :func:`pairwise_sum`, NumPy's order of summing a contiguous float64 row (the order of the
  reference's ``np.sum``);
* :func:`dot2_lanes`, two dot products in eight fixed lanes: lane ``j`` sums the terms
  ``i = j (mod 8)`` of the first ``8 floor(m/8)`` in order, the lanes are combined as
  ``((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7))`` and the last ``m mod 8`` terms are added
  in order.  The order is written out, so a CPU with 2, 4 or 8 lanes per vector gives the same
  sum.  :func:`dot2_rows4` is the same for four right-hand rows at once (four independent sets
  of accumulators, bit for bit four calls of :func:`dot2_lanes`).

numba's on-disk cache does not notice a change in a compiled function of another module (nor in
a constant taken from one).  So this module records :data:`DETMATH_DIGEST`, the digest of
:mod:`chasebook.base.detmath`, and each kernel module that calls these records ``MATH_DIGEST``, the
digest of both files (:func:`source_digest`); a test fails when a recorded digest is stale.
Updating the string changes the file that records it, and that invalidates its cache.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.extending import intrinsic

from chasebook.base.detmath import (COS_C, EXP_C, EXP_MAX, EXP_MIN, LN2_HI, LN2_LO, LOG2E, LOG_C,
                                    MAGIC, POW2, POW2_OFFSET, SIN_C, SQRT_HALF)

__all__ = ["exp", "log", "cos_turns", "sin_turns", "normal_pair", "vexp", "vlog", "pairwise_sum",
           "dot2_lanes", "dot2_lanes_scalar", "dot2_rows4", "splat8", "MAGIC_BITS", "DETMATH_DIGEST", "source_digest"]

DETMATH_DIGEST = "278e07c86eed91a5da190f840404aac1f7e31cc1dd7b2327220c5d7790e85e1c"
"""SHA-256 of chasebook/base/detmath.py that this module was last compiled against (see the
notes)"""


def source_digest(*modules: str) -> str:
    """SHA-256 over the source files of the named modules of the package, in order (dotted
    names below ``chasebook``: ``"base.detmath"``)."""
    package = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for name in modules:
        h.update((package / (name.replace(".", "/") + ".py")).read_bytes())
    return h.hexdigest()

MAGIC_BITS = int(np.array([MAGIC]).view(np.int64)[0])
"""the bits of :data:`chasebook.base.detmath.MAGIC`; bits(MAGIC + n) = MAGIC_BITS + n for |n| <
2^51"""

_jit = njit(cache=True, error_model="numpy")

(_E0, _E1, _E2, _E3, _E4, _E5, _E6, _E7, _E8, _E9, _E10, _E11, _E12, _E13) = EXP_C
(_L1, _L2, _L3, _L4, _L5, _L6, _L7, _L8, _L9, _L10, _L11) = LOG_C
(_S0, _S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8, _S9, _S10) = SIN_C
(_K0, _K1, _K2, _K3, _K4, _K5, _K6, _K7, _K8, _K9, _K10) = COS_C


@njit(cache=True, error_model="numpy", inline="always")
def _exp_poly(r):
    """exp(r) for |r| <= ln2 / 2: the Taylor polynomial of degree 13 by Horner's rule."""
    p = _E13
    p = p * r + _E12
    p = p * r + _E11
    p = p * r + _E10
    p = p * r + _E9
    p = p * r + _E8
    p = p * r + _E7
    p = p * r + _E6
    p = p * r + _E5
    p = p * r + _E4
    p = p * r + _E3
    p = p * r + _E2
    p = p * r + _E1
    return p * r + _E0


@_jit
def exp(x):
    """:func:`chasebook.base.detmath.exp` of one float64."""
    if x != x:
        return x
    if x > EXP_MAX:
        return np.inf
    if x < EXP_MIN:
        return 0.0
    nf = (x * LOG2E + MAGIC) - MAGIC
    r = (x - nf * LN2_HI) - nf * LN2_LO
    p = _exp_poly(r)
    n = int(nf)
    n1 = n >> 1
    n2 = n - n1
    return (p * POW2[n1 + POW2_OFFSET]) * POW2[n2 + POW2_OFFSET]


@_jit
def vexp(x, out, tbuf, s1buf, s2buf, k):
    """out[:k] = exp(x[:k]) element by element, bitwise :func:`exp`; tbuf, s1buf, s2buf are
    float64 scratch buffers of at least k elements.  Written as three simple loops so that LLVM
    vectorises them (the polynomial of :func:`exp` inlined, no table: 2^(n/2) is built from
    the bits of MAGIC + n)."""
    tb = tbuf.view(np.int64)
    for i in range(k):
        xi = x[i]
        xi = xi if not (xi < EXP_MIN) else EXP_MIN        # NaN passes through
        xi = xi if not (xi > EXP_MAX) else EXP_MAX
        t = xi * LOG2E + MAGIC
        nf = t - MAGIC
        r = (xi - nf * LN2_HI) - nf * LN2_LO
        out[i] = _exp_poly(r)
        tbuf[i] = t
    s1 = s1buf.view(np.int64)
    s2 = s2buf.view(np.int64)
    for i in range(k):
        n = tb[i] - MAGIC_BITS
        n1 = n >> 1
        s1[i] = (n1 + 1023) << 52
        s2[i] = (n - n1 + 1023) << 52
    for i in range(k):
        v = (out[i] * s1buf[i]) * s2buf[i]
        xi = x[i]
        v = v if not (xi < EXP_MIN) else 0.0
        out[i] = v if not (xi > EXP_MAX) else np.inf


@njit(cache=True, error_model="numpy", inline="always")
def _log_reduced(m, k):
    """log(m 2^k) for m in [sqrt(1/2), sqrt(2)): the core of :func:`log` and :func:`vlog`
    (inlined, so that the loop of :func:`vlog` still vectorises)."""
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    q = _L11
    q = q * z + _L10
    q = q * z + _L9
    q = q * z + _L8
    q = q * z + _L7
    q = q * z + _L6
    q = q * z + _L5
    q = q * z + _L4
    q = q * z + _L3
    q = q * z + _L2
    q = q * z + _L1
    big_r = z * q
    hfsq = 0.5 * f * f
    return k * LN2_HI - ((hfsq - (s * (hfsq + big_r) + k * LN2_LO)) - f)


@_jit
def log(x):
    """:func:`chasebook.base.detmath.log` of one float64."""
    if not x > 0.0:
        if x == 0.0:
            return -np.inf
        return np.nan
    if x == np.inf:
        return np.inf
    m, e = math.frexp(x)
    if m < SQRT_HALF:
        m = m + m
        e -= 1
    return _log_reduced(m, float(e))


_MANT_BITS = (1 << 52) - 1
_HALF_BITS = 1022 << 52                        # exponent field of [1/2, 1)
_MIN_NORMAL = 2.2250738585072014e-308


@_jit
def vlog(x, out, mbuf, ebuf, k):
    """out[:k] = log(x[:k]) element by element, bitwise :func:`log`; mbuf and ebuf are float64
    scratch buffers of at least k elements.  For positive normal finite x the mantissa and
    exponent of ``math.frexp`` come from the bits (two loops that LLVM vectorises); any other
    element (zero, negative, subnormal, inf, NaN) is then redone by the scalar :func:`log`."""
    xb = x.view(np.int64)
    mb = mbuf.view(np.int64)
    for i in range(k):
        b = xb[i]
        mb[i] = (b & _MANT_BITS) | _HALF_BITS
        ebuf[i] = float(((b >> 52) & 2047) - 1022)
    for i in range(k):
        m = mbuf[i]
        low = m < SQRT_HALF
        m = m + m if low else m
        kf = ebuf[i] - 1.0 if low else ebuf[i]
        out[i] = _log_reduced(m, kf)
    for i in range(k):
        xi = x[i]
        if not (xi >= _MIN_NORMAL and xi < np.inf):
            out[i] = log(xi)


@_jit
def _sin_cos_turns(u):
    """(sin, cos) of 2 pi u for finite u (see :func:`chasebook.base.detmath.cos_turns`)."""
    v = 4.0 * (u - np.floor(u))       # np.floor: a float (math.floor is an int in numba)
    q = np.floor(v + 0.5)
    r = v - q
    quad = int(q) & 3
    z = r * r
    s = _S10
    c = _K10
    s = s * z + _S9
    c = c * z + _K9
    s = s * z + _S8
    c = c * z + _K8
    s = s * z + _S7
    c = c * z + _K7
    s = s * z + _S6
    c = c * z + _K6
    s = s * z + _S5
    c = c * z + _K5
    s = s * z + _S4
    c = c * z + _K4
    s = s * z + _S3
    c = c * z + _K3
    s = s * z + _S2
    c = c * z + _K2
    s = s * z + _S1
    c = c * z + _K1
    s = s * z + _S0
    c = c * z + _K0
    s = r * s
    if quad == 0:
        return s, c
    if quad == 1:
        return c, -s
    if quad == 2:
        return -s, -c
    return -c, s


@_jit
def cos_turns(u):
    """:func:`chasebook.base.detmath.cos_turns` of one float64."""
    if not math.isfinite(u):
        return np.nan
    return _sin_cos_turns(u)[1]


@_jit
def sin_turns(u):
    """:func:`chasebook.base.detmath.sin_turns` of one float64."""
    if not math.isfinite(u):
        return np.nan
    return _sin_cos_turns(u)[0]


@_jit
def normal_pair(u1, u2):
    """:func:`chasebook.base.detmath.normal_from_uniforms` of one pair of uniform draws."""
    radius = math.sqrt(-2.0 * log(1.0 - u1))
    if not math.isfinite(u2):
        return np.nan, np.nan
    s, c = _sin_cos_turns(u2)
    return radius * c, radius * s


# ---------------------------------------------------------------- NumPy's pairwise sum
@_jit
def _pairwise_block(a, lo, n):
    """Sum of a[lo:lo+n], n <= 128, in NumPy's order (eight accumulators)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@_jit
def pairwise_sum(a, lo, n):
    """Sum of a[lo:lo+n] in NumPy's pairwise order for any n (bitwise ``np.sum`` of a
    contiguous float64 row): blocks of at most 128 terms, each longer range split at
    ``n // 2 - (n // 2) % 8``.  The recursion runs on an explicit stack (numba cannot cache
    recursive functions)."""
    if n <= 128:
        return _pairwise_block(a, lo, n)
    starts = np.empty(64, dtype=np.int64)
    counts = np.empty(64, dtype=np.int64)
    stage = np.empty(64, dtype=np.int64)      # 0: not split, 1: left half pending, 2: right
    left = np.empty(64)
    depth = 0
    starts[0] = lo
    counts[0] = n
    stage[0] = 0
    while True:
        m = counts[depth]
        if m > 128:                            # split: the left half first
            half = m // 2
            half -= half % 8
            stage[depth] = 1
            depth += 1
            starts[depth] = starts[depth - 1]
            counts[depth] = half
            continue
        value = _pairwise_block(a, starts[depth], m)
        while True:                            # hand the value to the ranges above
            if depth == 0:
                return value
            depth -= 1
            if stage[depth] == 1:              # left half done: start the right half
                left[depth] = value
                stage[depth] = 2
                half = counts[depth] // 2
                half -= half % 8
                depth += 1
                starts[depth] = starts[depth - 1] + half
                counts[depth] = counts[depth - 1] - half
                break
            value = left[depth] + value        # both halves done


# ---------------------------------------------------------------- dot products in fixed lanes
_V8 = ir.VectorType(ir.DoubleType(), 8)


@intrinsic
def _lane_sums(typingctx, xw, x, y, blocks):
    """The eight lane sums of sum_i xw_i y_i and of sum_i x_i y_i over the first 8 * blocks
    terms (lane l sums the terms i = l mod 8, in order), written as LLVM vector operations on
    ``<8 x double>``: one IEEE multiply and one IEEE add per lane and term, no fast-math flag,
    so the backend splits them into whatever registers the CPU has (one of 8 lanes, two of 4,
    four of 2) without changing a bit."""
    for a in (xw, x, y):
        if not (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C"
                and a.dtype == types.float64):
            return None
    sig = types.UniTuple(types.float64, 16)(xw, x, y, blocks)

    def codegen(context, builder, signature, args):
        ptrs = [context.make_array(t)(context, builder, value=v).data
                for t, v in zip(signature.args[:3], args[:3])]
        zero = ir.Constant(_V8, [0.0] * 8)
        acc_num = cgutils.alloca_once_value(builder, zero)
        acc_den = cgutils.alloca_once_value(builder, zero)
        with cgutils.for_range(builder, args[3]) as loop:
            offset = builder.mul(loop.index, ir.Constant(loop.index.type, 8))
            vxw, vx, vy = (builder.load(builder.bitcast(builder.gep(p, [offset]),
                                                        _V8.as_pointer()), align=8)
                           for p in ptrs)
            builder.store(builder.fadd(builder.load(acc_num), builder.fmul(vxw, vy)), acc_num)
            builder.store(builder.fadd(builder.load(acc_den), builder.fmul(vx, vy)), acc_den)
        lanes = []
        for acc in (acc_num, acc_den):
            value = builder.load(acc)
            lanes += [builder.extract_element(value, ir.Constant(ir.IntType(32), lane))
                      for lane in range(8)]
        return context.make_tuple(builder, signature.return_type, lanes)

    return sig, codegen


@_jit
def dot2_lanes(xw, x, y, m):
    """(sum_i xw_i y_i, sum_i x_i y_i) over i < m in eight fixed lanes (see the module notes):
    the same sum for any vector width.  ``xw``, ``x``, ``y`` contiguous float64."""
    stop = m - m % 8
    (n0, n1, n2, n3, n4, n5, n6, n7,
     d0, d1, d2, d3, d4, d5, d6, d7) = _lane_sums(xw, x, y, stop // 8)
    num = ((n0 + n1) + (n2 + n3)) + ((n4 + n5) + (n6 + n7))
    den = ((d0 + d1) + (d2 + d3)) + ((d4 + d5) + (d6 + d7))
    for i in range(stop, m):
        num += xw[i] * y[i]
        den += x[i] * y[i]
    return num, den


@_jit
def dot2_lanes_scalar(xw, x, y, m):
    """:func:`dot2_lanes` with the lanes written as scalars: the readable statement of the
    order, which the tests hold the vector form to, bit for bit."""
    n0 = n1 = n2 = n3 = n4 = n5 = n6 = n7 = 0.0
    d0 = d1 = d2 = d3 = d4 = d5 = d6 = d7 = 0.0
    stop = m - m % 8
    for i in range(0, stop, 8):
        n0 += xw[i] * y[i]
        n1 += xw[i + 1] * y[i + 1]
        n2 += xw[i + 2] * y[i + 2]
        n3 += xw[i + 3] * y[i + 3]
        n4 += xw[i + 4] * y[i + 4]
        n5 += xw[i + 5] * y[i + 5]
        n6 += xw[i + 6] * y[i + 6]
        n7 += xw[i + 7] * y[i + 7]
        d0 += x[i] * y[i]
        d1 += x[i + 1] * y[i + 1]
        d2 += x[i + 2] * y[i + 2]
        d3 += x[i + 3] * y[i + 3]
        d4 += x[i + 4] * y[i + 4]
        d5 += x[i + 5] * y[i + 5]
        d6 += x[i + 6] * y[i + 6]
        d7 += x[i + 7] * y[i + 7]
    num = ((n0 + n1) + (n2 + n3)) + ((n4 + n5) + (n6 + n7))
    den = ((d0 + d1) + (d2 + d3)) + ((d4 + d5) + (d6 + d7))
    for i in range(stop, m):
        num += xw[i] * y[i]
        den += x[i] * y[i]
    return num, den


def splat8(builder, value, vtype):
    """An LLVM vector of eight copies of ``value`` (a helper for the intrinsics)."""
    undef = ir.Constant(vtype, ir.Undefined)
    v = builder.insert_element(undef, value, ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(v, undef, ir.Constant(ir.VectorType(ir.IntType(32), 8),
                                                        [0] * 8))


def _tree8(builder, value):
    """((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7)) of an ``<8 x double>``, in that order."""
    lane = [builder.extract_element(value, ir.Constant(ir.IntType(32), i)) for i in range(8)]
    return builder.fadd(builder.fadd(builder.fadd(lane[0], lane[1]),
                                     builder.fadd(lane[2], lane[3])),
                        builder.fadd(builder.fadd(lane[4], lane[5]),
                                     builder.fadd(lane[6], lane[7])))


def _is_c_f64(a, ndim):
    return (isinstance(a, types.Array) and a.ndim == ndim and a.layout == "C"
            and a.dtype == types.float64)


@intrinsic
def _row_sums(typingctx, xw, x, yf, rows, blocks):
    """For each row r of the tuple ``rows``: the eight-lane sums of xw . yf[r] and x . yf[r]
    over the first 8 * blocks terms, each combined by the tree of :func:`dot2_lanes` -- the
    order of :func:`_lane_sums`, for several rows at once (each row has its own accumulators,
    so the chains of additions overlap; the bits are those of one row at a time).
    :func:`dot2_lanes` keeps its own one-row intrinsic: expressed through this one (``y`` as a
    1 x m view), the search is about 15 % slower."""
    if not (_is_c_f64(xw, 1) and _is_c_f64(x, 1) and _is_c_f64(yf, 2)
            and isinstance(rows, types.UniTuple)):
        return None
    k = rows.count
    sig = types.UniTuple(types.float64, 2 * k)(xw, x, yf, rows, blocks)

    def codegen(context, builder, signature, args):
        axw, ax, ay = (context.make_array(t)(context, builder, value=v)
                       for t, v in zip(signature.args[:3], args[:3]))
        stride = cgutils.unpack_tuple(builder, ay.shape, 2)[1]
        row_ptrs = [builder.gep(ay.data, [builder.mul(r, stride)])
                    for r in cgutils.unpack_tuple(builder, args[3], k)]
        zero = ir.Constant(_V8, [0.0] * 8)
        accs = [(cgutils.alloca_once_value(builder, zero),
                 cgutils.alloca_once_value(builder, zero)) for _ in range(k)]
        with cgutils.for_range(builder, args[4]) as loop:
            offset = builder.mul(loop.index, ir.Constant(loop.index.type, 8))

            def load(ptr):
                return builder.load(builder.bitcast(builder.gep(ptr, [offset]),
                                                    _V8.as_pointer()), align=8)
            vxw = load(axw.data)
            vx = load(ax.data)
            for ptr, (acc_num, acc_den) in zip(row_ptrs, accs):
                vy = load(ptr)
                builder.store(builder.fadd(builder.load(acc_num), builder.fmul(vxw, vy)),
                              acc_num)
                builder.store(builder.fadd(builder.load(acc_den), builder.fmul(vx, vy)),
                              acc_den)
        out = []
        for acc_num, acc_den in accs:
            out += [_tree8(builder, builder.load(acc_num)), _tree8(builder, builder.load(acc_den))]
        return context.make_tuple(builder, signature.return_type, out)

    return sig, codegen


@_jit
def dot2_rows4(xw, x, yf, r0, r1, r2, r3, m):
    """:func:`dot2_lanes` of (xw, x) against the rows r0, r1, r2, r3 of the 2-D C-contiguous
    float64 array ``yf``, in one pass: (num0, den0, num1, den1, ...), each bit for bit
    ``dot2_lanes(xw, x, yf[r], m)``."""
    stop = m - m % 8
    n0, d0, n1, d1, n2, d2, n3, d3 = _row_sums(xw, x, yf, (r0, r1, r2, r3), stop // 8)
    for i in range(stop, m):
        n0 += xw[i] * yf[r0, i]
        d0 += x[i] * yf[r0, i]
        n1 += xw[i] * yf[r1, i]
        d1 += x[i] * yf[r1, i]
        n2 += xw[i] * yf[r2, i]
        d2 += x[i] * yf[r2, i]
        n3 += xw[i] * yf[r3, i]
        d3 += x[i] * yf[r3, i]
    return n0, d0, n1, d1, n2, d2, n3, d3
