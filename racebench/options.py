"""Typed plugin options: each plugin declares its options; the harness parses and checks them.

A plugin (initializer or solver) lists :class:`Option` objects in its ``options`` attribute.
On the command line they are written ``-o <plugin>.<key>=<value>`` (that plugin only) or
``-o <key>=<value>`` (every plugin of the run that declares ``key``). The harness parses all of
them once, before the first run, against the schemas (:func:`parse_options`); a plugin then
receives a dict with a typed value for each of its own options, defaults filled in.

An option named ``<prefix>.*`` (mintime's ``ipopt.*``) accepts any key under that prefix and
passes the values through as a dict under ``<prefix>``, numbers converted.

A **profile** is a named, documented set of option values (:class:`Profile`), offered by an
option of the schema that lists them (:func:`profile_option`, written ``-o <plugin>.profile=NAME``).
Choosing one is the same as giving its values one by one; options given beside it win. The
profile's name stays an option of its own, so it is recorded with the run and enters its key.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

from racebench.errors import InputError

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")
_KIND = {float: "a number", int: "a whole number", str: "a string", bool: "true or false", dict: "a value"}


@dataclass(frozen=True)
class Option:
    """One option of a plugin: name, type, default, help text and the values it accepts.

    ``low``/``high`` bound numbers (inclusive unless ``low_open``/``high_open``); ``choices``
    lists the accepted strings. ``default=None`` means "chosen by the plugin" (for example a
    step from the vehicle) and is documented in ``help``. ``display``: the option changes only
    what is shown while the plugin works (mintime's live IPOPT line), never its result, so the
    harness keeps it out of run keys, recorded options and stored plans. A number is finite
    unless ``allow_inf`` (an option whose help documents what inf means, such as "no time limit").
    ``check`` (pass-through options) is called as ``check(key, value, where)`` on each value
    under the prefix and returns it or raises InputError (mintime's ``ipopt.*`` asks IPOPT).
    """

    name: str
    type: type
    default: Any
    help: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    display: bool = False
    allow_inf: bool = False
    check: Callable[[str, Any, str], Any] | None = None
    profiles: tuple["Profile", ...] = ()

    @property
    def is_passthrough(self) -> bool:
        return self.name.endswith(".*")

    def parse(self, text: Any, where: str, key: str = "") -> Any:
        """The typed value of ``text``; InputError naming ``where`` (``plugin.key``) if bad.
        ``key`` is the name under a pass-through prefix (``tol`` of ``ipopt.tol``)."""
        if self.is_passthrough:
            value = _number_or_text(text)
            return self.check(key, value, where) if self.check is not None else value
        if not isinstance(text, str):
            text = str(text).lower() if isinstance(text, bool) else str(text)
        text = text.strip()
        try:
            if self.type is bool:
                low = text.lower()
                if low not in _TRUE + _FALSE:
                    raise ValueError
                value = low in _TRUE
            elif self.type is int:
                value = int(text)
            elif self.type is float:
                value = float(text)
            else:
                value = text
        except ValueError:
            raise InputError(f"option {where}={text!r}: must be {_KIND.get(self.type, self.type.__name__)}") from None
        if self.choices is not None and value not in self.choices:
            raise InputError(f"option {where}={text!r}: must be one of {', '.join(self.choices)}")
        if self.type in (int, float):
            if isinstance(value, float) and math.isnan(value):
                raise InputError(f"option {where}={text!r}: must be a number")
            if isinstance(value, float) and math.isinf(value) and not self.allow_inf:
                raise InputError(f"option {where}={text!r}: must be a finite number")
            if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
                raise InputError(f"option {where}={text!r}: must be {'>' if self.low_open else '≥'} {self.low:g}")
            if self.high is not None and (value > self.high or (self.high_open and value == self.high)):
                raise InputError(f"option {where}={text!r}: must be {'<' if self.high_open else '≤'} {self.high:g}")
        return value

    def describe(self) -> str:
        """The accepted values in a few words, for ``bench options``."""
        if self.is_passthrough:
            return "any"
        if self.choices:
            return " | ".join(self.choices)
        kind = {float: "number", int: "integer", bool: "true/false", str: "text"}.get(self.type, "")
        if self.low is not None or self.high is not None:
            lo = "" if self.low is None else f"{self.low:g} {'<' if self.low_open else '≤'} "
            hi = "" if self.high is None else f" {'<' if self.high_open else '≤'} {self.high:g}"
            kind += f" ({lo}x{hi})"
        return kind


@dataclass(frozen=True)
class Profile:
    """A named set of option values (``key → text``, as written after ``-o``) and why it exists."""

    name: str
    help: str
    values: tuple[tuple[str, str], ...]
    """``(key, text)`` pairs; a mapping given here is frozen into them (the profile stays hashable)."""

    def __post_init__(self):
        pairs = self.values.items() if isinstance(self.values, Mapping) else self.values
        object.__setattr__(self, "values", tuple((str(k), str(v)) for k, v in pairs))


def profile_option(profiles: Iterable[Profile], default: str = "default") -> Option:
    """The ``profile`` option of a schema: one of ``profiles`` (and ``default``, which sets nothing)."""
    profiles = (Profile(default, "no profile: every option at its own default", {}), *profiles)
    names = tuple(p.name for p in profiles)
    return Option("profile", str, default, "a named set of option values (see the profiles table); "
                  "options given beside it win", choices=names, profiles=profiles)


def expand_profile(plugin: str, schema: Iterable[Option], given: Mapping[str, Any]) -> dict[str, Any]:
    """``given`` with the chosen profile's values filled in under it (given keys win)."""
    option = next((o for o in schema if o.profiles), None)
    if option is None or "profile" not in given:
        return dict(given)
    name = option.parse(given["profile"], f"{plugin}.profile")
    chosen = next(p for p in option.profiles if p.name == name)
    return {**dict(chosen.values), **given}


def defaults(schema: Iterable[Option]) -> dict[str, Any]:
    """Every option of ``schema`` at its default (pass-through options as empty dicts)."""
    return {o.name[:-2] if o.is_passthrough else o.name: ({} if o.is_passthrough else o.default) for o in schema}


def parse_plugin_options(plugin: str, schema: Iterable[Option], given: Mapping[str, Any]) -> dict[str, Any]:
    """Typed values of ``given`` (key → text) for one plugin; unknown keys are an error."""
    schema = list(schema)
    given = expand_profile(plugin, schema, given)
    by_name = {o.name: o for o in schema if not o.is_passthrough}
    prefixes = {o.name[:-2]: o for o in schema if o.is_passthrough}
    out: dict[str, Any] = {}
    for key, text in given.items():
        where = f"{plugin}.{key}"
        if key in by_name:
            out[key] = by_name[key].parse(text, where)
            continue
        prefix = key.split(".", 1)[0]
        if "." in key and prefix in prefixes and key[len(prefix) + 1:]:
            sub = key[len(prefix) + 1:]
            out.setdefault(prefix, {})[sub] = prefixes[prefix].parse(text, where, key=sub)
            continue
        raise InputError(f"unknown option '{where}'{_suggest(key, list(by_name) + [p + '.<name>' for p in prefixes])}")
    return out


def split_options(pairs: Mapping[str, str], schemas: Mapping[str, Iterable[Option]]) -> dict[str, dict[str, str]]:
    """Route ``-o`` keys to plugins: ``plugin.key`` to that plugin, a plain ``key`` to each
    plugin of the run that declares it. A key no plugin of the run takes is an error."""
    schemas = {name: list(schema) for name, schema in schemas.items()}
    routed: dict[str, dict[str, str]] = {name: {} for name in schemas}
    for raw, text in pairs.items():
        scope, dot, rest = raw.partition(".")
        if dot and scope in schemas:
            routed[scope][rest] = text
            continue
        takers = [name for name, schema in schemas.items() if _declares(schema, raw)]
        if not takers:
            names = sorted({o.name for s in schemas.values() for o in s if not o.is_passthrough})
            plugins = ", ".join(schemas) or "none"
            raise InputError(
                f"option '{raw}': no plugin of this run takes it (plugins: {plugins}; "
                f"write <plugin>.<key>){_suggest(raw, names)}"
            )
        for name in takers:
            routed[name][raw] = text
    return routed


def _declares(schema: list[Option], key: str) -> bool:
    return any(o.name == key or (o.is_passthrough and key.startswith(o.name[:-1])) for o in schema)


def _suggest(word: str, names: list[str]) -> str:
    close = difflib.get_close_matches(word, names, n=1)
    return f" (did you mean '{close[0]}'?)" if close else (f" (known: {', '.join(names)})" if names else " (it takes no options)")


def _number_or_text(text: Any) -> Any:
    if not isinstance(text, str):
        return text
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def resolve(plugin, given: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A plugin's options as it receives them: defaults, updated with ``given`` (key → text),
    parsed against its schema. For calling a plugin directly, as the harness does."""
    schema = tuple(getattr(plugin, "options", ()))
    values = defaults(schema)
    for key, value in parse_plugin_options(getattr(plugin, "name", "plugin"), schema, given or {}).items():
        values[key] = {**values[key], **value} if isinstance(value, dict) else value
    return values
