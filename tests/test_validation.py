"""One way to check input: every argument check of the package goes through
:mod:`chasebook.base.checks`, by one convention (``TypeError`` for a wrong type, ``ValueError``
for a wrong value of the right type), and each configuration field carries its own
:class:`~chasebook.base.checks.Rule`.

The scan below reads every module of the package with ``ast`` and refuses the inline idioms the
helpers replace: an ``if`` that raises on a test holding ``isinstance(x, <a number or bool
type>)``, e.g. ``isinstance(x, bool) or not isinstance(x, int)``,
``not isinstance(x, (int, np.integer))``, ``not isinstance(x, (int, float))``.
"""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from chasebook.base import checks
from chasebook.base.checks import (Rule, check_bool, check_choice, check_int, check_real,
                                   check_seed, check_type, real_array, seed_generator)
from chasebook.base.config import FIELD_RULES, ChaseConfig, check_config, field_rule
from chasebook.learner.tabular import TabularConfig

PACKAGE = Path(__file__).resolve().parent.parent / "chasebook"
CHECKS_MODULE = "chasebook/base/checks.py"

NUMBER_TYPES = {"int", "float", "bool", "complex", "integer", "floating", "bool_", "number",
                "signedinteger", "unsignedinteger", "int32", "int64", "float32", "float64",
                "Real", "Integral", "Number", "Rational", "Complex"}
"""Names (or attribute names, ``np.integer``) of the types whose inline checks are banned."""


def _type_names(node: ast.expr) -> list[str]:
    elts = node.elts if isinstance(node, ast.Tuple) else [node]
    return [e.id if isinstance(e, ast.Name) else e.attr for e in elts
            if isinstance(e, (ast.Name, ast.Attribute))]


def _is_number_isinstance(node: ast.AST) -> bool:
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id == "isinstance" and len(node.args) == 2
            and any(n in NUMBER_TYPES for n in _type_names(node.args[1])))


def inline_number_checks(source: str) -> list[tuple[str, int]]:
    """``(function, line)`` of every ``if`` whose body raises and whose test holds an
    ``isinstance`` of a number or bool type (the function is dotted: ``Class.method``)."""
    found: list[tuple[str, int]] = []

    def visit(node: ast.AST, where: str) -> None:
        for child in ast.iter_child_nodes(node):
            inner = where
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                inner = f"{where}.{child.name}" if where else child.name
            if (isinstance(child, ast.If) and any(isinstance(s, ast.Raise) for s in child.body)
                    and any(_is_number_isinstance(n) for n in ast.walk(child.test))):
                found.append((inner, child.lineno))
            visit(child, inner)

    visit(ast.parse(source), "")
    return found


def package_violations() -> list[str]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).as_posix()
        if rel == CHECKS_MODULE:
            continue
        for where, line in inline_number_checks(path.read_text(encoding="utf-8")):
            out.append(f"{rel}:{line} ({where})")
    return out


# ------------------------------------------------------------------------------ the ban
def test_no_inline_number_checks_outside_the_checks_module():
    assert package_violations() == [], (
        "check arguments with chasebook.base.checks (check_int, check_real, check_bool, "
        "check_type, ...), not inline isinstance tests")


PLANTED = [
    "def f(x):\n    if isinstance(x, bool) or not isinstance(x, int):\n        raise "
    "ValueError(x)\n",
    "def f(x):\n    if not isinstance(x, (int, np.integer)) or isinstance(x, (bool, np.bool_)):"
    "\n        raise ValueError(x)\n",
    "def f(x):\n    if not isinstance(x, (int, float)) or x < 0:\n        raise ValueError(x)\n",
    "class C:\n    def m(self, x):\n        if not (isinstance(x, (int, float, np.floating)) "
    "and x > 0):\n            raise TypeError(x)\n",
]


@pytest.mark.parametrize("source", PLANTED)
def test_the_scan_catches_a_planted_idiom(source):
    found = inline_number_checks(source)
    assert len(found) == 1 and found[0][0] in ("f", "C.m") and found[0][1] >= 2


def test_the_scan_leaves_dispatch_and_other_types_alone():
    source = ("def f(v, options):\n"
              "    text = f'{v:g}' if isinstance(v, float) else str(v)\n"
              "    if isinstance(v, float):\n        return text\n"
              "    if not isinstance(options, dict):\n        raise TypeError(options)\n")
    assert inline_number_checks(source) == []


def test_the_checks_module_says_it_is_the_one():
    assert "one validation module" in checks.__doc__
    assert set(checks.__all__) >= {"Rule", "check_type", "check_bool", "check_int",
                                   "check_real", "check_choice", "check_seed"}


# ------------------------------------------------------------------------------- the helpers
@pytest.mark.parametrize("value", ["3", 3.0, True, np.bool_(False), None, 1j, np.float64(2.0)])
def test_check_int_refuses_a_non_integer_with_type_error(value):
    with pytest.raises(TypeError, match=r"^n must be an integer >= 1, got .*\("):
        check_int("n", value, 1)


