"""Numba kernel for :func:`chasebook.learner.argmax.ngnet_mesh_search` (the default search
backend).

:func:`ngnet_mesh_search_numba` runs the whole coarse-to-fine search of §3.3 for a stack of P
NGnet Q-functions in one compiled call (all networks, all levels, no Python per level).

Agreement with the NumPy version
--------------------------------
* Candidates: the coordinates are ``centre + r * offsets[j]`` and the validity mask is
  ``inside & (x^2 + y^2 <= max_move^2)``, the expressions of :meth:`Mesh.level_points`
  (compiled without FMA contraction), so every candidate is bitwise a NumPy candidate.
* Ties go to the first maximum in row-major (x index, then y index) order, invalid points
  counting as -inf, NaN as a maximum -- the semantics of ``np.argmax``.
* The state exponents c_i are computed with NumPy's operations (including its pairwise sum),
  the shift is NumPy's (the largest x exponent of the level), and a level of a network is redone
  in the log domain (a port of NumPy's log-domain fallback) exactly when NumPy's criterion
  fires: a valid candidate with an unnormalised sum below :data:`chasebook.model.mesh.UNDERFLOW`.
* Values agree to a few 1e-15 of the weight scale max|w_i| (worst seen 7e-15 over 6000 random
  networks, |c_i| up to 1e5; 7e-14 relative to |Q| itself), not bitwise: the Gaussian factors
  come from a recurrence and the sums run in another order.  Hence actions are the same except
  where Q is flat to rounding (one unit dominating every candidate: very large alphas, or a
  state far from all but one centre); there NumPy's choice is decided by its own last-bit
  rounding and it disagrees with the direct evaluation (``mesh_search`` over ``predict``) just
  as often as this kernel does (alphas in [1e2, 1e4]: 58-77 networks in 100).

How it saves work
-----------------
Each Gaussian factorises into a state factor exp(c_i), an x factor and a y factor, so
``Q(x_j, y_k) = sum_i X_ij w_i Y_ik / sum_i X_ij Y_ik``; the NumPy version takes ``2 n``
exponentials per unit and level for the factors.  Along one axis of the uniform grid,
``e_j = exp(a - (alpha/2) (d0 + h j)^2)`` obeys ``e_{j+1} = e_j rho_j``, ``rho_{j+1} = rho_j
q2`` with ``q2 = exp(-alpha h^2)``.  The kernel starts at the grid point nearest the peak and
walks outward in both directions, so every ratio is <= 1: nothing overflows, and once a factor
falls below 1e-300 it is set to zero together with the rest of its walk (they are smaller
still; this keeps subnormal numbers out of the sums and changes no sum that the 1e-250 test
does not send to the log domain anyway).  That leaves six exponentials per unit and level, all
of non-positive arguments (the peak value, ``q2`` and the first ratio in each direction along
each axis), against ``2 n = 18``; they are evaluated together by the vectorised exp of
:mod:`chasebook.kernels.jitmath` (bitwise :func:`chasebook.base.detmath.exp`), the factor walks
eight units at a time (:func:`walks8`: vector operations whose every lane does what the per-unit
walks ``_walk_x`` and ``_walk_y`` state, bit for bit) and the contraction four valid points of a
row at a time with dot products summed in eight fixed lanes (:func:`dot2_rows4`, bitwise four
calls of :func:`~chasebook.kernels.jitmath.dot2_lanes`).  The per-unit walks stay in the module as
the readable statement that the tests hold the vector form to.

The recurrence's factors are within about 12 ulp of the exact Gaussian where the exponent is
small, and within 1.5e-13 relative for factors as small as e^-700, where a directly evaluated
float64 exp is itself only good to ~|exponent| eps (up to 2.6e-13).

Same bits on every machine
--------------------------
Everything is float64 and no fast-math flag is set: every sum runs in the order the code
writes (the dot products in eight lanes whatever the vector width of the CPU), no multiply-add
is fused, and exp and log are the package's own (:mod:`chasebook.kernels.jitmath`), not the C
library's.  So the search returns the same bits on every CPU.

Compilation is cached (``cache=True``, in ``chasebook/__pycache__``): a fresh process pays
about 0.5 s on the first call once the cache exists; the first compilation costs about 6 s of
CPU.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.extending import intrinsic

from chasebook.base.detmath import LOG_2PI
from chasebook.kernels.jitmath import dot2_lanes, dot2_rows4, exp, pairwise_sum, splat8, vexp, vlog
from chasebook.model.mesh import UNDERFLOW, Mesh, StackSearch

__all__ = ["KernelMesh", "kernel_mesh", "search_into", "ngnet_mesh_search_numba", "MATH_DIGEST"]

MATH_DIGEST = "7382658734481da24a5434e2fb019f2fcbcd541d6f898bdc4715cdeeb99c7d9a"
"""``source_digest("base.detmath", "kernels.jitmath")`` this module was compiled against (see
:mod:`chasebook.kernels.jitmath`: numba's cache does not track other modules)"""

_TRUNC = 1e-300
"""Walks along an axis stop once the factor is below this (the remaining factors are zero)."""

@njit(cache=True, error_model="numpy")
def _state_exponent(state_x, centres, alphas, c, sq, lga, mbuf, ebuf):
    """c_i of ``argmax._state_exponent`` for one network, in the same operations (sq, lga,
    mbuf, ebuf: scratch buffers of at least N - 2, M, M, M elements)."""
    m = centres.shape[0]
    n_in = centres.shape[1]
    ns = state_x.shape[0]
    half_n = 0.5 * n_in
    vlog(alphas, lga, mbuf, ebuf, m)
    for i in range(m):
        for d in range(ns):
            diff = state_x[d] - centres[i, d]
            sq[d] = diff * diff
        s = pairwise_sum(sq, 0, ns)
        c[i] = half_n * (lga[i] - LOG_2PI) - (0.5 * alphas[i]) * s

@njit(cache=True, error_model="numpy")
def _walk_x(out, outw, w, j0, amp, rho, sig, q2, n, m):
    """out[j, i] = amp_i exp(l_i(j) - l_i(j0_i)) along x by the outward recurrence, and
    outw = out * w.

    From the grid point j0_i nearest the peak, upward ``e <- e r, r <- r q2`` starting from
    r = rho_i, downward likewise from r = sig_i; all ratios are <= 1.  Factors below 1e-300
    are set to zero (so are the later ones of the walk: they are smaller still).
    """
    for i in range(m):
        a = amp[i]
        jj = j0[i]
        q = q2[i]
        wi = w[i]
        out[jj, i] = a
        outw[jj, i] = a * wi
        e = a
        r = rho[i]
        for j in range(jj + 1, n):
            e *= r
            r *= q
            e = e if e >= _TRUNC else 0.0
            out[j, i] = e
            outw[j, i] = e * wi
        e = a
        r = sig[i]
        for j in range(jj - 1, -1, -1):
            e *= r
            r *= q
            e = e if e >= _TRUNC else 0.0
            out[j, i] = e
            outw[j, i] = e * wi

@njit(cache=True, error_model="numpy")
def _walk_y(out, k0, rho, sig, q2, n, m):
    """As :func:`_walk_x` along y, with peak value 1 and no weights."""
    for i in range(m):
        kk = k0[i]
        q = q2[i]
        out[kk, i] = 1.0
        e = 1.0
        r = rho[i]
        for k in range(kk + 1, n):
            e *= r
            r *= q
            e = e if e >= _TRUNC else 0.0
            out[k, i] = e
        e = 1.0
        r = sig[i]
        for k in range(kk - 1, -1, -1):
            e *= r
            r *= q
            e = e if e >= _TRUNC else 0.0
            out[k, i] = e

_V8 = ir.VectorType(ir.DoubleType(), 8)


@intrinsic
def _walks8(typingctx, out, outw, w, j0, amp, rho, sig, q2):
    """:func:`_walk_x` for eight units at a time, as ``<8 x double>`` operations without
    fast-math flags: the same multiplications, comparisons and selections on each unit's
    values, so every factor has the bits of the per-unit walk.

    The units are padded to ``mp``, a multiple of 8 (the row length of ``out``); w, j0 (the peak
    rows as float64, so that every comparison is a vector comparison of doubles), amp, rho, sig
    and q2 must hold at least ``mp`` entries.  For each block of eight units, a pass upward
    over all rows steps the units whose peak row lies below (``j > j0``) and writes every row;
    a pass downward steps the units whose peak row lies above (``j < j0``) and keeps the upward
    value elsewhere, then writes ``outw = out * w`` (with ``outw`` and ``w`` None, as for the
    y walk, nothing weighted is computed).  Unlike the per-unit walks the loops have fixed
    lengths, so they carry no unpredictable branch."""
    weighted = not (isinstance(outw, types.NoneType) and isinstance(w, types.NoneType))
    arrays = (out, outw, w, j0, amp, rho, sig, q2) if weighted else (out, j0, amp, rho, sig, q2)
    if not (all(isinstance(a, types.Array) and a.layout == "C" and a.dtype == types.float64
                for a in arrays) and out.ndim == 2 and (not weighted or outw.ndim == 2)):
        return None
    sig_ = types.void(out, outw, w, j0, amp, rho, sig, q2)

    def codegen(context, builder, signature, args):
        a_out, a_outw, a_w, a_j0, a_amp, a_rho, a_sig, a_q2 = (
            context.make_array(t)(context, builder, value=v)
            if isinstance(t, types.Array) else None for t, v in zip(signature.args, args))
        n, mp = cgutils.unpack_tuple(builder, a_out.shape, 2)
        eight = ir.Constant(mp.type, 8)
        zero = ir.Constant(_V8, [0.0] * 8)
        trunc = ir.Constant(_V8, [_TRUNC] * 8)
        e_acc = cgutils.alloca_once(builder, _V8)
        r_acc = cgutils.alloca_once(builder, _V8)

        def ptr(arr, off, vtype=_V8):
            return builder.bitcast(builder.gep(arr.data, [off]), vtype.as_pointer())

        def load(arr, off, vtype=_V8):
            return builder.load(ptr(arr, off, vtype), align=8)

        def step(jv, cmp, jj, q):
            """one step of the walk for the lanes where ``jv cmp jj``; returns the value"""
            moving = builder.fcmp_ordered(cmp, jv, jj)
            e = builder.load(e_acc)
            r = builder.load(r_acc)
            en = builder.fmul(e, r)
            en = builder.select(builder.fcmp_ordered(">=", en, trunc), en, zero)
            value = builder.select(moving, en, e)
            builder.store(value, e_acc)
            builder.store(builder.select(moving, builder.fmul(r, q), r), r_acc)
            return moving, value

        with cgutils.for_range(builder, builder.udiv(mp, eight)) as block:
            off = builder.mul(block.index, eight)
            a = load(a_amp, off)
            q = load(a_q2, off)
            jj = load(a_j0, off)
            wv = load(a_w, off) if weighted else None
            builder.store(a, e_acc)
            builder.store(load(a_rho, off), r_acc)
            with cgutils.for_range(builder, n) as row:             # upward
                j = row.index
                _, value = step(splat8(builder, builder.sitofp(j, ir.DoubleType()), _V8), ">",
                                jj, q)
                builder.store(value, ptr(a_out, builder.add(builder.mul(j, mp), off)), align=8)
            builder.store(a, e_acc)
            builder.store(load(a_sig, off), r_acc)
            with cgutils.for_range(builder, n) as row:             # downward
                j = builder.sub(builder.sub(n, ir.Constant(n.type, 1)), row.index)
                moving, value = step(splat8(builder, builder.sitofp(j, ir.DoubleType()), _V8),
                                     "<", jj, q)
                at = builder.add(builder.mul(j, mp), off)
                value = builder.select(moving, value, load(a_out, at))
                builder.store(value, ptr(a_out, at), align=8)
                if weighted:
                    builder.store(builder.fmul(value, wv), ptr(a_outw, at), align=8)
        return context.get_dummy_value()

    return sig_, codegen


@njit(cache=True, error_model="numpy")
def walks8(out, outw, w, j0, amp, rho, sig, q2):
    """The x walk of all (padded) units: ``_walk_x`` bit for bit, eight units at a time (the
    y walk is the same with amp = 1, and outw and w None)."""
    _walks8(out, outw, w, j0, amp, rho, sig, q2)

@njit(cache=True, error_model="numpy")
def _direct_level(c, centres, alphas, weights, xs, ys, valid, q, lg):
    """Log-domain Q on the valid points of the grid (port of the NumPy search's fallback)."""
    n = xs.shape[0]
    m = centres.shape[0]
    nx = centres.shape[1] - 2
    ny = nx + 1
    for j in range(n):
        for k in range(n):
            if not valid[j, k]:
                continue
            top = -np.inf
            for i in range(m):
                dx = xs[j] - centres[i, nx]
                dy = ys[k] - centres[i, ny]
                v = c[i] - (0.5 * alphas[i]) * (dx * dx + dy * dy)
                lg[i] = v
                if v > top:
                    top = v
            num = 0.0
            den = 0.0
            for i in range(m):
                e = exp(lg[i] - top)
                num += e * weights[i]
                den += e
            q[j, k] = num / den

@njit(cache=True, error_model="numpy")
def _search_range(lo, hi, state_x, centres, alphas, weights, offsets, radii, inside, mm2,
                  path, info):
    """The whole search for networks lo..hi-1 (one set of scratch arrays).

    Writes path[l, p] (centre of circle l; path[-1] is the action), info[0, p] (the value)
    and info[1, p] (how many levels fell back to the log domain).
    """
    n = offsets.shape[0]
    m = centres.shape[1]
    nx = centres.shape[2] - 2
    ny = nx + 1
    top = n - 1.0
    c = np.empty(m)
    ha = np.empty(m)
    mux = np.empty(m)
    muy = np.empty(m)
    xs = np.empty(n)
    ys = np.empty(n)
    valid = np.empty((n, n), dtype=np.bool_)
    q = np.empty((n, n))
    mp = (m + 7) // 8 * 8      # units padded to whole blocks of eight for the walks
    xf = np.zeros((n, mp))     # x factor times the unit's peak value on the grid, row j
    xwf = np.zeros((n, mp))    # the same times w_i
    yf = np.zeros((n, mp))     # y factor (1 at the peak), row k
    wpad = np.zeros(mp)
    ones = np.ones(mp)
    j0 = np.zeros(mp)          # peak rows, as float64 for the vector comparisons
    k0 = np.zeros(mp)
    dx0 = np.empty(m)
    dy0 = np.empty(m)
    lx0 = np.empty(m)
    args = np.zeros(6 * mp)    # exponents: peak, q2, up/down ratio x, up/down ratio y
    ex = np.empty(6 * mp)
    tbuf = np.empty(6 * mp)
    s1buf = np.empty(6 * mp)
    s2buf = np.empty(6 * mp)
    lg = np.empty(m)
    ks = np.empty(n, dtype=np.int64)
    sqs = np.empty(centres.shape[2])
    lga = np.empty(m)
    mbuf = np.empty(m)
    ebuf = np.empty(m)
    for p in range(lo, hi):
        cen = centres[p]
        alp = alphas[p]
        wts = weights[p]
        _state_exponent(state_x[p], cen, alp, c, sqs, lga, mbuf, ebuf)
        for i in range(m):
            ha[i] = 0.5 * alp[i]
            mux[i] = cen[i, nx]
            muy[i] = cen[i, ny]
            wpad[i] = wts[i]
        cx = 0.0
        cy = 0.0
        path[0, p, 0] = cx
        path[0, p, 1] = cy
        best = -np.inf
        info[1, p] = 0.0
        for level in range(radii.shape[0]):
            r = radii[level]
            for j in range(n):
                xs[j] = cx + r * offsets[j]
                ys[j] = cy + r * offsets[j]
            for j in range(n):
                xj2 = xs[j] * xs[j]
                for k in range(n):
                    valid[j, k] = inside[j, k] and (xj2 + ys[k] * ys[k] <= mm2)
            h = 2.0 * r / (n - 1)
            inv_h = 1.0 / h
            # grid point nearest each unit's peak; shift = largest x exponent (as numpy)
            shift = -np.inf
            x0 = xs[0]
            y0 = ys[0]
            for i in range(m):
                t = (mux[i] - x0) * inv_h + 0.5
                t = t if t > 0.0 else 0.0          # also maps NaN to 0
                jj = int(t if t < top else top)
                t = (muy[i] - y0) * inv_h + 0.5
                t = t if t > 0.0 else 0.0
                kk = int(t if t < top else top)
                j0[i] = jj
                k0[i] = kk
                d = xs[jj] - mux[i]
                dx0[i] = d
                dy0[i] = ys[kk] - muy[i]
                v = c[i] - ha[i] * (d * d)
                lx0[i] = v
                shift = v if v > shift else shift
            # six exponents per unit (all <= 0), one vectorised exp
            for i in range(m):
                a_i = ha[i]
                dx = dx0[i]
                dy = dy0[i]
                args[i] = (lx0[i] - shift) - a_i * (dy * dy)
                args[mp + i] = -2.0 * a_i * (h * h)
                u = -a_i * h * (2.0 * dx + h)
                args[2 * mp + i] = u if u < 0.0 else 0.0
                u = -a_i * h * (h - 2.0 * dx)
                args[3 * mp + i] = u if u < 0.0 else 0.0
                u = -a_i * h * (2.0 * dy + h)
                args[4 * mp + i] = u if u < 0.0 else 0.0
                u = -a_i * h * (h - 2.0 * dy)
                args[5 * mp + i] = u if u < 0.0 else 0.0
            vexp(args, ex, tbuf, s1buf, s2buf, 6 * mp)
            q2 = ex[mp:2 * mp]
            walks8(xf, xwf, wpad, j0, ex[:mp], ex[2 * mp:3 * mp], ex[3 * mp:4 * mp], q2)
            walks8(yf, None, None, k0, ones, ex[4 * mp:5 * mp], ex[5 * mp:], q2)
            low = False
            for j in range(n):
                nv = 0                       # the valid points of row j, four at a time
                for k in range(n):
                    if valid[j, k]:
                        ks[nv] = k
                        nv += 1
                xwj = xwf[j]
                xj = xf[j]
                g = 0
                while g + 4 <= nv:
                    ka = ks[g]
                    kb = ks[g + 1]
                    kc = ks[g + 2]
                    kd = ks[g + 3]
                    na, da, nb, db, nc, dc, nd, dd = dot2_rows4(xwj, xj, yf, ka, kb, kc, kd, m)
                    if da < UNDERFLOW or db < UNDERFLOW or dc < UNDERFLOW or dd < UNDERFLOW:
                        low = True
                    q[j, ka] = na / da
                    q[j, kb] = nb / db
                    q[j, kc] = nc / dc
                    q[j, kd] = nd / dd
                    g += 4
                for g in range(g, nv):
                    k = ks[g]
                    num, den = dot2_lanes(xwj, xj, yf[k], m)
                    if den < UNDERFLOW:
                        low = True
                    q[j, k] = num / den
            if low:
                info[1, p] += 1.0
                _direct_level(c, cen, alp, wts, xs, ys, valid, q, lg)
            # first maximum in row-major order, invalid points as -inf (np.argmax)
            bi = 0
            bk = 0
            best = q[0, 0] if valid[0, 0] else -np.inf
            if not np.isnan(best):
                done = False
                for j in range(n):
                    for k in range(n):
                        if (j == 0 and k == 0) or not valid[j, k]:
                            continue
                        v = q[j, k]
                        if np.isnan(v):
                            bi = j
                            bk = k
                            best = v
                            done = True
                            break
                        if v > best:
                            best = v
                            bi = j
                            bk = k
                    if done:
                        break
            cx = xs[bi]
            cy = ys[bk]
            path[level + 1, p, 0] = cx
            path[level + 1, p, 1] = cy
        info[0, p] = best

@njit(cache=True, error_model="numpy")
def _search_serial(state_x, centres, alphas, weights, offsets, radii, inside, mm2, path,
                   info):
    _search_range(0, state_x.shape[0], state_x, centres, alphas, weights, offsets, radii,
                  inside, mm2, path, info)


class KernelMesh(NamedTuple):
    """A :class:`~chasebook.model.mesh.Mesh` as the kernel takes it."""

    offsets: np.ndarray
    """mesh offsets in [-1, 1], (n,) float64"""
    radii: np.ndarray
    """radii of the circles, (levels,) float64"""
    inside: np.ndarray
    """mesh points inside the unit circle, (n, n) bool"""
    max_move_sq: float
    """max_move * max_move"""


_MESHES: dict = {}
"""id(mesh) -> (mesh, KernelMesh) (the mesh is kept so that its id stays valid)"""


def kernel_mesh(mesh: Mesh) -> KernelMesh:
    """The arrays of ``mesh`` as the kernel takes them (built once per mesh, then reused)."""
    entry = _MESHES.get(id(mesh))
    if entry is None or entry[0] is not mesh:
        if len(_MESHES) > 64:
            _MESHES.clear()
        entry = (mesh, KernelMesh(np.ascontiguousarray(mesh.offsets, dtype=np.float64),
                                  np.asarray(mesh.radii, dtype=np.float64),
                                  np.ascontiguousarray(mesh.inside, dtype=np.bool_),
                                  mesh.max_move * mesh.max_move))
        _MESHES[id(mesh)] = entry
    return entry[1]


def search_into(state_x, centres, alphas, weights, kmesh: KernelMesh, path, info) -> None:
    """The search of P networks into caller-owned buffers, without checks (the engine's call).

    All arrays must be C-contiguous float64: ``state_x`` (P, N - 2), ``centres`` (P, M, N),
    ``alphas`` and ``weights`` (P, M); writes ``path`` (levels + 1, P, 2), the circle centres with
    the actions in ``path[-1]``, and ``info`` (2, P): the values and how many levels were redone
    in the log domain.  :func:`ngnet_mesh_search_numba` is the checked call.
    """
    _search_serial(state_x, centres, alphas, weights, kmesh.offsets, kmesh.radii, kmesh.inside,
                   kmesh.max_move_sq, path, info)


def _as_f64(a) -> np.ndarray:
    if type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=np.float64)


