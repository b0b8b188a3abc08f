"""Profiles of the typed option schemas: named option sets that explicit options override."""

import pytest

from racebench.errors import InputError
from racebench.options import Option, Profile, parse_plugin_options, profile_option, resolve

FAST = Profile("fast", "coarse and loose", {"step_m": "6", "tol": "1e-4"})
SCHEMA = (profile_option((FAST,)), Option("step_m", float, 3.0, "step"), Option("tol", float, 1e-7, "tolerance"),
          Option("x.*", str, None, "pass-through"))


def test_a_profile_is_its_values_given_one_by_one_and_given_options_win():
    assert parse_plugin_options("p", SCHEMA, {"profile": "fast"}) == {"profile": "fast", "step_m": 6.0, "tol": 1e-4}
    assert parse_plugin_options("p", SCHEMA, {"profile": "fast", "tol": "1e-9"})["tol"] == 1e-9
    assert parse_plugin_options("p", SCHEMA, {"profile": "default"}) == {"profile": "default"}


def test_a_plugin_receives_the_profiles_values_and_its_name():
    class Plugin:
        name, options = "p", SCHEMA

    assert resolve(Plugin, {"profile": "fast", "x.k": "2"}) == {"profile": "fast", "step_m": 6.0, "tol": 1e-4, "x": {"k": 2}}
    assert resolve(Plugin)["profile"] == "default"


def test_an_unknown_profile_is_one_error_naming_the_choices():
    with pytest.raises(InputError, match=r"option p.profile='slow': must be one of default, fast"):
        parse_plugin_options("p", SCHEMA, {"profile": "slow"})


def test_profiles_are_frozen_and_hashable():
    assert FAST.values == (("step_m", "6"), ("tol", "1e-4")) and hash(SCHEMA[0])
