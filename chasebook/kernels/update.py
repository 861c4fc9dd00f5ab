"""Numba kernel for the Q-learning update of eq. 1 and eqs. 5-8 (default backend).

:func:`q_update` is predict at (s, a), the target of eq. 1, the blend, and one step of eq. 5
with the gradients of eqs. 6-8 (:func:`chasebook.model.ngnet.sgd_step`), for P networks, in place;
:func:`engine_update` is the same for the packed state of the batched engine.  The NumPy
functions stay the readable reference; these are tested against them.

Within rounding of the reference
--------------------------------
The kernel writes the reference's expressions in the reference's order, with the same
``log``/``exp`` (the package's own, :mod:`chasebook.base.detmath` and its compiled twin), but
computes Q(s, a) once where the reference computes it twice (``predict``, then again inside
``gradients``) and blends as ``Q + eta (T - Q)``; the parameters agree with the reference to
about 1e-15 relative (tested below 1e-12), the alpha-floor counts exactly.  No fast-math
flag is set and no function of the C library is called, so the result is the same on every
CPU.  Each network is computed by the same scalar code whatever P is and whichever other
networks share the call, so :class:`~chasebook.learner.qlearning.QAgent` (P = 1) and the engine
(P = 2B) get bitwise the same numbers.

Dispatch: :func:`chasebook.base.backends.step_backend`.  The kernels are compiled once and cached
(``cache=True``); the functions they take from :mod:`chasebook.kernels.jitmath` are tracked by
:data:`MATH_DIGEST`, since numba's cache would not notice a change there.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from chasebook.base.config import ChaseConfig
from chasebook.base.detmath import LOG_2PI
from chasebook.kernels.jitmath import pairwise_sum, vexp, vlog

__all__ = ["params", "q_update", "engine_update", "MATH_DIGEST"]

MATH_DIGEST = "7382658734481da24a5434e2fb019f2fcbcd541d6f898bdc4715cdeeb99c7d9a"
"""``source_digest("base.detmath", "kernels.jitmath")`` this module was compiled against (see
:mod:`chasebook.kernels.jitmath`: numba's cache does not track other modules)"""

# layout of the float64 parameter vector of :func:`params`
(_BETA, _RHO, _FLOOR, _LEARN_C, _LEARN_A, _N_PARAMS) = range(6)


def params(config: ChaseConfig) -> np.ndarray:
    """The learner's part of the configuration as the kernels take it (one float64 vector)."""
    p = np.zeros(_N_PARAMS)
    p[_BETA] = config.beta
    p[_RHO] = config.rho
    p[_FLOOR] = config.alpha_floor
    p[_LEARN_C] = bool(config.learn_centres)
    p[_LEARN_A] = bool(config.learn_alphas)
    return p


_jit = njit(cache=True, error_model="numpy")


@_jit
def _update_net(x, reward, next_value, final, eta, centres, alphas, weights, prm, diff, sq, act,
                tmp, scratch):
    """One Q-learning update of one network (centres (M, N), alphas (M,), weights (M, 1)) in place:
    predict at x, T (eq. 1), d = Q + eta (T - Q), one step of eq. 5 with eqs. 6-8 at the
    old parameters, alphas floored.  Returns (Q(s, a), T, units floored).  ``scratch`` is a
    (4, M) float64 buffer for the vectorised log and exp."""
    m = centres.shape[0]
    n_in = centres.shape[1]
    half_n = 0.5 * n_in
    top = -np.inf
    vlog(alphas, tmp, scratch[0], scratch[1], m)
    for i in range(m):
        s = 0.0
        for d in range(n_in):
            v = x[d] - centres[i, d]
            diff[i, d] = v
            s += v * v
        sq[i] = s
        lg = half_n * (tmp[i] - LOG_2PI) - (0.5 * alphas[i]) * s
        act[i] = lg
        if lg > top or lg != lg:        # np.max: NaN wins
            top = lg
    for i in range(m):
        tmp[i] = act[i] - top
    vexp(tmp, act, scratch[0], scratch[1], scratch[2], m)
    total = pairwise_sum(act, 0, m)
    for i in range(m):
        act[i] = act[i] / total
        tmp[i] = act[i] * weights[i, 0]
    y = pairwise_sum(tmp, 0, m)
    target = reward if final else reward + prm[_BETA] * next_value
    d_blend = y + eta * (target - y)
    err = y - d_blend
    rho = prm[_RHO]
    floor = prm[_FLOOR]
    learn_c = prm[_LEARN_C] != 0.0
    learn_a = prm[_LEARN_A] != 0.0
    floored = 0
    for i in range(m):
        n_i = act[i]
        s_i = (weights[i, 0] - y) * err
        if learn_c:
            coef = (alphas[i] * n_i) * s_i
            for d in range(n_in):
                centres[i, d] -= rho * (coef * diff[i, d])
        if learn_a:
            g_a = ((0.5 * n_i) * (sq[i] - n_in / alphas[i])) * (-s_i)
            alphas[i] -= rho * g_a
            if alphas[i] < floor:
                alphas[i] = floor
                floored += 1
        weights[i, 0] -= rho * (n_i * err)
    return y, target, floored

@_jit
def _q_update(x, rewards, next_value, terminated, eta, centres, alphas, weights, prm,
              q_out, target_out, floored_out):
    p_count, m, n_in = centres.shape
    diff = np.empty((m, n_in))
    sq = np.empty(m)
    act = np.empty(m)
    tmp = np.empty(m)
    scratch = np.empty((4, m))
    for p in range(p_count):
        q, tg, fl = _update_net(x[p], rewards[p], next_value[p], terminated[p], eta[p],
                                centres[p], alphas[p], weights[p], prm, diff, sq, act, tmp,
                                scratch)
        q_out[p] = q
        target_out[p] = tg
        floored_out[p] = fl

@_jit
def _engine_update(state, actions, reward, next_value, final, eta, centres, alphas,
                   weights, prm, td, hits):
    """The update of both chasers of every trial (networks 2k, 2k + 1 of trial k), with
    x = (state, action); adds |T - Q| (A, then B) to td and the floor hits to hits."""
    p_count, m, n_in = centres.shape
    ns = state.shape[1]
    diff = np.empty((m, n_in))
    sq = np.empty(m)
    act = np.empty(m)
    tmp = np.empty(m)
    scratch = np.empty((4, m))
    x = np.empty(n_in)
    for p in range(p_count):
        k = p // 2
        for d in range(ns):
            x[d] = state[p, d]
        for d in range(n_in - ns):
            x[ns + d] = actions[p, d]
        q, tg, fl = _update_net(x, reward[k], next_value[p], final[k], eta[k],
                                centres[p], alphas[p], weights[p], prm, diff, sq, act, tmp,
                                scratch)
        td[k] += abs(tg - q)
        hits[k] += fl


# ------------------------------------------------------------------------ Python entry points
def _c_f64(a) -> bool:
    return type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous


def q_update(x, rewards, next_value, terminated, eta, centres, alphas, weights,
             config: ChaseConfig):
    """Compiled update half of :func:`chasebook.learner.qlearning.q_learning_step` for P networks,
    in place: returns (Q(s, a), T, floored), each (P,).

    ``x`` (P, N), ``centres`` (P, M, N), ``alphas`` (P, M), ``weights`` (P, M, 1); ``rewards``,
    ``next_value``, ``terminated`` and ``eta`` broadcast to (P,).  Parameter arrays that are
    not C-contiguous float64 are updated through a contiguous copy.
    """
    p_count = centres.shape[0]
    xs = np.ascontiguousarray(x, dtype=np.float64)
    r = np.ascontiguousarray(np.broadcast_to(np.asarray(rewards, dtype=np.float64), (p_count,)))
    nv = np.ascontiguousarray(np.broadcast_to(np.asarray(next_value, dtype=np.float64),
                                              (p_count,)))
    term = np.ascontiguousarray(np.broadcast_to(np.asarray(terminated, dtype=np.bool_),
                                                (p_count,)))
    e = np.ascontiguousarray(np.broadcast_to(np.asarray(eta, dtype=np.float64), (p_count,)))
    work = [arr if _c_f64(arr) else np.ascontiguousarray(arr, dtype=np.float64)
            for arr in (centres, alphas, weights)]
    q = np.empty(p_count)
    target = np.empty(p_count)
    floored = np.empty(p_count, dtype=np.int64)
    _q_update(xs, r, nv, term, e, work[0], work[1], work[2], params(config), q, target, floored)
    for orig, new in zip((centres, alphas, weights), work):
        if new is not orig:
            orig[...] = new
    return q, target, floored


def engine_update(state, actions, reward, next_value, final, eta, centres, alphas, weights,
                  prm, td, hits) -> None:
    """The update of the 2b networks of b trials in place (networks 2k, 2k + 1 of trial k), with
    x = (state, action); adds |T - Q| (A, then B) to ``td`` and the floor hits to ``hits``.
    ``prm`` is :func:`params`; all arrays C-contiguous, no checks (the engine's call)."""
    _engine_update(state, actions, reward, next_value, final, eta, centres, alphas, weights,
                   prm, td, hits)
