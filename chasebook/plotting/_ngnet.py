"""Figures of the chapter *The normalized Gaussian network*.

Every function takes data (arrays) or an :class:`chasebook.model.ngnet.NGnet` and returns a
:class:`matplotlib.figure.Figure`.  None of them computes a result: the most they do is evaluate
a given network on a grid of inputs.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206 (eqs. 2-8).
"""

from __future__ import annotations

import itertools

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from chasebook.model.ngnet import NGnet
from chasebook.plotting._common import COLUMN_WIDTH, legible

__all__ = [
    "plot_units_1d",
    "plot_units_2d",
    "plot_gradient_check",
    "plot_regression",
    "plot_learning_curve",
    "plot_parameter_paths",
]

_UNIT_COLOURS = plt.get_cmap("tab10").colors


def _unit_colour(i: int):
    return _UNIT_COLOURS[i % len(_UNIT_COLOURS)]


def _as_net(net) -> NGnet:
    if not isinstance(net, NGnet):
        raise TypeError(f"expected an NGnet, got {type(net).__name__}")
    return net


# ------------------------------------------------------------------- units of an NGnet
@legible
def plot_units_1d(net: NGnet, x) -> Figure:
    """Raw Gaussians g_i(x) (eq. 3) above normalized units N_i(x) (eq. 2) of a 1-D network.

    Parameters
    ----------
    net : NGnet
        A network with ``input_dim == 1``.
    x : array_like (K,)
        Inputs at which the network is evaluated.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes sharing x: top one line per g_i and a dashed line for their sum; bottom one
        line per N_i.  Each unit's centre is marked on both.
    """
    net = _as_net(net)
    if net.input_dim != 1:
        raise ValueError(f"plot_units_1d needs a network with 1-D input, got {net.input_dim}")
    x = np.asarray(x, dtype=float).reshape(-1)
    g = np.exp(net.log_gaussians(x[:, None]))
    act = net.activations(x[:, None])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(COLUMN_WIDTH, 5.0), sharex=True)
    for i in range(net.n_units):
        c = _unit_colour(i)
        label = f"unit {i + 1}: $\\mu$ = {net.centres[i, 0]:.2g}, $\\sigma$ = {net.sigmas[i]:.2g}"
        top.plot(x, g[:, i], color=c, lw=1.6, label=label)
        bottom.plot(x, act[:, i], color=c, lw=1.6, label=f"unit {i + 1}")
        for ax in (top, bottom):
            ax.axvline(net.centres[i, 0], color=c, lw=0.6, ls=":")
    top.plot(x, g.sum(axis=1), color="0.3", ls="--", lw=1.2, label="$\\sum_k g_k(x)$")
    top.set_ylabel("$g_i(x)$, eq. 3")
    top.set_title("Gaussians")
    top.legend(fontsize=9, loc="upper right")
    bottom.set_ylabel("$N_i(x)$, eq. 2")
    bottom.set_title("Normalized units: a soft partition of the input ($\\sum_i N_i = 1$)")
    bottom.set_ylim(-0.03, 1.03)
    bottom.set_xlabel("input $x$")
    fig.tight_layout()
    return fig


