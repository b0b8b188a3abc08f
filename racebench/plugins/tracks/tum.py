"""TUM racetrack-database tracks (``tum:<Name>``), with TUM's raceline and the expert line.

Reads ``tracks/<Name>.csv`` (``# x_m,y_m,w_tr_right_m,w_tr_left_m``) from the first data root
that has ``tracks/tum-racetrack-database`` (``$RACEBENCH_DATA``, then the user cache, where
``bench tracks fetch tum`` puts the database). Where ``racelines/<Name>.csv`` exists, it becomes
the track's ``tum-raceline`` line; where the expert-raceline dataset has the track, its line
becomes ``gt``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from racebench import hookimpl
from racebench.data import find_data
from racebench.errors import InputError
from racebench.track import Track, read_numeric_csv, read_track_csv

DB_RELATIVE = "tracks/tum-racetrack-database"


def database_dir() -> Path | None:
    return find_data(DB_RELATIVE)


def line_offsets(track: Track, x_m, y_m) -> np.ndarray:
    """A closed line given by points, as d(s) on the track's grid (periodic cubic spline)."""
    s, d = track.to_frenet(x_m, y_m)
    order = np.argsort(s)
    s, d = s[order], d[order]
    keep = np.diff(s, append=s[0] + track.length_m) > 1e-6
    s, d = s[keep], d[keep]
    spline = CubicSpline(np.append(s, s[0] + track.length_m), np.append(d, d[0]), bc_type="periodic")
    return spline(np.where(track.s_m < s[0], track.s_m + track.length_m, track.s_m))


class TumTracks:
    namespace = "tum"

    def names(self) -> list[str]:
        root = database_dir()
        return sorted(p.stem for p in (root / "tracks").glob("*.csv")) if root else []

    def load(self, name: str, step_m: float) -> Track:
        root = database_dir()
        if root is None:
            raise InputError(
                "the TUM racetrack database is not installed: set RACEBENCH_DATA or run "
                "'bench tracks fetch tum'"
            )
        path = root / "tracks" / f"{name}.csv"
        if not path.is_file():
            raise InputError(f"unknown TUM track '{name}' (known: {', '.join(self.names())})")
        track = read_track_csv(path, name=f"tum:{name}", step_m=step_m, vehicle="f1")
        raceline = root / "racelines" / f"{name}.csv"
        if raceline.is_file():
            xy = read_numeric_csv(raceline, n_cols=2)
            track.lines["tum-raceline"] = line_offsets(track, xy[:, 0], xy[:, 1])
        expert = _expert_line(track, name)
        if expert is not None:
            track.lines["gt"] = expert
        return track


def _expert_line(track: Track, name: str) -> np.ndarray | None:
    """The expert line d(s) from the dataset, if it has this track (see racebench.dataset)."""
    try:
        from racebench.dataset.files import load_expert_line
    except ImportError:
        return None
    return load_expert_line(track, name)


@hookimpl
def racebench_track_providers():
    return [TumTracks()]
