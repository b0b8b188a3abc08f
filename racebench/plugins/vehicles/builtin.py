"""The built-in vehicles: TOML files beside this module (``f1``, ``roboracer``, ``tum-racecar``)."""

from pathlib import Path

from racebench import hookimpl


@hookimpl
def racebench_vehicles():
    return sorted(Path(__file__).parent.glob("*.toml"))
