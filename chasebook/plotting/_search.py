"""The coarse-to-fine argmax search of §3.3 drawn: the mesh of each level on a heat map of Q,
the regret of the search against brute force and random search, and the gaps a fast-shrinking
mesh leaves.

The functions take a vectorised function ``f(actions (K, 2)) -> (K,)`` (e.g. a bound
``QAgent.q_values``), a :class:`chasebook.Mesh` and the
:class:`chasebook.learner.argmax.SearchResult`
that :func:`chasebook.mesh_search` returned; ``f`` is evaluated only to colour the background.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from matplotlib.patheffects import withStroke

from chasebook.plotting._common import COLUMN_WIDTH
from chasebook.plotting._common import fig_ax as _fig_ax
from chasebook.plotting._common import legible, panel_grid

__all__ = ["plot_q_disc", "plot_mesh_search", "plot_regret_curves", "plot_mesh_coverage"]


def _heat(ax, f, centre, half_width: float, max_move: float, resolution: int, cmap: str):
    """Heat map of f over the square window, blank outside the action disc; returns the image."""
    g0 = np.linspace(centre[0] - half_width, centre[0] + half_width, resolution)
    g1 = np.linspace(centre[1] - half_width, centre[1] + half_width, resolution)
    xx, yy = np.meshgrid(g0, g1, indexing="xy")                  # rows: y, columns: x
    pts = np.stack([xx.ravel(), yy.ravel()], axis=-1)
    inside = np.sum(pts ** 2, axis=-1) <= max_move ** 2
    values = np.full(pts.shape[0], np.nan)
    if inside.any():
        values[inside] = np.asarray(f(pts[inside]), dtype=float).reshape(-1)
    image = values.reshape(resolution, resolution)
    step0 = g0[1] - g0[0]
    step1 = g1[1] - g1[0]
    extent = (g0[0] - step0 / 2, g0[-1] + step0 / 2, g1[0] - step1 / 2, g1[-1] + step1 / 2)
    return ax.imshow(image, origin="lower", extent=extent, cmap=cmap, interpolation="nearest",
                     gid="q-heat")


@legible
def plot_q_disc(f, *, max_move: float = 1.0, resolution: int = 201, ax=None,
                cmap: str = "viridis", marks: Mapping | None = None,
                title: str | None = None, colorbar: bool = True) -> Figure:
    """Q over the whole action disc |a| <= max_move as a heat map.

    Parameters
    ----------
    f : callable
        ``f(actions (K, 2)) -> (K,)``.
    marks : mapping of str to array_like (2,), optional
        Labelled points to mark (e.g. the action a search found, the true maximum).
    """
    fig, ax = _fig_ax(ax, (4.4, 3.8))
    im = _heat(ax, f, (0.0, 0.0), 1.05 * max_move, max_move, resolution, cmap)
    ax.add_patch(Circle((0, 0), max_move, fill=False, color="k", lw=1, gid="action-disc"))
    markers = ["*", "P", "X", "D", "o"]
    colors = ["#d62728", "white", "#ff7f0e", "#17becf", "k"]
    for k, (label, point) in enumerate((marks or {}).items()):
        ax.plot(*np.asarray(point, dtype=float), markers[k % 5], ms=12, mec="k",
                mfc=colors[k % 5], ls="none", label=label, zorder=5)
    if marks:
        ax.legend(loc="lower left", fontsize=9, framealpha=0.85)
    ax.set_aspect("equal")
    ax.set_xlabel("$a_x$")
    ax.set_ylabel("$a_y$")
    if colorbar:
        fig.colorbar(im, ax=ax, shrink=0.85, label="$Q(s, a)$")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


@legible
def plot_mesh_search(f, mesh, result, *, resolution: int = 121, window: float = 1.35,
                     cmap: str = "viridis", true_max=None, ncols: int | None = None,
                     title: str | None = None) -> Figure:
    """The §3.3 search level by level: one panel per circle, zooming in.

    Panel ``n`` shows a heat map of ``f`` (its own colour scale) around the circle's centre
    ``a_n``, the circle of radius ``I_n``, the mesh points that are candidates (white dots),
    those dropped because they leave the action disc (grey crosses), the best candidate
    ``a_{n+1}`` (red star), the path ``a_0 -> a_1 -> ...`` so far (red) and, dashed, the
    window of the next panel.

    Parameters
    ----------
    f : callable
        The function the search maximised, ``f(actions (K, 2)) -> (K,)``.
    mesh : chasebook.Mesh
    result : chasebook.learner.argmax.SearchResult
        From ``mesh_search(f, mesh)``; its ``path`` has ``len(mesh.radii) + 1`` centres.
    resolution : int
        Heat-map pixels per side of each panel.
    window : float
        Half-width of panel ``n >= 1`` in units of ``I_n`` (panel 0 shows the whole disc).
    true_max : array_like (2,), optional
        Marked with a white plus in every panel that contains it.
    ncols : int, optional
        Panels per row (default: two, so that four levels make a 2 x 2 grid).
    """
    path = [np.asarray(c, dtype=float) for c in result.path]
    levels = len(mesh.radii)
    if len(path) != levels + 1:
        raise ValueError(f"result.path has {len(path)} centres; a search with {levels} levels "
                         f"has {levels + 1}")
    ncols = min(levels, 2) if ncols is None else int(ncols)
    nrows = math.ceil(levels / ncols)
    fig = Figure(figsize=(3.1 * ncols + 0.3, 3.0 * nrows + 0.6), layout="constrained")
    grid = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    for extra in grid[levels:]:
        fig.delaxes(extra)
    axes = grid[:levels]
    handles: dict = {}
    windows = [((0.0, 0.0), 1.05 * mesh.max_move)]
    windows += [(tuple(path[n]), window * mesh.radii[n]) for n in range(1, levels)]
    for n, ax in enumerate(axes):
        centre, half = windows[n]
        im = _heat(ax, f, centre, half, mesh.max_move, resolution, cmap)
        fig.colorbar(im, ax=ax, shrink=0.7, pad=0.02, format="%.4g")
        ax.add_patch(Circle((0, 0), mesh.max_move, fill=False, color="k", lw=1,
                            gid="action-disc"))
        ax.add_patch(Circle(tuple(path[n]), mesh.radii[n], fill=False, color="white", lw=1.2,
                            ls="--", gid="search-circle"))
        xs, ys, valid = mesh.level_points(path[n], n)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        dropped = mesh.inside & ~valid
        ax.plot(gx[valid], gy[valid], "o", ms=3.2, mfc="white", mec="k", mew=0.5, ls="none",
                gid="candidates", label="candidates")
        if dropped.any():
            ax.plot(gx[dropped], gy[dropped], "x", ms=3.5, color="0.55", ls="none",
                    gid="dropped", label="outside |a| <= 1")
        trail = np.array(path[:n + 2])
        ax.plot(trail[:, 0], trail[:, 1], "-", color="#d62728", lw=1.2, gid="path",
                label="path $a_0 \\to a_1 \\to \\dots$")
        ax.plot(*path[n], "o", ms=5, color="#d62728", gid="centre")
        ax.plot(*path[n + 1], "*", ms=13, mfc="#d62728", mec="k", mew=0.6, ls="none",
                gid="best", label=f"$a_{{{n + 1}}}$")
        ax.annotate(f"$a_{{{n + 1}}}$", path[n + 1], xytext=(5, 5), textcoords="offset points",
                    fontsize=9, color="white", path_effects=[withStroke(linewidth=2, foreground="k")])
        if true_max is not None:
            ax.plot(*np.asarray(true_max, dtype=float), "P", ms=9, mfc="white", mec="k",
                    ls="none", gid="true-max", label="true max")
        if n + 1 < levels:
            c_next, h_next = windows[n + 1]
            ax.add_patch(Rectangle((c_next[0] - h_next, c_next[1] - h_next), 2 * h_next,
                                   2 * h_next, fill=False, color="white", lw=1, ls=":",
                                   gid="next-window"))
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_aspect("equal")
        ax.set_xlabel("$a_x$")
        ax.set_ylabel("$a_y$")
        ax.tick_params(labelsize=9)
        ax.set_title(f"level {n}: $I_{n}$ = {mesh.radii[n]:.3g}, {int(valid.sum())} points",
                     fontsize=9)
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label.startswith("$a_"):
                label = "best point $a_{n+1}$"
            handles.setdefault(label, handle)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center",
               ncol=min(len(handles), 3), fontsize=9, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


@legible
def plot_regret_curves(curves: Mapping, *, floor: float = 1e-9, success: float = 1e-3,
                       title: str | None = None) -> Figure:
    """Regret of an argmax method against its number of Q evaluations, over many Q-functions.

    Parameters
    ----------
    curves : mapping of str to (evaluations, regret)
        ``evaluations`` (k,) or (k, n) and ``regret`` (k, n): k settings of the method, each
        run on the same n functions.  A curve with k = 1 is drawn as a single marker.
    floor : float
        Regrets below this (exact hits) are drawn at ``floor`` on the log axis.
    success : float
        Right panel: fraction of functions with regret <= ``success``.

    Returns
    -------
    Figure with two axes: left, the median regret (line) and the interquartile range (band)
    on log-log axes; right, the fraction of functions solved to within ``success``.
    """
    fig = Figure(figsize=(COLUMN_WIDTH, 6.6), layout="constrained")   # stacked: column width
    ax, ax_ok = fig.subplots(2, 1, sharex=True)
    markers = "osD^vP*X"
    for k, (label, (evals, regret)) in enumerate(curves.items()):
        evals = np.asarray(evals, dtype=float)
        regret = np.atleast_2d(np.asarray(regret, dtype=float))
        if evals.ndim == 2:
            evals = evals.mean(axis=1)
        evals = np.atleast_1d(evals)
        if evals.shape[0] != regret.shape[0]:
            raise ValueError(f"curve {label!r}: {evals.shape[0]} evaluation counts for "
                             f"{regret.shape[0]} rows of regret")
        clipped = np.maximum(regret, floor)
        q25, med, q75 = np.percentile(clipped, [25, 50, 75], axis=1)
        color = f"C{k}"
        style = dict(color=color, marker=markers[k % len(markers)], label=label)
        if evals.size == 1:
            ax.errorbar(evals, med, yerr=[med - q25, q75 - med], ls="none", ms=9, capsize=3,
                        mec="k", **style)
            ax_ok.plot(evals, np.mean(regret <= success, axis=1), ls="none", ms=9, mec="k",
                       **style)
        else:
            ax.plot(evals, med, lw=1.8, ms=5, **style)
            ax.fill_between(evals, q25, q75, color=color, alpha=0.15, lw=0)
            ax_ok.plot(evals, np.mean(regret <= success, axis=1), lw=1.8, ms=5, **style)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylabel("regret (fraction of Q's range)")
    ax.set_title("median regret and interquartile range", fontsize=10)
    ax.axhline(floor, color="0.6", lw=0.8, ls=":")
    ax_ok.set_xscale("log")
    ax_ok.set_ylim(-0.02, 1.02)
    ax_ok.set_xlabel("Q evaluations per search")
    ax_ok.set_ylabel(f"fraction with regret <= {success:g}")
    ax_ok.set_title("how often the global maximum is found", fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=9,
               frameon=False)                     # under both panels, off the data
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


@legible
def plot_mesh_coverage(meshes: Mapping, *, title: str | None = None) -> Figure:
    """What the levels after the first can still reach: one panel per mesh.

    From a first-level candidate ``a_1``, the later circles can move the answer by at most
    ``I_1 + I_2 + ... + I_{n-1}``; each first-level candidate is drawn with the disc of that
    radius around it.  Where these discs leave gaps, no search with this mesh can ever end.

    Parameters
    ----------
    meshes : mapping of str to chasebook.Mesh
    """
    fig, axes = panel_grid(len(meshes), 3.5)
    for ax, (label, mesh) in zip(axes, meshes.items()):
        xs, ys, valid = mesh.level_points(np.zeros(2), 0)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        points = np.stack([gx[valid], gy[valid]], axis=-1)
        reach = float(sum(mesh.radii[1:]))
        rim = Circle((0, 0), mesh.max_move, fill=False, color="k", lw=1, gid="action-disc")
        ax.add_patch(rim)
        if reach > 0:
            discs = PatchCollection([Circle(tuple(p), reach) for p in points],
                                    facecolor="C0", edgecolor="C0", alpha=0.3, lw=0.5,
                                    gid="reach")
            ax.add_collection(discs)
            discs.set_clip_path(rim)          # only actions with |a| <= max_move count
        ax.plot(points[:, 0], points[:, 1], "k.", ms=3, gid="candidates")
        ax.set_xlim(-1.08 * mesh.max_move, 1.08 * mesh.max_move)
        ax.set_ylim(-1.08 * mesh.max_move, 1.08 * mesh.max_move)
        ax.set_aspect("equal")
        ax.set_xlabel("$a_x$")
        ax.set_ylabel("$a_y$")
        shrink = mesh.radii[1] / mesh.radii[0] if len(mesh.radii) > 1 else math.nan
        ax.set_title(f"{label}: shrink {shrink:.3g}\nreach $I_1 + I_2 + \\dots$ = {reach:.3g}",
                     fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