def test_check_int_range_and_result():
    with pytest.raises(ValueError, match=r"^n must be an integer in \[1, 5\], got 6 \(why\)$"):
        check_int("n", 6, 1, 5, reason="why")
    with pytest.raises(ValueError, match="got -1"):
        check_int("n", -1, 0)
    assert check_int("n", np.int64(5), 1, 5) == 5 and type(check_int("n", np.uint8(3))) is int
    assert check_int("n", -(10 ** 30)) == -(10 ** 30)


@pytest.mark.parametrize("value", ["0.5", True, None, 1j, [0.5], np.bool_(True)])
def test_check_real_refuses_a_non_number_with_type_error(value):
    with pytest.raises(TypeError, match="^x must be a finite number"):
        check_real("x", value)


@pytest.mark.parametrize("value, kwargs", [
    (float("nan"), {}), (float("inf"), {}), (10 ** 400, {}), (0.0, {"low": 0.0, "low_open": True}),
    (1.0, {"low": 0.0, "high": 1.0, "high_open": True}), (-1e-300, {"low": 0.0}),
    (2, {"high": 1.0}), (float("nan"), {"finite": False})])
def test_check_real_refuses_a_bad_number_with_value_error(value, kwargs):
    with pytest.raises(ValueError, match="^x must be a"):
        check_real("x", value, **kwargs)


def test_check_real_result():
    assert check_real("x", 1) == 1.0 and type(check_real("x", np.float32(0.5))) is float
    assert check_real("x", 0.0, 0.0, 1.0) == 0.0
    assert check_real("x", math.inf, finite=False) == math.inf


def test_check_bool_type_and_choice():
    assert check_bool("flag", np.bool_(True)) is True and check_bool("flag", False) is False
    for value in (1, 0, "True", None):
        with pytest.raises(TypeError, match="^flag must be True or False, got"):
            check_bool("flag", value)
    assert check_type("config", {}, dict) == {}
    with pytest.raises(TypeError, match=r"^options must be a dict, got \[1\] \(list\)$"):
        check_type("options", [1], dict)
    with pytest.raises(TypeError, match="^x must be a str or bytes, got 3"):
        check_type("x", 3, (str, bytes))
    assert check_choice("mode", "b", ("a", "b")) == "b"
    with pytest.raises(ValueError, match="^mode must be one of 'a', 'b', got 'c'$"):
        check_choice("mode", "c", ("a", "b"))
    with pytest.raises(TypeError, match="^mode must be one of 'a', 'b', got 1"):
        check_choice("mode", 1, ("a", "b"))
    with pytest.raises(ValueError, match="got 3"):
        check_choice("k", 3, (1, 2))                        # not strings: a wrong value


def test_seeds_type_and_value():
    check_seed(0)
    check_seed(None, allow_none=True)
    for bad in (True, 1.0, "1", None):
        with pytest.raises(TypeError, match="^seed must be"):
            check_seed(bad)
    with pytest.raises(ValueError, match="^seed must be a non-negative integer, got -1$"):
        check_seed(-1)
    with pytest.raises(TypeError, match="seed must be None, a non-negative"):
        seed_generator(2.0)
    with pytest.raises(ValueError, match="got -3"):
        seed_generator(-3)
    a, b = seed_generator(np.int64(4)), np.random.default_rng(4)
    assert a.random() == b.random()


def test_real_array_type_and_value():
    assert real_array([1, 2.5], "x").dtype == np.float64
    for bad in (["1", 2], [True, 1.0], [1j], np.array(["a"])):
        with pytest.raises(TypeError, match="x must be a numeric array"):
            real_array(bad, "x")
    with pytest.raises(ValueError, match="x is not a numeric array"):
        real_array([[1.0, 2.0], [3.0]], "x")


# ----------------------------------------------------------------------------------- Rule
def test_rule_check_type_error_and_value_error():
    rule = Rule("real", 0.0, 1.0, low_open=True, reason="a step")
    assert rule.check("eta", 1) == 1.0 and type(rule.check("eta", np.float32(0.5))) is float
    with pytest.raises(TypeError, match=r"^eta must be a finite number in \(0, 1\], got '0.5'"):
        rule.check("eta", "0.5")
    with pytest.raises(ValueError, match=r"^eta must be .*, got 0.0 \(a step\)$"):
        rule.check("eta", 0.0)
    integer = Rule("integer", 1, 10)
    assert integer.check("n", np.int16(3)) == 3
    for bad in (2.0, True, "3"):
        with pytest.raises(TypeError, match="^n must be an integer in"):
            integer.check("n", bad)
    with pytest.raises(ValueError):
        integer.check("n", 11)
    assert Rule("bool").check("flag", np.bool_(False)) is False
    with pytest.raises(TypeError):
        Rule("bool").check("flag", 1)
    choice = Rule("choice", choices=("x", "y"))
    assert choice.check("c", "y") == "y"
    with pytest.raises(ValueError, match="^c must be one of 'x', 'y', got 'z'$"):
        choice.check("c", "z")
    with pytest.raises(TypeError):
        choice.check("c", 0)


