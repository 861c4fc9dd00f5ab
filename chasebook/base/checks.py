"""Argument checks and the progress bar shared by the training loops (one copy of each).

Every check raises ``ValueError`` naming the argument and the value it got.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["is_real", "is_int", "check_int", "check_seed", "check_finite", "check_unit",
           "check_choice", "check_reset_options", "progress_bar", "real_array", "seed_generator"]


def is_real(value: Any) -> bool:
    """A real number (Python or NumPy), not a bool."""
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def is_int(value: Any) -> bool:
    """An integer (Python or NumPy), not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_int(name: str, value: Any, minimum: int) -> int:
    """``value`` as an int if it is an integer >= ``minimum``."""
    if not is_int(value) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_seed(seed: Any, name: str = "seed", *, allow_none: bool = False) -> None:
    """A seed is a non-negative integer (or None where ``allow_none``)."""
    if seed is None and allow_none:
        return
    if not is_int(seed) or seed < 0:
        wanted = "None or a non-negative integer" if allow_none else "a non-negative integer"
        raise ValueError(f"{name} must be {wanted}, got {seed!r}")


def progress_bar(total: int, enabled: bool, desc: str):
    """A ``tqdm.auto`` bar over ``total`` items, or None when disabled (tqdm comes with the
    ``progress`` extra)."""
    if not enabled:
        return None
    from tqdm.auto import tqdm  # optional dependency: tqdm (the [progress] extra)

    return tqdm(total=total, desc=desc, leave=False)


def check_finite(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite real number."""
    if not is_real(value) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_unit(name: str, value: Any) -> float:
    """``value`` as a float if it is a real number in [0, 1]."""
    if not is_real(value) or not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
    return float(value)


def check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def check_reset_options(options: Any, allowed: tuple[str, ...] = ("positions",)) -> Mapping:
    """The ``options`` of an environment's ``reset``: None (no options) or a mapping whose keys
    are all ``allowed``."""
    options = {} if options is None else options
    if not isinstance(options, Mapping):
        raise TypeError(f"options must be a dict (keys {', '.join(repr(a) for a in allowed)}) "
                        f"or None, got {type(options).__name__} {options!r:.60}")
    unknown = sorted(str(key) for key in options if key not in allowed)
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; the only option"
                         f"{'s are' if len(allowed) > 1 else ' is'} "
                         f"{', '.join(repr(a) for a in allowed)}")
    return options


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float64 array if every entry is a real number, else ``ValueError``.

    Real means a Python or numpy integer or float: strings, bools, complex numbers, None and
    other objects are refused (``np.asarray(..., float)`` would turn ``"1"`` and ``True`` into
    1.0 and drop a complex number's imaginary part).  ``what`` names the input in the message.
    """
    if isinstance(value, np.ndarray) and value.dtype != object:
        if value.dtype.kind not in "iuf":
            raise ValueError(f"{what} must be a numeric array of real numbers, got dtype "
                             f"{value.dtype}")
        return np.asarray(value, dtype=np.float64)
    try:
        entries = np.asarray(value, dtype=object)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not a numeric array: {exc}") from None
    for entry in entries.reshape(-1):
        if isinstance(entry, (list, tuple, np.ndarray)):
            raise ValueError(f"{what} is not a numeric array: its rows have different lengths")
        if isinstance(entry, (bool, np.bool_)) or not isinstance(
                entry, (int, float, np.integer, np.floating)):
            raise ValueError(f"{what} must be a numeric array of real numbers; it holds "
                             f"{entry!r:.40} ({type(entry).__name__})")
    try:
        return np.asarray(entries.astype(np.float64), dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{what} is not a numeric array: {exc}") from None


def seed_generator(seed: Any) -> np.random.Generator:
    """``np.random.default_rng(seed)`` for a seed the docstrings allow: None, a non-negative
    integer (not a bool) or a ``SeedSequence``; anything else raises ``ValueError``."""
    if not (seed is None or isinstance(seed, np.random.SeedSequence)
            or (isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_))
                and seed >= 0)):
        raise ValueError(f"seed must be None, a non-negative integer or a "
                         f"numpy.random.SeedSequence, got {seed!r} ({type(seed).__name__})")
    return np.random.default_rng(seed)
