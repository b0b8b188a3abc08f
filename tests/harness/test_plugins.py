"""Discovery: built-ins and entry points load alike; broken plugins and collisions are named."""

import pytest

from racebench import hookimpl
from racebench.errors import InputError, PluginError
from racebench.harness.plugins import BUILTIN_PLUGINS, load_registry
from racebench.plugins.initializers.centerline import Centerline


def test_builtins_are_registered():
    reg = load_registry()
    assert {"cl", "gt", "tum-raceline"} <= set(reg.initializers)
    assert "qss" in reg.solvers
    assert {"builtin", "tum", "csv"} <= set(reg.track_providers)
    assert {"f1", "roboracer", "tum-racecar"} <= set(reg.vehicles)
    assert reg.origin[("initializers", "cl")] == "initializers.centerline"
    assert set(BUILTIN_PLUGINS) >= {reg.origin[("solvers", "qss")]}


def test_example_third_party_plugin_is_discovered():
    """examples/racebench-shortest is installed by the README's install command."""
    reg = load_registry()
    assert "shortest" in reg.initializers and "f1-lowdrag" in reg.vehicles
    assert reg.origin[("initializers", "shortest")] == "shortest"
    assert "shortest" in reg.third_party


def fake_distribution(folder, ep_value):
    dist = folder / "broken_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[racebench]\nbroken = {ep_value}\n")


def test_plugin_that_fails_to_import_is_reported_and_rest_works(tmp_path, monkeypatch):
    fake_distribution(tmp_path, "racebench_no_such_module.plugin")
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = load_registry()
    assert "broken" in reg.failed and "ModuleNotFoundError" in reg.failed["broken"]
    assert "cl" in reg.initializers and "qss" in reg.solvers


class Duplicate:
    @hookimpl
    def racebench_initializers(self):
        return [Centerline()]


def test_name_collision_names_both_plugins():
    with pytest.raises(PluginError, match=r"'cl' is registered twice: by plugin '.*centerline' and by plugin 'dup'"):
        load_registry(extra_plugins={"dup": Duplicate()})


def test_unknown_names_list_the_known_ones():
    reg = load_registry()
    with pytest.raises(InputError, match=r"unknown initializer 'nope' \(known: .*cl"):
        reg.get("initializers", "nope")
    with pytest.raises(InputError, match=r"unknown vehicle 'tractor'"):
        reg.vehicle("tractor")


class Misspelled:
    @hookimpl
    def racebench_initialisers(self):  # British spelling: no such hook
        return []


def test_a_misspelled_hook_is_an_error_naming_it():
    with pytest.raises(PluginError, match="racebench_initialisers"):
        load_registry(extra_plugins={"typo": Misspelled()})


class NoGenerate:
    name = "half"
    description = "an initializer without generate()"
    options = ()

    def skip_reason(self, track, vehicle):
        return None


class OldSignature(NoGenerate):
    name = "old"

    def generate(self, track, vehicle):
        return None


class Broken:
    @hookimpl
    def racebench_initializers(self):
        return [NoGenerate(), OldSignature()]


def test_objects_that_break_the_protocol_are_reported_with_the_plugin():
    reg = load_registry(extra_plugins={"broken-init": Broken()})
    assert "half" not in reg.initializers and "old" not in reg.initializers
    assert "generate() must take 3 arguments" in reg.failed["broken-init"]
    assert "cl" in reg.initializers


def test_plugins_add_commands():
    reg = load_registry()
    assert "dataset" in reg.commands and reg.origin[("commands", "dataset")] == "commands.dataset"
