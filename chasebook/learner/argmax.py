"""Choosing a continuous action: the coarse-to-fine mesh search of §3.3 of Tamakoshi & Ishii
(2002).

Starting from a_0 = (0, 0), a circle of radius I_0 (= 0.95) is covered by a mesh; Q is evaluated
on the mesh points inside the circle and the best point becomes the centre a_1 of the next,
smaller circle of radius I_1 = shrink * I_0, and so on for a fixed number of levels.  Only points
with |a| <= max_move are ever candidates, so the result always satisfies the action constraint.

Two implementations share one mesh (:class:`chasebook.model.mesh.Mesh`, re-exported here):

* :func:`mesh_search` takes any vectorised function ``f(actions) -> values``; it is the readable
  reference, and works for test functions and for any Q;
* :func:`ngnet_mesh_search` is the fast path for an NGnet Q-function and a whole stack of
  networks at once.  Each Gaussian factorises over its input dimensions, so for a square mesh
  ``(x_j, y_k)`` the unnormalised sums over units are two small matrix products
  ``sum_i X_ij w_i Y_ik`` and ``sum_i X_ij Y_ik`` with ``X_ij = exp(c_i - alpha_i (x_j -
  mu_ix)^2/2)`` and ``Y_ik = exp(-alpha_i (y_k - mu_iy)^2 / 2)``; the state part ``c_i`` of the
  exponent is shared by every candidate.  That costs 2n exponentials per unit and level instead of
  n^2, in float64.

:func:`brute_force_argmax` evaluates a dense mesh over the whole disc for comparison.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from chasebook.base import detmath
from chasebook.base.backends import check_backend, search_backend
from chasebook.model.mesh import UNDERFLOW, Mesh, StackSearch, disc_grid
from chasebook.model.ngnet import log_gaussian_exponent, log_gaussians

__all__ = [
    "Mesh",
    "SearchResult",
    "StackSearch",
    "mesh_search",
    "ngnet_mesh_search",
    "ngnet_mesh_search_numpy",
    "brute_force_argmax",
    "disc_grid",
    "state_exponents",
    "level_values",
]


@dataclass
class SearchResult:
    """Outcome of a mesh search for one function (or one network of a stack)."""

    action: np.ndarray
    """the action a_n found, shape (..., 2)"""
    value: np.ndarray
    """f(a_n), shape (...)"""
    path: list[np.ndarray] = field(default_factory=list)
    """centres a_0, a_1, ..., a_n of the successive circles (each (..., 2))"""
    evaluations: int = 0
    """number of function evaluations (valid candidates) made"""


# ---------------------------------------------------------------------------- generic search
def mesh_search(f, mesh: Mesh | None = None) -> SearchResult:
    """Coarse-to-fine search of §3.3 for a vectorised function on the action disc.

    Parameters
    ----------
    f : callable
        ``f(actions)`` with ``actions`` of shape (K, 2) returns K values.
    mesh : Mesh, optional
        Mesh and radii; the default is :class:`Mesh`'s (9 points, I_0 = 0.95, shrink 0.25, four
        levels).

    Returns
    -------
    SearchResult
        ``action`` maximises f over the last circle's candidates; ties go to the first mesh point
        in row-major (x, then y) order.
    """
    mesh = Mesh() if mesh is None else mesh
    centre = np.zeros(2)
    path = [centre.copy()]
    best_value = -np.inf
    evaluations = 0
    for level in range(len(mesh.radii)):
        xs, ys, valid = mesh.level_points(centre, level)
        grid = np.stack(np.broadcast_arrays(xs[:, None], ys[None, :]), axis=-1)  # (n, n, 2)
        cand = grid[valid]
        if cand.shape[0] == 0:
            raise ValueError(f"search level {level} has no candidate inside both its circle and "
                             f"|a| <= {mesh.max_move}: check the mesh radii")
        values = np.asarray(f(cand), dtype=float).reshape(-1)
        if values.shape != (cand.shape[0],):
            raise ValueError(f"f must return one value per action: expected {cand.shape[0]}, "
                             f"got {values.shape}")
        evaluations += cand.shape[0]
        k = int(np.argmax(values))
        centre = cand[k].copy()
        best_value = float(values[k])
        path.append(centre.copy())
    return SearchResult(action=centre, value=np.float64(best_value), path=path,
                        evaluations=evaluations)


def brute_force_argmax(f, resolution: int = 201, max_move: float = 1.0) -> SearchResult:
    """Evaluate ``f`` on a dense square grid over the whole disc |a| <= max_move; return the
    best."""
    pts = disc_grid(resolution, max_move)
    values = np.asarray(f(pts), dtype=float).reshape(-1)
    k = int(np.argmax(values))
    return SearchResult(action=pts[k].copy(), value=np.float64(values[k]),
                        path=[pts[k].copy()], evaluations=pts.shape[0])


# ------------------------------------------------------------------------- fast NGnet search
def state_exponents(state_x, centres, alphas):
    """c_i = log of the normalisation of g_i plus the state part of its exponent: (P, M)."""
    n_state = state_x.shape[-1]
    diff = state_x[..., None, :] - centres[..., :n_state]
    sq = np.sum(diff * diff, axis=-1)
    return log_gaussian_exponent(sq, alphas, centres.shape[-1])


def level_values(c, centres, alphas, weights, xs, ys):
    """Numerator and denominator of Q on the (n x n) grid xs x ys, factorised: (P, n, n) each.

    Both carry the same per-network factor exp(-shift), which cancels in their ratio.
    """
    half_alpha = 0.5 * alphas                                          # (P, M)
    dx = xs[..., :, None] - centres[..., None, :, -2]                  # (P, n, M)
    dy = ys[..., None, :] - centres[..., :, -1, None]                  # (P, M, n)
    lx = c[..., None, :] - half_alpha[..., None, :] * (dx * dx)        # (P, n, M)
    shift = np.max(lx, axis=(-2, -1))                                  # (P,)
    ex = detmath.exp(lx - shift[..., None, None])                      # (P, n, M), <= 1
    ey = detmath.exp(-half_alpha[..., :, None] * (dy * dy))            # (P, M, n), <= 1
    # sum over the units written out (np.sum in NumPy's own order), not np.matmul: BLAS picks
    # its summation order by CPU, and the search's result must not depend on the machine
    ey_t = np.swapaxes(ey, -1, -2)[..., None, :, :]                    # (P, 1, n, M)
    num = np.sum((ex * weights[..., None, :])[..., :, None, :] * ey_t, axis=-1)   # (P, n, n)
    den = np.sum(ex[..., :, None, :] * ey_t, axis=-1)
    return num, den


def ngnet_mesh_search(state_x: np.ndarray, centres: np.ndarray, alphas: np.ndarray,
                      weights: np.ndarray, mesh: Mesh, *, backend: str | None = None
                      ) -> StackSearch:
    """The §3.3 search for a stack of NGnet Q-functions (dispatching to a backend).

    ``backend`` is ``"numpy"`` (:func:`ngnet_mesh_search_numpy`), ``"numba"`` (the compiled
    kernel of :mod:`chasebook.kernels.search`) or None for
    :func:`chasebook.base.backends.search_backend`.  Both take the same candidates and return the
    same actions except where Q is flat to rounding; their values agree to about 1e-13
    relative (tested).  See :func:`ngnet_mesh_search_numpy` for the parameters.
    """
    if check_backend(backend, search_backend) == "numba":
        # import cost: the compiled kernels load only on the numba backend
        from chasebook.kernels.search import ngnet_mesh_search_numba

        return ngnet_mesh_search_numba(state_x, centres, alphas, weights, mesh)
    return ngnet_mesh_search_numpy(state_x, centres, alphas, weights, mesh)


def ngnet_mesh_search_numpy(state_x: np.ndarray, centres: np.ndarray, alphas: np.ndarray,
                            weights: np.ndarray, mesh: Mesh) -> StackSearch:
    """The §3.3 search for a stack of NGnet Q-functions, Q(s, a) with a the last two inputs.

    Parameters
    ----------
    state_x : array (P, N - 2)
        The (scaled) state part of the input, one per network.
    centres, alphas : arrays (P, M, N), (P, M)
        NGnet parameters of the P networks.
    weights : array (P, M)
        Scalar output weights (D = 1).
    mesh : Mesh

    Returns
    -------
    StackSearch
        ``actions`` (P, 2), the greedy action of each network (|a| <= mesh.max_move);
        ``values`` (P,), Q(s, action) of each network; ``path``, the circle centres a_0, ...,
        a_n, each (P, 2).

    Notes
    -----
    Equal to :func:`mesh_search` applied to the directly evaluated NGnet: the same candidates
    and, up to rounding in the last bits (relative 1e-13 or better), the same values; where a
    factorised sum underflows (below :data:`chasebook.model.mesh.UNDERFLOW`) those networks are
    re-evaluated in the log domain.
    """
    p = state_x.shape[0]
    c = state_exponents(state_x, centres, alphas)
    centre = np.zeros((p, 2))
    path = [centre.copy()]
    values = np.full(p, -np.inf)
    n = mesh.points
    rows = np.arange(p)
    for level in range(len(mesh.radii)):
        xs, ys, valid = mesh.level_points(centre, level)
        num, den = level_values(c, centres, alphas, weights, xs, ys)
        low = valid & (den < UNDERFLOW)
        with np.errstate(divide="ignore", invalid="ignore"):
            q = num / den
        if low.any():
            for k in np.flatnonzero(low.any(axis=(-2, -1))):
                q[k] = _direct_grid(state_x[k], centres[k], alphas[k], weights[k], xs[k], ys[k])
        q = np.where(valid, q, -np.inf)
        if not valid.any(axis=(-2, -1)).all():
            raise ValueError(f"search level {level} has no candidate inside both its circle and "
                             f"|a| <= {mesh.max_move}: check the mesh radii")
        flat = np.argmax(q.reshape(p, n * n), axis=-1)
        ix, iy = np.divmod(flat, n)
        centre = np.stack([xs[rows, ix], ys[rows, iy]], axis=-1)
        values = q[rows, ix, iy]
        path.append(centre.copy())
    return StackSearch(centre, values, path)


def _direct_grid(state_x, centres, alphas, weights, xs, ys):
    """Log-domain Q on the grid xs x ys for one network (the underflow fallback)."""
    n = xs.shape[0]
    grid = np.stack(np.broadcast_arrays(xs[:, None], ys[None, :]), axis=-1).reshape(-1, 2)
    x = np.concatenate([np.broadcast_to(state_x, (grid.shape[0], state_x.shape[0])), grid],
                       axis=-1)
    lg = log_gaussians(x, centres, alphas)
    lg = lg - lg.max(axis=-1, keepdims=True)
    e = detmath.exp(lg)
    return (np.sum(e * weights, axis=-1) / e.sum(axis=-1)).reshape(n, n)
