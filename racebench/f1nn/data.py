"""Training laps from the expert-raceline dataset (``bench dataset build``).

Each dataset track becomes a :class:`Track` on the dataset's own 2.0 m grid (the same reference
line the ``tum`` plugin builds) plus its expert line and, for the residual variant, its
minimum-curvature line for a vehicle ``width_m`` wide.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from racebench.data import dataset_dir
from racebench.dataset.files import paths, read_dataset
from racebench.errors import InputError
from racebench.f1nn.features import LapArrays
from racebench.mincurv import min_curvature
from racebench.track import Track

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
        from racebench.f1nn.select import fingerprint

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
    length = float(ds.meta.get("track_length_m", c["s_m"][-1] + step))
    track = Track.from_grid(c["x_m"], c["y_m"], c["w_right_m"], c["w_left_m"], length_m=length,
                            name=f"tum:{name}", vehicle="f1", source=str(where))
    d_mc = min_curvature(track, width_m).d_m
    return ExpertTrack(name, track, c["d_m"].copy(), d_mc)


def load_expert_tracks(names: list[str] | None = None, directory: Path | str | None = None,
                       width_m: float = F1_WIDTH_M) -> list[ExpertTrack]:
    names = dataset_names(directory) if names is None else names
    if not names:
        raise InputError(f"{Path(directory) if directory else dataset_dir()}: no expert dataset files "
                         f"(run 'bench dataset build')")
    return [load_expert_track(n, directory, width_m) for n in names]