@legible
def plot_units_2d(net: NGnet, extent=(-2.0, 2.0, -2.0, 2.0), resolution: int = 201) -> Figure:
    """Which normalized unit dominates where, and the network's output, for a 2-D input.

    Parameters
    ----------
    net : NGnet
        A network with ``input_dim == 2`` (only the first output is drawn).
    extent : (x0, x1, y0, y1)
        The rectangle drawn.
    resolution : int
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure
        Left: an image coloured by ``argmax_i N_i(x)`` and shaded by ``max_i N_i(x)``, with the
        contour ``N_i = 1/2`` of every unit and a circle of radius sigma_i at every centre.
        Right: ``y(x)`` (eq. 2) as an image with contours and a colour bar.
    """
    net = _as_net(net)
    if net.input_dim != 2:
        raise ValueError(f"plot_units_2d needs a network with 2-D input, got {net.input_dim}")
    if net.n_units > len(_UNIT_COLOURS):
        raise ValueError(f"plot_units_2d colours at most {len(_UNIT_COLOURS)} units")
    x0, x1, y0, y1 = extent
    gx, gy = np.meshgrid(np.linspace(x0, x1, resolution), np.linspace(y0, y1, resolution))
    pts = np.stack([gx, gy], axis=-1)
    act = net.activations(pts)                          # (R, R, M)
    y = net.predict(pts)[..., 0]
    winner = np.argmax(act, axis=-1)
    strength = np.max(act, axis=-1)
    rgb = np.array([_unit_colour(i) for i in range(net.n_units)])[winner]
    # fade towards white where no unit dominates (max N_i small)
    fade = ((strength - 1.0 / net.n_units) / (1.0 - 1.0 / net.n_units))[..., None]
    image = 1.0 - (1.0 - rgb) * (0.25 + 0.75 * np.clip(fade, 0.0, 1.0))

    fig, (left, right) = plt.subplots(1, 2, figsize=(COLUMN_WIDTH, 3.5))
    left.imshow(image, origin="lower", extent=extent, interpolation="nearest")
    for i in range(net.n_units):
        c = _unit_colour(i)
        left.contour(gx, gy, act[..., i], levels=[0.5], colors=[c], linewidths=1.4)
        left.add_patch(Circle(net.centres[i], net.sigmas[i], fill=False, ls=":", lw=1.0,
                              edgecolor="0.2"))
        left.plot(*net.centres[i], "o", color=c, mec="k", ms=6)
        left.annotate(str(i + 1), net.centres[i], xytext=(4, 4), textcoords="offset points",
                      fontsize=9)
    left.set_xlim(x0, x1)
    left.set_ylim(y0, y1)
    left.set_title("dominant unit $\\arg\\max_i N_i(x)$; lines: $N_i = 1/2$")
    left.set_xlabel("$x_1$")
    left.set_ylabel("$x_2$")
    left.set_aspect("equal")

    im = right.imshow(y, origin="lower", extent=extent, cmap="RdBu_r",
                      vmin=-np.max(np.abs(y)), vmax=np.max(np.abs(y)))
    right.contour(gx, gy, y, levels=9, colors="k", linewidths=0.6)
    right.plot(net.centres[:, 0], net.centres[:, 1], "o", color="w", mec="k", ms=5)
    for i in range(net.n_units):
        right.annotate(f"w={net.weights[i, 0]:.2g}", net.centres[i], xytext=(4, -11),
                       textcoords="offset points", fontsize=9)
    right.set_title("output $y(x) = \\sum_i N_i(x)\\, w_i$")
    right.set_xlabel("$x_1$")
    right.set_ylabel("$x_2$")
    right.set_aspect("equal")
    fig.colorbar(im, ax=right, shrink=0.85, label="$y$")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------ gradient check
@legible
def plot_gradient_check(panels: dict) -> Figure:
    """Analytic gradients against finite differences, one panel per model.

    Parameters
    ----------
    panels : dict of str to dict of str to (analytic, numeric)
        ``{panel title: {parameter group: (analytic array, finite-difference array)}}``.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per panel: a scatter of finite difference (y) against analytic value (x) per
        parameter group, and the diagonal y = x that a correct gradient lies on.
    """
    if not panels:
        raise ValueError("panels must name at least one model")
    width = min(COLUMN_WIDTH, 3.25 * len(panels))
    fig, axes = plt.subplots(1, len(panels), figsize=(width, 3.9),
                             squeeze=False)
    markers = itertools.cycle("os^Dv")
    for ax, (title, groups) in zip(axes[0], panels.items()):
        lim = 0.0
        for (name, (analytic, numeric)), marker in zip(groups.items(), markers):
            a = np.ravel(analytic)
            f = np.ravel(numeric)
            lim = max(lim, float(np.max(np.abs(a))), float(np.max(np.abs(f))))
            ax.plot(a, f, marker, ls="", ms=5, alpha=0.75, label=name)
        lim *= 1.08
        ax.plot([-lim, lim], [-lim, lim], color="0.4", lw=0.8, ls="--", label="$y = x$")
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("analytic gradient, eqs. 6-8")
        ax.set_ylabel("finite difference of $E$")
        ax.legend(fontsize=9)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------- the 1-D regression
@legible
def plot_regression(x, target, net_initial: NGnet, net_final: NGnet, samples=None) -> Figure:
    """A 1-D NGnet regression before and after training.

    Parameters
    ----------
    x : array_like (K,)
        Inputs at which the target and the networks are drawn.
    target : array_like (K,)
        The function being fitted, at ``x``.
    net_initial, net_final : NGnet
        The network before and after training (``input_dim == output_dim == 1``).
    samples : (array_like, array_like), optional
        Training samples ``(inputs, targets)`` to scatter.

    Returns
    -------
    matplotlib.figure.Figure
        Top: target, initial and final fit.  Bottom: the normalized units N_i of the initial
        (dashed) and final (solid) network, with centres marked.
    """
    for net in (net_initial, net_final):
        _as_net(net)
        if net.input_dim != 1 or net.output_dim != 1:
            raise ValueError("plot_regression needs networks with 1-D input and output")
    x = np.asarray(x, dtype=float).reshape(-1)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(COLUMN_WIDTH, 5.8), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 2]})
    if samples is not None:
        # drawn above the curves, so that the samples on the target line stay visible
        top.plot(np.ravel(samples[0]), np.ravel(samples[1]), "o", color="tab:blue", ms=3,
                 alpha=0.6, mew=0, label="training samples", zorder=4)
    top.plot(x, np.ravel(target), color="k", lw=1.2, label="target")
    top.plot(x, net_initial.predict(x[:, None])[:, 0], color="tab:gray", ls="--", lw=1.4,
             label="before training")
    top.plot(x, net_final.predict(x[:, None])[:, 0], color="tab:red", lw=1.6,
             label="after training")
    top.set_ylabel("$y(x)$")
    top.set_title("Fitting by gradient steps of eq. 5")
    top.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    before = net_initial.activations(x[:, None])
    after = net_final.activations(x[:, None])
    for i in range(net_final.n_units):
        c = _unit_colour(i)
        bottom.plot(x, before[:, i], color=c, lw=0.9, ls="--")
        bottom.plot(x, after[:, i], color=c, lw=1.5)
        bottom.plot(net_initial.centres[i, 0], 1.06, "v", color=c, ms=5, mfc="none",
                    clip_on=False)
        bottom.plot(net_final.centres[i, 0], 1.06, "v", color=c, ms=5, clip_on=False)
    bottom.set_ylim(0, 1.1)
    bottom.set_ylabel("$N_i(x)$")
    bottom.set_xlabel("input $x$")
    bottom.set_title("units before (dashed, open markers) and after (solid) training",
                     fontsize=10)
    fig.tight_layout()
    return fig


