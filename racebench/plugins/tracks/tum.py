"""``tum:<Name>``: the TUM racetrack-database circuits (:mod:`racebench.tumdb`)."""

from __future__ import annotations

from racebench import hookimpl
from racebench.track import Track
from racebench.errors import InputError
from racebench.tumdb import NOT_INSTALLED, database_dir, load_track, track_names


class TumTracks:
    namespace = "tum"

    def names(self) -> list[str]:
        if database_dir() is None:
            raise InputError(NOT_INSTALLED)
        return track_names()

    def describe(self, name: str) -> str:
        return "TUM racetrack database (vehicle: f1)"

    def load(self, name: str, step_m: float) -> Track:
        return load_track(name, step_m)


@hookimpl
def racebench_track_providers():
    return [TumTracks()]
