"""The grid of a sweep: a base configuration and its cells (products of named axes, or a union
of products), how a cell is named and hashed, and the parsing of ``--set`` axes and seed lists
(see :mod:`chasebook.study.sweep`)."""

from __future__ import annotations

import hashlib
import itertools
from typing import Any, Iterable, Mapping, Sequence

from chasebook.base.checks import check_type
from chasebook.base.config import FIELD_RULES, ChaseConfig

__all__ = ["Grid", "config_hash", "reference_grid", "parse_axis", "parse_seeds"]


def config_hash(config: ChaseConfig) -> str:
    """First 16 hex digits of the SHA-256 of ``config.to_json()``."""
    return hashlib.sha256(config.to_json().encode()).hexdigest()[:16]


def _coerce(name: str, value: Any) -> Any:
    """A field value in its field's canonical type (so eta=1 and eta=1.0 are one cell), by the
    field's rule (:meth:`chasebook.base.checks.Rule.convert`: ``TypeError`` for a value of the
    wrong type; the range is checked when the cell's configuration is made)."""
    if name not in FIELD_RULES:
        raise ValueError(f"ChaseConfig has no field {name!r}")
    return FIELD_RULES[name].convert(name, value)


def _format_value(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


class Grid:
    """A base configuration and its cells (field overrides), in a fixed order.

    Build one with :meth:`product` (every combination of the named axes) and join products
    with ``|`` (cells of the left, then the new cells of the right).  Every cell is validated
    when the grid is made: an unknown field or a bad value raises ``ValueError`` naming it (a
    value of the wrong type ``TypeError``).

    Examples
    --------
    >>> from chasebook import ChaseConfig
    >>> from chasebook.study.sweep import Grid
    >>> base = ChaseConfig.headline()
    >>> grid = (Grid.product(base, eta=[0.1, 0.5], anneal=[True], gamma=[0.99, 0.999])
    ...         | Grid.product(base, eta=[0.1, 0.5], anneal=[False]))
    >>> len(grid), grid.axes
    (6, ('eta', 'anneal', 'gamma'))
    >>> grid.names[0]
    'eta=0.1 anneal=True gamma=0.99'
    """

    def __init__(self, base: ChaseConfig, cells: Iterable[Mapping[str, Any]]):
        check_type("the base of a grid", base, ChaseConfig, "a ChaseConfig")
        self.base = base
        cells = [dict(c) for c in cells]
        if not cells:
            raise ValueError("a grid needs at least one cell")
        axes: list[str] = []
        normal: list[dict[str, Any]] = []
        for cell in cells:
            fixed = {}
            for name, value in cell.items():
                check_type("a grid axis' field name", name, str, "a ChaseConfig field name")
                if name not in FIELD_RULES:
                    raise ValueError(f"unknown ChaseConfig field {name!r} in a grid axis")
                fixed[name] = _coerce(name, value)
                if name not in axes:
                    axes.append(name)
            normal.append(fixed)
        self.axes: tuple[str, ...] = tuple(axes)
        # cells keep their overrides in axis order
        self.cells: tuple[dict[str, Any], ...] = tuple(
            {a: c[a] for a in self.axes if a in c} for c in normal)
        self.names: tuple[str, ...] = tuple(
            " ".join(f"{k}={_format_value(v)}" for k, v in c.items()) or "base"
            for c in self.cells)
        configs = []
        for name, cell in zip(self.names, self.cells):
            try:
                configs.append(base.replace(**cell))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"grid cell {name!r}: {exc}") from None
        self.configs: tuple[ChaseConfig, ...] = tuple(configs)
        self.hashes: tuple[str, ...] = tuple(config_hash(c) for c in configs)
        seen: dict[str, str] = {}
        for name, h in zip(self.names, self.hashes):
            if h in seen:
                raise ValueError(f"grid cells {seen[h]!r} and {name!r} are the same "
                                 f"configuration")
            seen[h] = name

    @classmethod
    def product(cls, base: ChaseConfig, axes: Mapping[str, Sequence] | None = None,
                **named: Sequence) -> "Grid":
        """Every combination of the axes' values (the first axis varies slowest)."""
        axes = {**(dict(axes) if axes else {}), **named}
        if not axes:
            return cls(base, [{}])
        for name, values in axes.items():
            if name not in FIELD_RULES:
                raise ValueError(f"unknown ChaseConfig field {name!r} in a grid axis")
            if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                raise TypeError(f"axis {name!r} needs a sequence of values, got {values!r}")
            values = [_coerce(name, v) for v in values]
            if not values:
                raise ValueError(f"axis {name!r} has no values")
            if len(set(map(repr, values))) != len(values):
                raise ValueError(f"axis {name!r} repeats a value: {values!r}")
            axes[name] = values
        names = list(axes)
        return cls(base, [dict(zip(names, combo))
                          for combo in itertools.product(*(axes[n] for n in names))])

    def __or__(self, other: "Grid") -> "Grid":
        if not isinstance(other, Grid):
            return NotImplemented
        if other.base != self.base:
            raise ValueError("grids with different base configurations cannot be joined")
        return Grid(self.base, list(self.cells) + list(other.cells))

    def __len__(self) -> int:
        return len(self.cells)

    def __iter__(self):
        return iter(self.configs)

    def __eq__(self, other) -> bool:
        return (isinstance(other, Grid) and self.base == other.base
                and self.cells == other.cells)

    def __repr__(self) -> str:
        return f"Grid({len(self)} cells, axes {self.axes})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (base configuration, axes in order, cells)."""
        return {"base": self.base.to_dict(), "axes": list(self.axes),
                "cells": [dict(c) for c in self.cells]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Grid":
        """Rebuild a grid from :meth:`to_dict` (also after a JSON round trip that sorted the
        cells' keys: the axis order is kept in ``axes``)."""
        axes = list(data.get("axes", []))
        cells = [{**{a: c[a] for a in axes if a in c}, **c} for c in data["cells"]]
        return cls(ChaseConfig.from_dict(data["base"]), cells)


def reference_grid(base: ChaseConfig | None = None) -> Grid:
    """The 28-cell annealing grid: eta in {0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0} x (annealed
    with gamma in {0.99, 0.996, 0.999}, or constant eta), on the headline configuration."""
    base = ChaseConfig.headline() if base is None else base
    etas = [0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0]
    return (Grid.product(base, eta=etas, anneal=[True], gamma=[0.99, 0.996, 0.999])
            | Grid.product(base, eta=etas, anneal=[False]))


def parse_axis(text: str) -> tuple[str, list[Any]]:
    """``"FIELD=V1,V2,..."`` -> ``(field, [values])``, each value parsed by the field's rule
    (:meth:`chasebook.base.checks.Rule.parse`: booleans ``True``/``False``, ``None`` where the
    field allows it)."""
    check_type("axis", text, str, "a string FIELD=V1,V2,...")
    if "=" not in text:
        raise ValueError(f"expected FIELD=V1,V2,..., got {text!r}")
    name, _, raw = text.partition("=")
    name = name.strip()
    if name not in FIELD_RULES:
        raise ValueError(f"ChaseConfig has no field {name!r}")
    parts = [p.strip() for p in raw.split(",")]
    if not raw.strip() or any(p == "" for p in parts):
        raise ValueError(f"{name}: empty value in {raw!r}")
    return name, [FIELD_RULES[name].parse(name, p) for p in parts]


def parse_seeds(text: str) -> list[int]:
    """``"A-B"`` (inclusive) or ``"A,B,C"`` -> sorted list of distinct non-negative seeds."""
    text = str(text).strip()
    try:
        if "-" in text and "," not in text:
            lo, _, hi = text.partition("-")
            lo, hi = int(lo), int(hi)
            if hi < lo:
                raise ValueError(f"seed range {text!r} is empty (B < A)")
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(p) for p in text.split(",")]
    except ValueError as exc:
        if "empty" in str(exc):
            raise
        raise ValueError(f"seeds must be A-B or A,B,...: got {text!r}") from None
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be non-negative, got {text!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds repeat a value: {text!r}")
    return seeds
