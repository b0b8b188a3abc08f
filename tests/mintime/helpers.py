"""Shared helpers and fixtures of the mintime tests (imported by conftest and the plugin test)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from racebench.track import Track
from racebench.vehicle import load_vehicle

VEHICLES = Path(__file__).resolve().parents[2] / "racebench" / "plugins" / "vehicles"


def data_root() -> Path | None:
    root = os.environ.get("RACEBENCH_DATA")
    if root and (Path(root) / "tracks" / "tum-racetrack-database").is_dir():
        return Path(root)
    here = Path(__file__).resolve().parents[3] / "shared" / "data"
    return here if (here / "tracks" / "tum-racetrack-database").is_dir() else None


def circle(radius_m: float, half_width_m: float, step_m: float, name: str = "circle") -> Track:
    """A counter-clockwise circle of constant width, points exactly on it (no smoothing)."""
    n = int(round(2 * np.pi * radius_m / step_m))
    th = np.arange(n) * 2 * np.pi / n
    w = np.full(n, half_width_m)
    return Track.from_grid(radius_m * np.cos(th), radius_m * np.sin(th), w, w.copy(),
                           length_m=2 * np.pi * radius_m, name=name)


@pytest.fixture(scope="session")
def tum_racecar():
    return load_vehicle(VEHICLES / "tum-racecar.toml")


@pytest.fixture(scope="session")
def f1():
    return load_vehicle(VEHICLES / "f1.toml")


@pytest.fixture(scope="session")
def roboracer():
    return load_vehicle(VEHICLES / "roboracer.toml")


@pytest.fixture(scope="session")
def tum_track():
    """load(name) → the TUM track on a 2 m grid (what the runner gives a solver by default)."""
    root = data_root()
    if root is None:
        pytest.fail("the shared data folder is missing: set RACEBENCH_DATA to ../shared/data")
    os.environ["RACEBENCH_DATA"] = str(root)
    from racebench.plugins.tracks.tum import TumTracks

    cache: dict[str, Track] = {}

    def load(name: str) -> Track:
        if name not in cache:
            cache[name] = TumTracks().load(name, 2.0)
        return cache[name]

    return load