@legible
def plot_learning_curve(steps, errors, *, labels=None) -> Figure:
    """Error against gradient steps, on a log scale.

    Parameters
    ----------
    steps : array_like (T,)
        Number of gradient steps taken at each measurement.
    errors : array_like (T,) or (C, T)
        One curve, or C curves (e.g. for different learning coefficients).  Non-finite or
        non-positive values (a diverged run) are left out.
    labels : list of str, optional
        One per curve.

    Returns
    -------
    matplotlib.figure.Figure
        One axes with one line per curve (log y).
    """
    steps = np.asarray(steps, dtype=float)
    errors = np.atleast_2d(np.asarray(errors, dtype=float))
    if errors.shape[1] != steps.shape[0]:
        raise ValueError(f"errors must have {steps.shape[0]} columns, got {errors.shape}")
    if labels is not None and len(labels) != errors.shape[0]:
        raise ValueError(f"need {errors.shape[0]} labels, got {len(labels)}")
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 3.4))
    for k, curve in enumerate(errors):
        # a diverged run: leave its overflowed (inf) or nan points out of the log scale
        curve = np.where(np.isfinite(curve) & (curve > 0), curve, np.nan)
        ax.semilogy(steps, curve, lw=1.6,
                    label=None if labels is None else labels[k])
    shown = errors[np.isfinite(errors) & (errors > 0)]
    if shown.size:
        # a diverging run can reach 1e300: show it leaving, not the whole way
        start = errors[:, 0][np.isfinite(errors[:, 0]) & (errors[:, 0] > 0)]
        cap = 1e3 * (start.max() if start.size else shown.max())
        ax.set_ylim(0.5 * shown.min(), min(2.0 * shown.max(), cap))
    ax.set_xlabel("gradient steps (one random sample each)")
    ax.set_ylabel("mean $E$ on a test grid")
    ax.set_title("Learning curve")
    ax.grid(True, which="both", color="0.92")
    if labels is not None:
        ax.legend(fontsize=9)
    fig.tight_layout()
    return fig


@legible
def plot_parameter_paths(steps, centres, sigmas) -> Figure:
    """How the centres and widths of a 1-D network move during training.

    Parameters
    ----------
    steps : array_like (T,)
        Gradient steps taken at each snapshot.
    centres, sigmas : array_like (T, M)
        Centre mu_i and width sigma_i of every unit at every snapshot.

    Returns
    -------
    matplotlib.figure.Figure
        Left: each centre against steps, with a band of +- sigma_i.  Right: each sigma_i.
    """
    steps = np.asarray(steps, dtype=float)
    centres = np.asarray(centres, dtype=float)
    sigmas = np.asarray(sigmas, dtype=float)
    if centres.shape != sigmas.shape or centres.shape[0] != steps.shape[0]:
        raise ValueError(f"centres {centres.shape} and sigmas {sigmas.shape} must both be "
                         f"(T, M) with T = {steps.shape[0]}")
    fig, (left, right) = plt.subplots(1, 2, figsize=(COLUMN_WIDTH, 3.3))
    for i in range(centres.shape[1]):
        c = _unit_colour(i)
        left.plot(steps, centres[:, i], color=c, lw=1.5)
        left.fill_between(steps, centres[:, i] - sigmas[:, i], centres[:, i] + sigmas[:, i],
                          color=c, alpha=0.05)
        right.plot(steps, sigmas[:, i], color=c, lw=1.5)
    left.set_xlabel("gradient steps")
    left.set_ylabel("centre $\\mu_i$ (band: $\\pm\\sigma_i$)")
    left.set_title("centres (eq. 6)")
    right.set_xlabel("gradient steps")
    right.set_ylabel("$\\sigma_i = \\alpha_i^{-1/2}$")
    right.set_title("widths (eq. 7)")
    fig.tight_layout()
    return fig