def ngnet_mesh_search_numba(state_x: np.ndarray, centres: np.ndarray, alphas: np.ndarray,
                            weights: np.ndarray, mesh: Mesh) -> StackSearch:
    """Compiled :func:`chasebook.learner.argmax.ngnet_mesh_search_numpy`: the same arguments
    (weights may also be (P, M, 1); any dtype and layout is converted to C-contiguous float64) and
    a
    :class:`~chasebook.model.mesh.StackSearch` of the same shapes.

    The actions are bitwise the NumPy version's except between candidates whose values are tied
    to rounding; the values agree within ~1e-13 relative (see the module notes).

    References
    ----------
    §3.3 of Tamakoshi & Ishii (2002) (the search); eqs. 2-3 (the NGnet).
    """
    state_x = _as_f64(state_x)
    centres = _as_f64(centres)
    alphas = _as_f64(alphas)
    weights = _as_f64(weights)
    if weights.ndim == 3 and weights.shape[-1] == 1:
        weights = np.ascontiguousarray(weights[..., 0])
    if centres.ndim != 3 or centres.shape[2] < 2:
        raise ValueError(f"centres must have shape (P, M, N) with N >= 2, got {centres.shape}")
    p, m, n_in = centres.shape
    if state_x.shape != (p, n_in - 2):
        raise ValueError(f"state_x must have shape ({p}, {n_in - 2}), got {state_x.shape}")
    if alphas.shape != (p, m) or weights.shape != (p, m):
        raise ValueError(f"alphas and weights must have shape ({p}, {m}), got {alphas.shape} "
                         f"and {weights.shape}")
    kmesh = kernel_mesh(mesh)
    path = np.empty((kmesh.radii.shape[0] + 1, p, 2))
    info = np.empty((2, p))
    if p:
        search_into(state_x, centres, alphas, weights, kmesh, path, info)
    return StackSearch(path[-1].copy(), info[0], list(path))
