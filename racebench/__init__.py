"""racebench: a benchmark harness for racing-trajectory optimization.

The public API is small: the track model, lines, vehicles, the plugin types and the hook marker.
"""

import pluggy

from racebench.errors import InputError, PluginError, RacebenchError, SkipRun
from racebench.raceline import Raceline
from racebench.track import Track, read_track_csv
from racebench.types import Initializer, SolverResult, Solver, TrackProvider
from racebench.vehicle import Tyre, Vehicle, load_vehicle

__version__ = "0.1.0"

hookimpl = pluggy.HookimplMarker("racebench")
"""Decorate a plugin's hook functions with this marker."""

__all__ = [
    "InputError", "Initializer", "PluginError", "Raceline", "RacebenchError", "SkipRun", "Solver",
    "SolverResult", "Track", "TrackProvider", "Tyre", "Vehicle", "hookimpl", "load_vehicle",
    "read_track_csv",
]
