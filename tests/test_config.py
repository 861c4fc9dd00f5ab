"""Tests of :class:`chasebook.base.config.ChaseConfig`: paper defaults (§3.4 of Tamakoshi & Ishii
(2002)), validation, derived quantities and (de)serialisation."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chasebook.base.config import ChaseConfig

HYP = settings(max_examples=60, deadline=None)


# ------------------------------------------------------------------------------ paper values
def test_defaults_are_the_values_printed_in_section_3_4():
    cfg = ChaseConfig()
    assert cfg == ChaseConfig.paper()
    assert cfg.world_size == 7.0          # 7 x 7
    assert (cfg.eta, cfg.beta, cfg.gamma) == (0.1, 0.9, 0.996)
    assert cfg.n_units == 50 and cfg.rho == 0.1
    assert cfg.search_radius == 0.95      # I_0 of §3.3
    assert cfg.capture_radius == 1.0 and cfg.max_move == 1.0
    assert cfg.case1_angle == pytest.approx(math.pi / 6)
    assert (cfg.reward_neither, cfg.reward_case2, cfg.reward_capture) == (-0.2, -0.1, 1.0)
    assert cfg.reward_case1 == 0.0


def test_input_scale_maps_half_world_to_one():
    assert ChaseConfig().input_scale == 1.0            # default: relative positions as they are
    cfg = ChaseConfig(state_scale=None)                # None: the world onto [-1, 1]
    assert cfg.input_scale == pytest.approx(2.0 / 7.0)
    assert cfg.input_scale * cfg.world_size / 2 == pytest.approx(1.0)
    assert ChaseConfig(state_scale=0.5).input_scale == 0.5


def test_search_radii_shrink_geometrically():
    cfg = ChaseConfig(search_levels=5, search_shrink=0.3)
    radii = cfg.search_radii
    assert len(radii) == 5
    assert radii[0] == cfg.search_radius
    for n, r in enumerate(radii):
        assert r == pytest.approx(0.95 * 0.3 ** n, rel=1e-15)


# -------------------------------------------------------------------------------- validation
INVALID = [
    # (field, value) -- every value must raise ValueError naming the field
    ("n_units", 0), ("n_units", -3),
    ("world_size", 0.0), ("world_size", -7.0), ("world_size", float("nan")),
    ("eta", 0.0), ("eta", -0.1), ("eta", 1.0001), ("eta", float("nan")),
    ("gamma", 0.0), ("gamma", 1.5), ("gamma", -0.5),
    ("beta", 1.0), ("beta", -0.01), ("beta", 2.0),
    ("action_noise", -1e-9), ("action_noise", -1.0),
    ("mesh_points", 1), ("mesh_points", 0), ("mesh_points", -4),
    ("search_levels", 0), ("search_levels", -1),
    ("search_shrink", 0.0), ("search_shrink", 1.0), ("search_shrink", 1.5),
    ("search_shrink", -0.25),
    ("rho", 0.0), ("alpha_floor", -1.0), ("max_steps", 0), ("snapshot_every", 0),
    ("n_episodes", 0), ("prey_candidates", 0), ("init_sigma", 0.0),
    ("capture_radius", -1.0), ("state_scale", -2.0), ("init_centres", "gaussian"),
    ("reward_neither", float("inf")), ("case1_angle", 0.0),
]


WRONG_TYPE = [
    # (field, value) -- every value must raise TypeError naming the field
    ("n_units", 2.5), ("n_units", True),
    ("anneal", 1), ("anneal", "yes"), ("bootstrap_truncated", 0),
    ("learn_centres", None), ("learn_alphas", 1.0), ("case1_symmetric", "False"),
]


@pytest.mark.parametrize("name, value", INVALID)
def test_invalid_value_raises_naming_the_field(name, value):
    with pytest.raises(ValueError, match=name):
        ChaseConfig(**{name: value})
    # replace validates too
    with pytest.raises(ValueError, match=name):
        ChaseConfig().replace(**{name: value})


@pytest.mark.parametrize("name, value", WRONG_TYPE)
def test_value_of_the_wrong_type_raises_type_error_naming_the_field(name, value):
    with pytest.raises(TypeError, match=name):
        ChaseConfig(**{name: value})
    with pytest.raises(TypeError, match=name):
        ChaseConfig().replace(**{name: value})


def test_search_radius_may_not_exceed_max_move():
    with pytest.raises(ValueError, match="search_radius"):
        ChaseConfig(max_move=0.5)            # I_0 = 0.95 > 0.5
    assert ChaseConfig(max_move=0.5, search_radius=0.5).max_move == 0.5


@pytest.mark.parametrize("name, value", [("eta", 1.0), ("gamma", 1.0), ("beta", 0.0),
                                         ("action_noise", 0.0), ("mesh_points", 3),
                                         ("search_shrink", 0.05), ("search_levels", 1)])
def test_boundary_values_that_are_allowed(name, value):
    assert getattr(ChaseConfig(**{name: value}), name) == value


def test_unknown_field_in_replace_and_from_dict():
    with pytest.raises(ValueError, match="no_such_field"):
        ChaseConfig().replace(no_such_field=1)
    data = ChaseConfig().to_dict()
    data["no_such_field"] = 1
    with pytest.raises(ValueError, match="no_such_field"):
        ChaseConfig.from_dict(data)


def test_config_is_frozen():
    cfg = ChaseConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.eta = 0.5


# ------------------------------------------------------------------------------ round trips
def test_to_dict_from_dict_round_trip_default_and_modified():
    for cfg in (ChaseConfig(), ChaseConfig(n_units=7, anneal=False, state_scale=0.25,
                                           bootstrap_truncated=False, search_shrink=0.05,
                                           max_move=0.8, search_radius=0.7)):
        data = cfg.to_dict()
        assert set(data) == {f.name for f in dataclasses.fields(ChaseConfig)}
        assert ChaseConfig.from_dict(data) == cfg
        # through JSON text as well (what io.py stores)
        assert ChaseConfig.from_dict(json.loads(cfg.to_json())) == cfg


def test_replace_changes_only_the_named_field():
    cfg = ChaseConfig()
    new = cfg.replace(n_units=12)
    assert new.n_units == 12
    assert {k: v for k, v in new.to_dict().items() if k != "n_units"} == \
        {k: v for k, v in cfg.to_dict().items() if k != "n_units"}
    assert cfg.n_units == 50       # the original is untouched


# ------------------------------------------------------------------------------ annealing
@HYP
@given(eta=st.floats(1e-6, 1.0), gamma=st.floats(1e-3, 1.0), t=st.integers(0, 3000))
def test_learning_rate_is_eta_gamma_to_the_t(eta, gamma, t):
    cfg = ChaseConfig(eta=eta, gamma=gamma)
    assert cfg.learning_rate(t) == pytest.approx(eta * gamma ** t, rel=1e-12, abs=1e-300)
    flat = cfg.replace(anneal=False)
    assert flat.learning_rate(t) == eta


def test_learning_rate_follows_the_recursion_of_section_2_4():
    cfg = ChaseConfig()
    rates = [cfg.learning_rate(t) for t in range(200)]
    assert rates[0] == cfg.eta
    for prev, cur in zip(rates, rates[1:]):
        assert cur == pytest.approx(cfg.gamma * prev, rel=1e-12)   # eta_t = gamma eta_{t-1}
    assert rates[-1] < rates[0]


# -------------------------------------------------------------------------------- field docs
def test_every_field_has_a_docstring():
    docs = ChaseConfig.field_docs()
    names = [f.name for f in dataclasses.fields(ChaseConfig)]
    missing = [n for n in names if not docs.get(n, "").strip()]
    assert missing == []
    assert set(docs) == set(names)
    # docstrings are whitespace-normalised text, and the open choices cite their number
    assert all("\n" not in d for d in docs.values())
    assert "open choice 4" in docs["reward_one_in_zone"].lower()
    assert "0.05" in docs["search_shrink"]


# ---------------------------------------------------------------- the rules (FIELD_RULES)
def test_every_field_has_a_rule_and_every_rule_a_field():
    from chasebook.base.config import FIELD_RULES

    assert set(FIELD_RULES) == {f.name for f in dataclasses.fields(ChaseConfig)}


@pytest.mark.parametrize("name", [f.name for f in dataclasses.fields(ChaseConfig)
                                  if isinstance(getattr(ChaseConfig(), f.name), float)])
def test_nan_and_infinities_are_refused_in_every_real_field(name):
    for value in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError, match=f"ChaseConfig.{name} must be"):
            ChaseConfig(**{name: value})


def test_numpy_scalars_are_accepted_and_stored_as_python_numbers():
    cfg = ChaseConfig(n_units=np.int64(12), max_steps=np.uint16(30), rho=np.float32(0.5),
                      world_size=np.int32(7), anneal=np.bool_(False))
    assert (cfg.n_units, cfg.max_steps, cfg.anneal) == (12, 30, False)
    assert type(cfg.n_units) is int and type(cfg.rho) is float and type(cfg.anneal) is bool
    assert cfg.world_size == 7.0 and type(cfg.world_size) is float
    json.dumps(cfg.to_dict())                            # serialisable as it is


@pytest.mark.parametrize("name, value", [("n_units", True), ("max_steps", np.bool_(True)),
                                         ("world_size", True), ("rho", False),
                                         ("n_units", 50.0), ("mesh_points", np.float64(9.0))])
def test_bools_and_floats_are_not_integers(name, value):
    with pytest.raises(TypeError, match=f"ChaseConfig.{name}"):
        ChaseConfig(**{name: value})


@pytest.mark.parametrize("name, value, limit", [
    ("n_units", 10 ** 12, "10000"), ("prey_candidates", 10 ** 12, "1000"),
    ("mesh_points", 10 ** 12, "101"), ("search_levels", 10 ** 12, "64"),
    ("max_move", 1e200, "10000"), ("init_sigma", 1e-200, "0.001"),
    ("init_sigma", 1e200, "1000"), ("world_size", float("inf"), "10000"),
    ("max_steps", 10 ** 9, "1e+06"),
])
def test_out_of_range_values_name_the_limit_and_the_reason(name, value, limit):
    with pytest.raises(ValueError) as info:
        ChaseConfig(**{name: value})
    message = str(info.value)
    assert f"ChaseConfig.{name}" in message and limit in message
    assert "(" in message.split("got", 1)[1]             # the reason follows the value


def test_search_radii_that_would_underflow_are_refused():
    with pytest.raises(ValueError, match="search_levels.*last search radius"):
        ChaseConfig(search_levels=40)
    with pytest.raises(ValueError, match="search_radius"):
        ChaseConfig(search_radius=5e-324)
    assert min(ChaseConfig(search_levels=14).search_radii) > 0


def test_snapshot_memory_is_bounded():
    with pytest.raises(ValueError, match="snapshot_every"):
        ChaseConfig(n_episodes=10 ** 7, snapshot_every=1)
    ChaseConfig(n_episodes=10 ** 7, snapshot_every=1000)


def test_from_dict_complete_refuses_missing_fields():
    data = ChaseConfig().to_dict()
    del data["rho"]
    assert ChaseConfig.from_dict(data) == ChaseConfig()       # defaults filled in
    with pytest.raises(ValueError, match=r"\['rho'\] missing"):
        ChaseConfig.from_dict(data, complete=True)
    with pytest.raises(TypeError, match="dict"):
        ChaseConfig.from_dict([("rho", 1.0)])
