"""Plugin discovery: built-in modules and the ``racebench`` entry-point group, loaded alike."""

from __future__ import annotations

import difflib
import importlib
import inspect
import os
import re
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import pluggy

from racebench.errors import InputError, PluginError
from racebench.harness import hookspecs
from racebench.options import Option
from racebench.types import Initializer, Solver, TrackProvider
from racebench.vehicle import Vehicle, load_vehicle, split_variant, with_values

ENTRY_POINT_GROUP = "racebench"
PLUGINS_ENV = "RACEBENCH_PLUGINS"
"""Comma-separated modules to load as plugins besides the entry points (like pytest's ``-p``):
for trying a plugin without installing it; worker processes inherit it."""

BUILTIN_PLUGINS: dict[str, str] = {
    "tracks.builtin": "racebench.plugins.tracks.builtin",
    "tracks.tum": "racebench.plugins.tracks.tum",
    "tracks.csv": "racebench.plugins.tracks.csvfile",
    "vehicles.builtin": "racebench.plugins.vehicles.builtin",
    "initializers.centerline": "racebench.plugins.initializers.centerline",
    "initializers.groundtruth": "racebench.plugins.initializers.groundtruth",
    "initializers.tum_raceline": "racebench.plugins.initializers.tum_raceline",
    "initializers.mincurv": "racebench.plugins.initializers.mincurv",
    "initializers.f1nn": "racebench.plugins.initializers.f1nn",
    "initializers.warm": "racebench.plugins.initializers.warm",
    "solvers.qss": "racebench.plugins.solvers.qss",
    "solvers.mincurv": "racebench.plugins.solvers.mincurv",
    "solvers.mintime": "racebench.plugins.solvers.mintime",
    "telemetry.builtin": "racebench.plugins.telemetry.builtin",
    "commands.dataset": "racebench.plugins.commands.dataset",
    "commands.bridge": "racebench.plugins.commands.bridge",
    "commands.f1nn": "racebench.plugins.commands.f1nn",
    "commands.calibrate": "racebench.plugins.commands.calibrate",
}
"""Built-in plugin name → module. Loaded exactly like third-party entry points."""


@dataclass
class Registry:
    """Everything the installed plugins offer, by kind and name, plus what failed to load."""

    initializers: dict[str, Initializer] = field(default_factory=dict)
    solvers: dict[str, Solver] = field(default_factory=dict)
    track_providers: dict[str, TrackProvider] = field(default_factory=dict)
    vehicles: dict[str, Vehicle] = field(default_factory=dict)
    telemetry_sources: dict[str, object] = field(default_factory=dict)
    commands: dict[str, Any] = field(default_factory=dict)
    """``bench`` sub-commands from plugins (click commands), by name."""
    origin: dict[tuple[str, str], str] = field(default_factory=dict)
    """(kind, name) → the plugin that registered it."""
    failed: dict[str, str] = field(default_factory=dict)
    """Plugin name → why it (or an object it offers) could not be loaded."""
    third_party: set[str] = field(default_factory=set)
    pm: pluggy.PluginManager | None = field(default=None, repr=False)
    warnings: list[str] = field(default_factory=list)
    loaded_tracks: dict = field(default_factory=dict, repr=False)
    """(track spec, step) → Track, shared by the resolvers of this registry."""

    def get(self, kind: str, name: str):
        table = getattr(self, kind)
        if name not in table:
            what = kind.rstrip('s').replace('_', ' ')
            close = difflib.get_close_matches(name, list(table), n=1)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise InputError(f"unknown {what} '{name}' (known: {', '.join(sorted(table)) or 'none'}){hint}")
        return table[name]

    def vehicle(self, spec: str) -> Vehicle:
        """A registered vehicle by name, or a TOML file path; ``<either>@field=value,...`` is a
        variant of it (a ``--vary`` sweep's point)."""
        base, values = split_variant(spec)
        if values:
            return with_values(self.vehicle(base), values, spec)
        if spec.endswith(".toml") or Path(spec).exists():  # a path: load_vehicle refuses a pipe or device
            return load_vehicle(spec)
        return self.get("vehicles", spec)


