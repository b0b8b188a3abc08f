"""Plugin discovery: built-in modules and the ``racebench`` entry-point group, loaded alike."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path

import pluggy

from racebench.errors import InputError, PluginError
from racebench.harness import hookspecs
from racebench.types import Initializer, Solver, TrackProvider
from racebench.vehicle import Vehicle, load_vehicle

ENTRY_POINT_GROUP = "racebench"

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
    "solvers.qss": "racebench.plugins.solvers.qss",
    "solvers.mincurv": "racebench.plugins.solvers.mincurv",
    "solvers.mintime": "racebench.plugins.solvers.mintime",
    "telemetry.builtin": "racebench.plugins.telemetry.builtin",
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
    origin: dict[tuple[str, str], str] = field(default_factory=dict)
    """(kind, name) → the plugin that registered it."""
    failed: dict[str, str] = field(default_factory=dict)
    """Plugin name → why it could not be loaded."""
    third_party: set[str] = field(default_factory=set)

    def get(self, kind: str, name: str):
        table = getattr(self, kind)
        if name not in table:
            known = ", ".join(sorted(table)) or "none"
            raise InputError(f"unknown {kind.rstrip('s').replace('_', ' ')} '{name}' (known: {known})")
        return table[name]

    def vehicle(self, spec: str) -> Vehicle:
        """A registered vehicle by name, or a TOML file path."""
        if spec.endswith(".toml") or Path(spec).is_file():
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
    for name, _where, load in sources:
        try:
            pm.register(load(), name=name)
        except Exception as exc:  # a broken plugin must not take the others down
            failed[name] = f"{type(exc).__name__}: {exc}"
    for name, plugin in (extra_plugins or {}).items():
        pm.register(plugin, name=name)
    return pm, failed


def load_registry(extra_plugins: dict[str, object] | None = None) -> Registry:
    """Collect the objects of all plugins; a name registered twice is an error naming both."""
    pm, failed = make_plugin_manager(extra_plugins)
    reg = Registry(failed=failed)
    kinds = {
        "initializers": pm.hook.racebench_initializers,
        "solvers": pm.hook.racebench_solvers,
        "track_providers": pm.hook.racebench_track_providers,
        "vehicles": pm.hook.racebench_vehicles,
        "telemetry_sources": pm.hook.racebench_telemetry_sources,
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
