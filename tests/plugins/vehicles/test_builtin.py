"""Built-in vehicles are TOML files registered through the vehicles hook."""

from racebench.plugins.vehicles.builtin import racebench_vehicles
from racebench.vehicle import load_vehicle


def test_every_builtin_toml_is_valid():
    paths = racebench_vehicles()
    assert {p.stem for p in paths} >= {"f1", "roboracer", "tum-racecar"}
    for p in paths:
        assert load_vehicle(p).name == p.stem