def make_plugin_manager(extra_plugins: dict[str, object] | None = None) -> tuple[pluggy.PluginManager, dict[str, str]]:
    """A plugin manager with every built-in and entry-point plugin that imports."""
    pm = pluggy.PluginManager("racebench")
    pm.add_hookspecs(hookspecs)
    failed: dict[str, str] = {}
    sources = [(name, "builtin", lambda mod=mod: importlib.import_module(mod)) for name, mod in BUILTIN_PLUGINS.items()]
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        sources.append((ep.name, ep.value, ep.load))
    for mod in filter(None, (m.strip() for m in os.environ.get(PLUGINS_ENV, "").split(","))):
        sources.append((mod, PLUGINS_ENV, lambda mod=mod: importlib.import_module(mod)))
    for name, _where, load in sources:
        try:
            _register(pm, load(), name)
        except Exception as exc:  # a broken plugin must not take the others down
            failed[name] = f"{type(exc).__name__}: {exc}"
    for name, plugin in (extra_plugins or {}).items():
        _register(pm, plugin, name)
    return pm, failed


def _register(pm: pluggy.PluginManager, plugin, name: str) -> None:
    """Register, and refuse a plugin with a hook function no spec knows (a misspelled hook)."""
    pm.register(plugin, name=name)
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        pm.unregister(name=name)
        raise PluginError(f"unknown hook: {exc} (see racebench/harness/hookspecs.py)") from None


def load_registry(extra_plugins: dict[str, object] | None = None) -> Registry:
    """Collect the objects of all plugins; a name registered twice is an error naming both."""
    pm, failed = make_plugin_manager(extra_plugins)
    reg = Registry(failed=failed, pm=pm)
    kinds = {
        "initializers": pm.hook.racebench_initializers,
        "solvers": pm.hook.racebench_solvers,
        "track_providers": pm.hook.racebench_track_providers,
        "vehicles": pm.hook.racebench_vehicles,
        "telemetry_sources": pm.hook.racebench_telemetry_sources,
        "commands": pm.hook.racebench_commands,
    }
    for kind, hook in kinds.items():
        table = getattr(reg, kind)
        for impl in hook.get_hookimpls():
            plugin_name = impl.plugin_name
            if plugin_name not in BUILTIN_PLUGINS:
                reg.third_party.add(plugin_name)
            try:
                items = impl.function() or []
                if kind == "vehicles":
                    items = [v if isinstance(v, Vehicle) else load_vehicle(v) for v in items]
            except Exception as exc:
                reg.failed[plugin_name] = f"{type(exc).__name__}: {exc}"
                continue
            for item in items:
                problem = contract_problem(kind, item)
                if problem:
                    reg.failed[plugin_name] = problem
                    continue
                name = item.namespace if kind == "track_providers" else item.name
                if name in table:
                    other = reg.origin[(kind, name)]
                    raise PluginError(
                        f"{kind.rstrip('s').replace('_', ' ')} name '{name}' is registered twice: "
                        f"by plugin '{other}' and by plugin '{plugin_name}'"
                    )
                table[name] = item
                reg.origin[(kind, name)] = plugin_name
    return reg


NAME_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_.+-]*$", re.IGNORECASE)

_REQUIRED = {
    "initializers": {"skip_reason": 2, "generate": 3},
    "solvers": {"skip_reason": 3, "solve": 3},
    "track_providers": {"names": 0, "load": 2},
    "telemetry_sources": {"default_location": 0, "tracks": 1, "session": 2},
    "vehicles": {},
    "commands": {},
}
"""Methods each kind of object must have, with the number of arguments they take."""


def contract_problem(kind: str, obj) -> str | None:
    """Why ``obj`` does not fulfil its kind's Protocol (:mod:`racebench.types`), or None."""
    what = kind.rstrip("s").replace("_", " ")
    if kind == "commands":
        import click

        return None if isinstance(obj, click.Command) and obj.name else f"command {obj!r} is not a named click command"
    attr = "namespace" if kind == "track_providers" else "name"
    name = getattr(obj, attr, None)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        return f"{what} {obj!r}: '{attr}' must be a name of letters, digits, '_.+-' (got {name!r})"
    if kind in ("initializers", "solvers"):
        if not isinstance(getattr(obj, "description", None), str):
            return f"{what} '{name}': 'description' must be a string"
        options = getattr(obj, "options", ())
        if not isinstance(options, (tuple, list)) or not all(isinstance(o, Option) for o in options):
            return f"{what} '{name}': 'options' must be a tuple of racebench.options.Option"
    for method, n_args in _REQUIRED[kind].items():
        fn = getattr(obj, method, None)
        if not callable(fn):
            return f"{what} '{name}' has no method {method}()"
        try:
            inspect.signature(fn).bind(*range(n_args))
        except TypeError:
            return f"{what} '{name}': {method}() must take {n_args} arguments"
        except ValueError:  # no signature (a builtin): nothing to check
            pass
    return None
