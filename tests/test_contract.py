"""The plugin contract, run over every installed plugin (built-in and third-party alike).

Like benchopt's tests of every installed solver: a new plugin is tested by installing it.
"""

import os

import numpy as np
import pytest

from racebench import Raceline, Track, Vehicle
from racebench.harness.plugins import NAME_PATTERN, load_registry
from racebench.options import Option, resolve
from racebench.types import RESULTS_FOLDER, seed_line

REGISTRY = load_registry()
FAST = {"mintime": {"step_m": "25", "verify": "false"}, "tumref": {"step_m": "12"}}
"""Settings that keep a solver's contract run short (coarse grids); every other solver runs at its defaults.
``tumref`` (examples/racebench-tumref, where installed and its checkout configured) runs the reference itself."""
NEEDS_CHECKOUT = {"tumref": "RACEBENCH_TUMREF_DIR"}
"""Solvers that drive an outside checkout: their contract run needs it configured (installed alone they are skipped)."""


@pytest.fixture(scope="module")
def small_track():
    return REGISTRY.track_providers["builtin"].load("hairpin", 2.0)


def test_every_plugin_loaded():
    assert REGISTRY.failed == {}


@pytest.mark.parametrize("name", sorted(REGISTRY.initializers))
def test_initializer_contract(name, small_track, tmp_path):
    init = REGISTRY.initializers[name]
    assert NAME_PATTERN.match(init.name) and init.description
    assert all(isinstance(o, Option) and o.help for o in init.options)
    f1 = REGISTRY.vehicles["f1"]
    reason = init.skip_reason(small_track, f1)
    assert reason is None or (isinstance(reason, str) and reason)
    if reason is None:
        options = resolve(init, {"fallback": "cl"} if name == "warm" else {})
        if getattr(init, "uses_results_folder", False):  # as the runner gives it (an empty folder here)
            options[RESULTS_FOLDER] = str(tmp_path)
        line = seed_line(init.generate(small_track, f1, options))
        assert isinstance(line, Raceline) and line.d_m.shape == small_track.s_m.shape
        assert np.all(np.isfinite(line.d_m))
        half = f1.optimization_width_m / 2
        assert np.all(line.d_m <= small_track.w_left_m - half + 1e-6)
        assert np.all(-line.d_m <= small_track.w_right_m - half + 1e-6)


@pytest.mark.parametrize("name", sorted(REGISTRY.solvers))
def test_solver_contract(name, small_track):
    solver = REGISTRY.solvers[name]
    assert NAME_PATTERN.match(solver.name) and solver.description
    assert all(isinstance(o, Option) and o.help for o in solver.options)
    f1 = REGISTRY.vehicles["f1"]
    reason = solver.skip_reason(small_track, f1, "cl")
    assert reason is None or (isinstance(reason, str) and reason)
    if name in NEEDS_CHECKOUT and not os.environ.get(NEEDS_CHECKOUT[name]):
        pytest.skip(f"{name} runs a user's own checkout: set ${NEEDS_CHECKOUT[name]}")
    if reason is None:
        result = solver.solve(Raceline(small_track, np.zeros(small_track.n_points)), f1,
                              resolve(solver, FAST.get(name, {})))
        assert result.status in ("ok", "failed") and isinstance(result.message, str)
        assert result.status == "ok", result.message
        assert result.raceline.lap_time_s > 0 and np.all(result.raceline.v_mps > 0)


@pytest.mark.parametrize("namespace", sorted(REGISTRY.track_providers))
def test_track_provider_contract(namespace):
    provider = REGISTRY.track_providers[namespace]
    names = provider.names()
    assert isinstance(names, list) and all(isinstance(n, str) and n for n in names)
    if names:
        track = provider.load(names[0], 2.0)
        assert isinstance(track, Track) and track.n_points > 10 and track.vehicle in REGISTRY.vehicles
    with pytest.raises(Exception) as exc:
        provider.load("no-such-track-anywhere", 2.0)
    assert "no-such-track-anywhere" in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("name", sorted(REGISTRY.vehicles))
def test_vehicle_contract(name):
    veh = REGISTRY.vehicles[name]
    assert isinstance(veh, Vehicle) and veh.name == name and NAME_PATTERN.match(name)
    assert veh.mass_kg > 0 and veh.mu > 0 and veh.optimization_width_m > 0 and veh.v_max_mps > 0


@pytest.mark.parametrize("name", sorted(REGISTRY.telemetry_sources))
def test_telemetry_source_contract(name):
    source = REGISTRY.telemetry_sources[name]
    assert source.name == name and isinstance(source.description, str)
    location = source.default_location()
    assert location is None or isinstance(location, str)


def test_names_are_unique_across_kinds_of_one_table():
    for kind in ("initializers", "solvers", "vehicles", "commands"):
        names = list(getattr(REGISTRY, kind))
        assert len(names) == len(set(names)) and all(NAME_PATTERN.match(n) for n in names), kind
