"""The mesh of §3.3 of Tamakoshi & Ishii (2002): where the argmax search looks.

Starting from a_0 = (0, 0), a circle of radius I_0 (= 0.95) is covered by a square mesh; the best
mesh point becomes the centre a_1 of the next, smaller circle of radius I_1, and so on.  This
module holds only that geometry -- the mesh, its points at each level and the dense disc grid
used for comparisons -- so that every search (the readable one of :mod:`chasebook.learner.argmax`,
the compiled kernel of :mod:`chasebook.kernels.search`) takes its candidates from one definition.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from chasebook.base.checks import check_int

__all__ = ["Mesh", "LevelPoints", "StackSearch", "UNDERFLOW", "disc_grid"]

UNDERFLOW = 1e-250
"""Below this unnormalised sum over units the factorised evaluation of a search level is
redone in the log domain (both search backends use the same test)."""


class LevelPoints(NamedTuple):
    """The candidates of one search level: a square grid ``xs x ys`` and which points count."""

    xs: np.ndarray
    """x coordinates of the grid, (..., n)"""
    ys: np.ndarray
    """y coordinates of the grid, (..., n)"""
    valid: np.ndarray
    """(..., n, n): inside the level's circle and inside the action disc |a| <= max_move"""


@dataclass(frozen=True)
class Mesh:
    """The square mesh laid over every search circle and the radii of the circles.

    Parameters
    ----------
    points : int
        Points per axis (odd keeps the circle's centre a candidate).
    radii : tuple of float
        Radii I_0, I_1, ... of the successive circles.
    max_move : float
        Candidates must satisfy |a| <= max_move.
    """

    points: int = 9
    radii: tuple[float, ...] = (0.95, 0.2375, 0.059375, 0.01484375)
    max_move: float = 1.0
    offsets: np.ndarray = field(init=False, repr=False, compare=False)
    inside: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_int("mesh points", self.points, 3,
                  reason="with 2 points per axis no mesh point lies inside the circle")
        radii = tuple(float(r) for r in self.radii)
        if not radii or not all(np.isfinite(r) and r > 0 for r in radii):
            raise ValueError(f"radii must be a non-empty sequence of positive numbers, got "
                             f"{self.radii!r}")
        if not (np.isfinite(self.max_move) and self.max_move > 0):
            raise ValueError(f"max_move must be positive, got {self.max_move!r}")
        object.__setattr__(self, "radii", radii)
        g = np.linspace(-1.0, 1.0, int(self.points))
        object.__setattr__(self, "offsets", g)
        inside = (g[:, None] * g[:, None] + g[None, :] * g[None, :]) <= 1.0 + 1e-12
        object.__setattr__(self, "inside", inside)

    @classmethod
    def from_config(cls, config) -> "Mesh":
        """The mesh of a :class:`chasebook.ChaseConfig`."""
        return cls(points=config.mesh_points, radii=config.search_radii,
                   max_move=config.max_move)

    @property
    def candidates_per_level(self) -> int:
        """Mesh points inside one circle (before the |a| <= max_move test)."""
        return int(self.inside.sum())

    @property
    def candidates(self) -> int:
        """Candidate points over all levels (the count used for 'unit evaluations')."""
        return self.candidates_per_level * len(self.radii)

    def level_points(self, centre: np.ndarray, level: int) -> LevelPoints:
        """The grid of level ``level`` around ``centre`` (..., 2): coordinates (..., n) and the
        validity mask (..., n, n), inside the circle and inside the action disc."""
        r = self.radii[level]
        xs = centre[..., 0:1] + r * self.offsets
        ys = centre[..., 1:2] + r * self.offsets
        x2 = xs[..., :, None] * xs[..., :, None]
        y2 = ys[..., None, :] * ys[..., None, :]
        in_disc = (x2 + y2) <= self.max_move * self.max_move
        return LevelPoints(xs, ys, in_disc & self.inside)


def disc_grid(resolution: int, radius: float = 1.0) -> np.ndarray:
    """All points of a ``resolution x resolution`` square grid on [-radius, radius]^2 that lie
    in the closed disc, shape (K, 2)."""
    check_int("resolution", resolution, 2)
    g = np.linspace(-radius, radius, int(resolution))
    xx, yy = np.meshgrid(g, g, indexing="ij")
    pts = np.stack([xx.ravel(), yy.ravel()], axis=-1)
    return pts[np.sum(pts * pts, axis=-1) <= radius * radius + 1e-12]


class StackSearch(NamedTuple):
    """What a search of a stack of P networks returns (both backends)."""

    actions: np.ndarray
    """greedy action of each network, (P, 2), |a| <= max_move"""
    values: np.ndarray
    """Q(s, action) of each network, (P,)"""
    path: list
    """centres a_0, a_1, ..., a_n of the successive circles, each (P, 2); a_n = actions"""
