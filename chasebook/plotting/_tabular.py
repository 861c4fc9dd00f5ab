"""Figures of the chapter *Q-learning: from a table to a function*: the discrete pursuit grid of
:mod:`chasebook.learner.tabular`."""

from __future__ import annotations

__all__ = ["GRID_COLOURS", "draw_grid"]

GRID_COLOURS: dict[str, str] = {"A": "tab:blue", "B": "tab:orange", "prey": "black"}
"""colour of each agent on the grid"""


def draw_grid(ax, positions, size: int, title: str | None = None) -> None:
    """Draw hunter A, hunter B and the prey (``positions``: rows A, B, prey, cells ``(x, y)``)
    on the ``size x size`` torus of :class:`chasebook.learner.tabular.GridPursuit`, on ``ax``."""
    ax.set_xlim(0, size)
    ax.set_ylim(0, size)
    ax.set_xticks(range(size + 1))
    ax.set_yticks(range(size + 1))
    ax.grid(True, color="0.8")
    ax.tick_params(labelbottom=False, labelleft=False, length=0)
    ax.set_aspect("equal")
    for (x, y), name, marker in zip(positions, ("A", "B", "prey"), ("s", "^", "o")):
        ax.plot(x + 0.5, y + 0.5, marker, color=GRID_COLOURS[name],
                ms=15 if name != "prey" else 10)
        if name != "prey":
            ax.text(x + 0.5, y + 0.5, name, color="white", ha="center", va="center",
                    fontsize=9, fontweight="bold")   # the book's smallest font
    if title:
        ax.set_title(title, fontsize=9)
