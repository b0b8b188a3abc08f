"""Shared fixtures: the data folder (found as the CLI finds it), small synthetic tracks, vehicles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from racebench.data import root_of
from racebench.track import Track
from racebench.tumdb import DB_RELATIVE
from racebench.vehicle import load_vehicle

VEHICLES = Path(__file__).resolve().parents[1] / "racebench" / "plugins" / "vehicles"


def data_root() -> Path | None:
    """The data root that holds the TUM database, in racebench.data's lookup order (what the CLI
    reads: $RACEBENCH_DATA, the user cache, ../shared/data beside the checkout)."""
    return root_of(DB_RELATIVE)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    root = data_root()
    if root is None:
        pytest.fail("the shared data folder is missing: put it at ../shared/data or set RACEBENCH_DATA")
    return root


@pytest.fixture(scope="session", autouse=True)
def _session_cache(tmp_path_factory):
    """Module- and session-scoped fixtures write to a cache of this test session, never the user's."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("RACEBENCH_CACHE", str(tmp_path_factory.mktemp("session-cache")))
        yield


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path_factory, monkeypatch):
    """Each test gets its own user cache; the data is found in the lookup order, as the CLI finds it."""
    monkeypatch.setenv("RACEBENCH_CACHE", str(tmp_path_factory.mktemp("cache")))


def circle_points(radius_m: float, n: int = 400, half_width_m: float = 5.0):
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    x, y = radius_m * np.cos(phi), radius_m * np.sin(phi)
    w = np.full(n, half_width_m)
    return x, y, w, w


@pytest.fixture
def circle_track() -> Track:
    return Track.from_points(*circle_points(100.0), name="circle", step_m=2.0)


@pytest.fixture(scope="session")
def f1():
    return load_vehicle(VEHICLES / "f1.toml")


@pytest.fixture(scope="session")
def roboracer():
    return load_vehicle(VEHICLES / "roboracer.toml")


@pytest.fixture(scope="session")
def tum_racecar():
    """The reference implementation's parameter set (shared/reference/tum-mintime.md)."""
    return load_vehicle(VEHICLES / "tum-racecar.toml")


@pytest.fixture(scope="session")
def tum_track(shared_data):
    """load(name) → the TUM track on a 2 m grid (what the runner gives a solver by default), cached."""
    from racebench.plugins.tracks.tum import TumTracks

    cache: dict[str, Track] = {}

    def load(name: str) -> Track:
        if name not in cache:
            cache[name] = TumTracks().load(name, 2.0)
        return cache[name]

    return load


@pytest.fixture
def tum_archive(shared_data):
    """Makes a zip laid out like GitHub's archive of the TUM database (top folder + tracks/racelines)."""
    import zipfile

    def make(path, tracks=("Monza", "Spa")):
        db = shared_data / "tracks" / "tum-racetrack-database"
        with zipfile.ZipFile(path, "w") as z:
            for name in tracks:
                z.write(db / "tracks" / f"{name}.csv", f"racetrack-database-master/tracks/{name}.csv")
                z.write(db / "racelines" / f"{name}.csv", f"racetrack-database-master/racelines/{name}.csv")
            z.write(db / "LICENSE", "racetrack-database-master/LICENSE")
            z.writestr("racetrack-database-master/README.md", "readme")
        return path

    return make


@pytest.fixture
def no_data(monkeypatch, tmp_path):
    """A machine without the data: no $RACEBENCH_DATA, an empty cache, no folder beside the checkout."""
    import racebench.data

    monkeypatch.delenv("RACEBENCH_DATA", raising=False)
    monkeypatch.setattr(racebench.data, "BESIDE_CHECKOUT", tmp_path / "no-shared-data")
