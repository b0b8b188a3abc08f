"""Training laps from the expert-raceline dataset (``bench dataset build``).

Each dataset track becomes a :class:`Track` on the dataset's 2.0 m grid plus its expert line and
its minimum-curvature line for a vehicle ``width_m`` wide (the residual variant's input). Where
the TUM database is installed the track is built from it exactly as the ``tum`` plugin builds it
(so training, Table I and ``bench run`` see the same numbers); otherwise from the reference-line
points stored in the dataset file.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from racebench.data import dataset_dir, find_data
from racebench.dataset.files import load_expert_line, paths, read_dataset
from racebench.errors import InputError
from racebench.f1nn.features import LapArrays
from racebench.f1nn.select import fingerprint
from racebench.mincurv import min_curvature
from racebench.track import Track, read_track_csv

TUM_DB = "tracks/tum-racetrack-database"

F1_WIDTH_M = 2.5
"""The F1 vehicle's optimization width [m]: the mc line and the corridor clip for training."""


@dataclass(frozen=True)
class ExpertTrack:
    """A dataset track: its reference line, the expert line and the mc line on its grid."""

    name: str
    track: Track
    d_expert_m: np.ndarray
    d_mc_m: np.ndarray

    def lap(self) -> LapArrays:
        t = self.track
        return LapArrays(self.name, t.kappa_radpm, t.w_left_m, t.w_right_m, self.d_mc_m, self.d_expert_m)

    def fingerprint(self) -> list[float]:
        """See :func:`racebench.f1nn.select.fingerprint`: recognizes this track under another name."""
        return fingerprint(self.track)


def dataset_names(directory: Path | str | None = None) -> list[str]:
    """Tracks with a dataset ``.csv`` in ``directory`` (default: ``racebench.data.dataset_dir()``)."""
    root = Path(directory) if directory else dataset_dir()
    return sorted(p.stem for p in root.glob("*.csv") if not p.name.endswith(".laps.csv"))


def dataset_hash(names: list[str], directory: Path | str | None = None) -> str:
    """sha256 (first 16 hex digits) over the named tracks' line files, in name order."""
    h = hashlib.sha256()
    for name in sorted(names):
        h.update(name.encode())
        h.update(paths(name, directory)[0].read_bytes())
    return h.hexdigest()[:16]


def load_expert_track(name: str, directory: Path | str | None = None, width_m: float = F1_WIDTH_M) -> ExpertTrack:
    """One dataset track; InputError naming the file if it is missing or unusable."""
    ds = read_dataset(name, directory)
    where = paths(name, directory)[0]
    if ds is None:
        raise InputError(f"{where}: no dataset file (run 'bench dataset build')")
    c = ds.columns
    step = float(c["s_m"][1] - c["s_m"][0])
    track = _tum_track(name, step)
    if track is not None:
        d = load_expert_line(track, name, directory)
    else:
        length = float(ds.meta.get("track_length_m", c["s_m"][-1] + step))
        track = Track.from_grid(c["x_m"], c["y_m"], c["w_right_m"], c["w_left_m"], length_m=length,
                                name=f"tum:{name}", vehicle="f1", source=str(where))
        d = c["d_m"].copy()
    return ExpertTrack(name, track, d, min_curvature(track, width_m).d_m)


def _tum_track(name: str, step_m: float) -> Track | None:
    """The TUM database track as the ``tum`` plugin loads it, or None if not installed."""
    root = find_data(TUM_DB)
    path = root / "tracks" / f"{name}.csv" if root else None
    if path is None or not path.is_file():
        return None
    return read_track_csv(path, name=f"tum:{name}", step_m=step_m, vehicle="f1")


def load_expert_tracks(names: list[str] | None = None, directory: Path | str | None = None,
                       width_m: float = F1_WIDTH_M) -> list[ExpertTrack]:
    names = dataset_names(directory) if names is None else names
    if not names:
        raise InputError(f"{Path(directory) if directory else dataset_dir()}: no expert dataset files "
                         f"(run 'bench dataset build')")
    return [load_expert_track(n, directory, width_m) for n in names]