def test_an_optional_rule_accepts_none_and_says_so():
    rule = Rule("real", 1e-6, 1e3, optional=True, reason="why")
    assert rule.check("s", None) is None and rule.parse("s", " none ") is None
    assert rule.describe() == "None or a finite number in [1e-06, 1000]"
    with pytest.raises(TypeError, match=r"^s must be None or a finite number in .*\(why\)$"):
        rule.check("s", "x")
    with pytest.raises(ValueError, match="^s must be None or"):
        rule.check("s", 1e9)


def test_rule_parse():
    assert Rule("bool").parse("b", "TRUE") is True and Rule("bool").parse("b", "false") is False
    assert Rule("integer", 1).parse("n", " 7 ") == 7
    assert Rule("real").parse("x", "1") == 1.0 and type(Rule("real").parse("x", "1")) is float
    assert Rule("choice", choices=("a",)).parse("c", "a") == "a"
    for rule, text, words in [(Rule("bool"), "yes", "True or False"),
                              (Rule("integer"), "2.5", "an integer"),
                              (Rule("real"), "nan", "a finite number"),
                              (Rule("real", optional=True), "x", "a finite number or None"),
                              (Rule("integer"), "None", "an integer")]:
        with pytest.raises(ValueError, match=f"^f: '{text}' is not {words}$"):
            rule.parse("f", text)
    with pytest.raises(TypeError):
        Rule("real").parse("x", 1.0)
    # parsing gives the type; the range is left to check (the grid cell reports it)
    assert Rule("real", 0.0, 1.0).parse("eta", "2") == 2.0
    with pytest.raises(ValueError):
        Rule("real", 0.0, 1.0).check("eta", Rule("real", 0.0, 1.0).parse("eta", "2"))


def test_rule_convert_checks_the_type_only():
    rule = Rule("real", 0.0, 1.0)
    assert rule.convert("x", 5) == 5.0 and type(rule.convert("x", np.float32(2))) is float
    assert Rule("integer").convert("n", np.int64(3)) == 3
    with pytest.raises(TypeError):
        rule.convert("x", True)
    with pytest.raises(TypeError):
        Rule("choice", choices=("a",)).convert("c", 1)
    with pytest.raises(ValueError):
        rule.convert("x", 10 ** 400)


def test_a_rule_is_well_formed():
    with pytest.raises(ValueError, match="Rule.kind must be one of"):
        Rule("number")
    with pytest.raises(TypeError):
        Rule(3)
    with pytest.raises(ValueError, match="choices if and only if"):
        Rule("choice")
    with pytest.raises(ValueError, match="choices if and only if"):
        Rule("real", choices=("a",))


# ----------------------------------------------------------------- the rules on the fields
@pytest.mark.parametrize("cls", [ChaseConfig, TabularConfig])
def test_every_field_carries_its_rule_in_its_metadata(cls):
    for f in dataclasses.fields(cls):
        assert isinstance(f.metadata.get("rule"), Rule), f.name
        assert field_rule(cls, f.name) is f.metadata["rule"]
        # the default passes its own rule, unchanged
        assert f.metadata["rule"].check(f.name, f.default) == f.default
    with pytest.raises(ValueError, match="no field 'nope'"):
        field_rule(cls, "nope")


def test_field_rules_is_read_from_the_metadata():
    assert {name: rule for name, rule in FIELD_RULES.items()} == {
        f.name: f.metadata["rule"] for f in dataclasses.fields(ChaseConfig)}
    with pytest.raises(TypeError):
        FIELD_RULES["eta"] = Rule("real")                     # a read-only view


@pytest.mark.parametrize("cls, name, wrong_type, wrong_value", [
    (ChaseConfig, "eta", "0.1", 1.5), (ChaseConfig, "n_units", 5.0, 0),
    (ChaseConfig, "anneal", 1, None), (ChaseConfig, "decision_order", 0, "b_then_a"),
    (TabularConfig, "size", True, 2), (TabularConfig, "eta_decay", "1", 0.0),
    (TabularConfig, "capture", None, "nearby")])
def test_configurations_raise_type_error_for_a_type_and_value_error_for_a_value(
        cls, name, wrong_type, wrong_value):
    with pytest.raises(TypeError, match=f"{cls.__name__}.{name} must be"):
        cls(**{name: wrong_type})
    if wrong_value is None:
        return
    with pytest.raises(ValueError, match=f"{cls.__name__}.{name} must be"):
        cls(**{name: wrong_value})


def test_tabular_config_keeps_the_values_it_was_given():
    config = TabularConfig(size=np.int64(4), eta=np.float32(0.5))
    assert type(config.size) is np.int64 and type(config.eta) is np.float32


def test_the_environment_and_the_grid_check_the_config_by_check_config():
    from chasebook.study.sweep.grid import Grid
    from chasebook.task.env import ChaseEnv

    for make in (ChaseEnv, lambda c: Grid(c, [{}]), check_config):
        with pytest.raises(TypeError, match="must be a ChaseConfig, got"):
            make({"eta": 0.1})
    assert ChaseEnv(ChaseConfig(eta=0.2)).config.eta == 0.2
    with pytest.raises(ValueError, match="render_mode must be one of 'ansi', got 'human'"):
        ChaseEnv(render_mode="human")
