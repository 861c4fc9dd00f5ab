"""The package's one validation module: every argument check, and the progress bar shared by the
training loops (one copy of each).

Every check names the argument and the value it got, and raises by one convention: ``TypeError``
for a value of the wrong *type* (a str where a number is wanted, a bool where an integer is, a
float where an integer is), ``ValueError`` for a value of the right type that is wrong (negative,
out of range, not finite, an unknown choice).  :class:`Rule` describes what one field of a
configuration accepts; it checks a value and parses a string (the sweep's ``--set``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Rule", "is_real", "is_int", "is_bool", "check_type", "check_bool", "check_int",
           "check_real", "check_seed", "check_seeds", "check_choice",
           "check_reset_options", "progress_bar", "real_array", "seed_generator"]

_BOOL_TYPES = (bool, np.bool_)
_INTEGER_TYPES = (int, np.integer)
_REAL_TYPES = (int, float, np.integer, np.floating)


def is_real(value: Any) -> bool:
    """A real number (Python or NumPy), not a bool."""
    return isinstance(value, _REAL_TYPES) and not isinstance(value, _BOOL_TYPES)


def is_int(value: Any) -> bool:
    """An integer (Python or NumPy), not a bool."""
    return isinstance(value, _INTEGER_TYPES) and not isinstance(value, _BOOL_TYPES)


def is_bool(value: Any) -> bool:
    """A bool (Python or NumPy)."""
    return isinstance(value, _BOOL_TYPES)


def _got(value: Any) -> str:
    """The bad value in a message: its repr (cut at 60 characters) and, for a type error, its
    type."""
    return f"{value!r:.60} ({type(value).__name__})"


def _bounds(noun: str, low: float | None, high: float | None, low_open: bool,
            high_open: bool) -> str:
    """``noun`` with its bounds in words, e.g. ``'an integer >= 1'``, ``'a number in (0, 1]'``."""
    if low is None and high is None:
        return noun
    if high is None:
        return f"{noun} {'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{noun} {'<' if high_open else '<='} {high:g}"
    return (f"{noun} in {'(' if low_open else '['}{low:g}, {high:g}"
            f"{')' if high_open else ']'}")


def _outside(number: float, low: float | None, high: float | None, low_open: bool,
             high_open: bool) -> bool:
    return ((low is not None and (number < low or (low_open and number == low)))
            or (high is not None and (number > high or (high_open and number == high))))


def check_type(name: str, value: Any, types: type | tuple[type, ...],
               wanted: str | None = None) -> Any:
    """``value`` itself if it is an instance of ``types``, else ``TypeError`` naming ``name``,
    the value and its type (``wanted`` says in words what was wanted; default: the types'
    names)."""
    if not isinstance(value, types):
        if wanted is None:
            names = [t.__name__ for t in (types if isinstance(types, tuple) else (types,))]
            wanted = "a " + " or ".join(names)
        raise TypeError(f"{name} must be {wanted}, got {_got(value)}")
    return value


def check_bool(name: str, value: Any) -> bool:
    """``value`` as a bool if it is a Python or numpy bool, else ``TypeError`` (1 and 0 are
    integers, not flags)."""
    if not isinstance(value, _BOOL_TYPES):
        raise TypeError(f"{name} must be True or False, got {_got(value)}")
    return bool(value)


def check_int(name: str, value: Any, minimum: int | None = None, maximum: int | None = None,
              *, reason: str = "") -> int:
    """``value`` as a Python int if it is an integer (Python or numpy, not a bool) in
    ``[minimum, maximum]`` (None: no bound).

    Raises ``TypeError`` for a non-integer (a bool, a float even if integral, a str) and
    ``ValueError`` for an integer out of range; ``reason`` (why the range is what it is) ends
    the message.
    """
    wanted = _bounds("an integer", minimum, maximum, False, False)
    why = f" ({reason})" if reason else ""
    if not is_int(value):
        raise TypeError(f"{name} must be {wanted}, got {_got(value)}{why}")
    if _outside(value, minimum, maximum, False, False):
        raise ValueError(f"{name} must be {wanted}, got {value!r}{why}")
    return int(value)


def check_real(name: str, value: Any, low: float | None = None, high: float | None = None, *,
               low_open: bool = False, high_open: bool = False, finite: bool = True,
               reason: str = "") -> float:
    """``value`` as a float if it is a real number (Python or numpy int or float, not a bool)
    in the interval from ``low`` to ``high`` (an end excluded if ``low_open`` / ``high_open``;
    None: no bound), finite unless ``finite`` is False.

    Raises ``TypeError`` for a non-number (a bool, a str, a complex number, None) and
    ``ValueError`` for a number that is not finite, too large for a float or out of range;
    ``reason`` ends the message.
    """
    noun = "a finite number" if finite else "a number"
    wanted = _bounds(noun, low, high, low_open, high_open)
    why = f" ({reason})" if reason else ""
    if not is_real(value):
        raise TypeError(f"{name} must be {wanted}, got {_got(value)}{why}")
    try:
        number = float(value)
    except OverflowError:
        raise ValueError(f"{name} must be {wanted}, got {value!r}{why}") from None
    if ((finite and not math.isfinite(number)) or math.isnan(number)
            or _outside(number, low, high, low_open, high_open)):
        raise ValueError(f"{name} must be {wanted}, got {value!r}{why}")
    return number


def check_seed(seed: Any, name: str = "seed", *, allow_none: bool = False) -> None:
    """A seed is a non-negative integer (or None where ``allow_none``): ``TypeError`` for
    another type, ``ValueError`` for a negative integer."""
    if seed is None and allow_none:
        return
    wanted = "None or a non-negative integer" if allow_none else "a non-negative integer"
    if not is_int(seed):
        raise TypeError(f"{name} must be {wanted}, got {_got(seed)}")
    if seed < 0:
        raise ValueError(f"{name} must be {wanted}, got {seed!r}")


def check_seeds(seeds: Any, name: str = "seeds") -> list[int]:
    """A non-empty sequence of seeds (see :func:`~chasebook.base.checks.check_seed`), as a list
    of Python ints: ``TypeError`` for a non-sequence or a seed of the wrong type, ``ValueError``
    for an empty sequence or a negative seed."""
    if isinstance(seeds, (str, bytes, Mapping)) or not hasattr(seeds, "__iter__"):
        raise TypeError(f"{name} must be a sequence of non-negative integers, got {seeds!r}")
    out = []
    for k, seed in enumerate(seeds):
        check_seed(seed, f"{name}[{k}]")
        out.append(int(seed))
    if not out:
        raise ValueError(f"{name} must not be empty")
    return out


def progress_bar(total: int, enabled: bool, desc: str, *, unit: str = "it",
                 leave: bool = False):
    """A ``tqdm.auto`` bar over ``total`` items (of ``unit``; ``leave``: kept on screen when
    done), or None when disabled (tqdm comes with the ``progress`` extra)."""
    if not enabled:
        return None
    from tqdm.auto import tqdm  # optional dependency: tqdm (the [progress] extra)

    return tqdm(total=total, desc=desc, leave=leave, unit=unit)


def check_choice(name: str, value: Any, choices: tuple[Any, ...]) -> Any:
    """``value`` if it is one of ``choices``: ``TypeError`` if the choices are strings and
    ``value`` is not one, ``ValueError`` for a value of the right type that is not a choice."""
    wanted = "one of " + ", ".join(repr(c) for c in choices)
    if all(isinstance(c, str) for c in choices) and not isinstance(value, str):
        raise TypeError(f"{name} must be {wanted}, got {_got(value)}")
    if value not in choices:
        raise ValueError(f"{name} must be {wanted}, got {value!r}")
    return value


RULE_KINDS = ("real", "integer", "bool", "choice")
"""The kinds of :class:`Rule`."""


@dataclass(frozen=True)
class Rule:
    """What one field of a configuration accepts: it checks a value and parses a string.

    Parameters
    ----------
    kind : {"real", "integer", "bool", "choice"}
        ``"real"``: a finite number (numpy scalars accepted, returned as float); ``"integer"``
        (returned as int); ``"bool"`` (returned as bool); ``"choice"``: one of ``choices``.
    low, high : float, optional
        Bounds of a number (None: no bound); an end is excluded if ``low_open`` /
        ``high_open``.
    reason : str
        Why the range is what it is; ends the error message.
    choices : tuple
        The accepted values of a ``"choice"``.
    optional : bool
        Also accept None (the string ``"None"`` when parsing).

    Examples
    --------
    >>> rule = Rule("real", 0.0, 1.0, low_open=True)
    >>> rule.describe()
    'a finite number in (0, 1]'
    >>> rule.check("eta", 1), rule.parse("eta", "0.5")
    (1.0, 0.5)
    """

    kind: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    reason: str = ""
    choices: tuple[Any, ...] = ()
    optional: bool = False

    def __post_init__(self) -> None:
        check_choice("Rule.kind", self.kind, RULE_KINDS)
        if (self.kind == "choice") != bool(self.choices):
            raise ValueError(f"a Rule has choices if and only if its kind is 'choice', got "
                             f"kind {self.kind!r} and choices {self.choices!r}")

    def _noun(self) -> str:
        if self.kind == "bool":
            return "True or False"
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return "an integer" if self.kind == "integer" else "a finite number"

    def describe(self) -> str:
        """The accepted values in words, e.g. ``'a finite number in (0, 1]'``."""
        text = self._noun()
        if self.kind in ("real", "integer"):
            text = _bounds(text, self.low, self.high, self.low_open, self.high_open)
        return f"None or {text}" if self.optional else text

    def convert(self, name: str, value: Any) -> Any:
        """``value`` in the rule's Python type (float, int, bool, str or None), its type checked
        but not its range: ``TypeError`` naming ``name`` for a value of the wrong type
        (``ValueError`` for an integer too large for a float)."""
        if value is None and self.optional:
            return None
        if self.kind == "bool":
            ok = is_bool(value)
        elif self.kind == "choice":
            ok = isinstance(value, str)
        elif self.kind == "integer":
            ok = is_int(value)
        else:
            ok = is_real(value)
        if not ok:
            why = f" ({self.reason})" if self.reason else ""
            raise TypeError(f"{name} must be {self.describe()}, got {_got(value)}{why}")
        if self.kind == "real":
            try:
                return float(value)
            except OverflowError:
                raise ValueError(f"{name} must be {self.describe()}, got {value!r}") from None
        return {"bool": bool, "choice": str, "integer": int}[self.kind](value)

    def check(self, name: str, value: Any) -> Any:
        """``value`` normalised to the rule's Python type (see :meth:`convert`) if the rule
        accepts it.

        Raises ``TypeError`` for a value of the wrong type and ``ValueError`` for one of the
        right type outside the rule (out of range, not finite, not a choice), each naming
        ``name`` and the value.
        """
        if value is None and self.optional:
            return None
        try:
            if self.kind == "bool":
                return check_bool(name, value)
            if self.kind == "choice":
                return str(check_choice(name, value, self.choices))
            if self.kind == "integer":
                return check_int(name, value, self.low, self.high, reason=self.reason)
            return check_real(name, value, self.low, self.high, low_open=self.low_open,
                              high_open=self.high_open, reason=self.reason)
        except (TypeError, ValueError) as exc:
            if not self.optional:
                raise
            why = f" ({self.reason})" if self.reason else ""
            raise type(exc)(f"{name} must be {self.describe()}, got {value!r:.60}{why}"
                            ) from None

    def parse(self, name: str, text: str) -> Any:
        """The value a string stands for, in the rule's type (``"True"``/``"false"``, ``"3"``,
        ``"0.5"``, a choice's word, ``"None"`` where the rule is optional); its range is left
        to :meth:`check` (the sweep's ``--set`` reports it for the grid cell that holds it).

        ``ValueError`` names ``name`` if the string stands for no value of the rule's kind (a
        real number must be finite); ``TypeError`` if ``text`` is not a str.
        """
        check_type(name, text, str, "a str")
        word = text.strip()
        if self.optional and word.lower() == "none":
            return None
        try:
            if self.kind == "bool":
                if word.lower() not in ("true", "false"):
                    raise ValueError
                value: Any = word.lower() == "true"
            elif self.kind == "integer":
                value = int(word)
            elif self.kind == "real":
                value = float(word)
                if not math.isfinite(value):
                    raise ValueError
            else:
                value = word
        except ValueError:
            words = self._noun() + (" or None" if self.optional else "")
            raise ValueError(f"{name}: {word!r} is not {words}") from None
        return self.convert(name, value)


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
    """``value`` as a float64 array if every entry is a real number.

    Real means a Python or numpy integer or float: strings, bools, complex numbers, None and
    other objects are refused with ``TypeError`` (``np.asarray(..., float)`` would turn ``"1"``
    and ``True`` into 1.0 and drop a complex number's imaginary part); rows of different lengths
    raise ``ValueError``.  ``what`` names the input in the message.
    """
    if isinstance(value, np.ndarray) and value.dtype != object:
        if value.dtype.kind not in "iuf":
            raise TypeError(f"{what} must be a numeric array of real numbers, got dtype "
                             f"{value.dtype}")
        return np.asarray(value, dtype=np.float64)
    try:
        entries = np.asarray(value, dtype=object)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not a numeric array: {exc}") from None
    for entry in entries.reshape(-1):
        if isinstance(entry, (list, tuple, np.ndarray)):
            raise ValueError(f"{what} is not a numeric array: its rows have different lengths")
        if not is_real(entry):
            raise TypeError(f"{what} must be a numeric array of real numbers; it holds "
                             f"{entry!r:.40} ({type(entry).__name__})")
    try:
        return np.asarray(entries.astype(np.float64), dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{what} is not a numeric array: {exc}") from None


def seed_generator(seed: Any) -> np.random.Generator:
    """``np.random.default_rng(seed)`` for a seed the docstrings allow: None, a non-negative
    integer (not a bool) or a ``SeedSequence``; another type raises ``TypeError``, a negative
    integer ``ValueError``."""
    if not (seed is None or isinstance(seed, np.random.SeedSequence)):
        wanted = "None, a non-negative integer or a numpy.random.SeedSequence"
        if not is_int(seed):
            raise TypeError(f"seed must be {wanted}, got {_got(seed)}")
        if seed < 0:
            raise ValueError(f"seed must be {wanted}, got {seed!r}")
    return np.random.default_rng(seed)
