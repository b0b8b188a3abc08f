"""Dataset files: one set per track in ``racebench.data.dataset_dir()`` (or ``--out``).

``<Track>.csv``   the expert line on the track grid: ``s_m, x_m, y_m`` (reference line c(s)),
                  ``kappa_radpm``, ``w_left_m, w_right_m``, ``d_m`` (expert offset, clipped to the
                  corridor), ``d_spread_m`` (lap-to-lap standard deviation), ``n_laps``,
                  ``measured`` (1, or 0 where bridged over a layout change), ``x_race_m,
                  y_race_m`` (the expert line itself);
``<Track>.json``  metadata: source, season, event, driver, laps used and rejected (with reasons),
                  transform, residuals, quality;
``<Track>.laps.csv`` the registered points of the laps used: ``lap, x_m, y_m, s_m, d_m``.
The format is described in ``docs/dataset.md``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from racebench.data import dataset_dir
from racebench.errors import InputError
from racebench.track import Track

FORMAT = "racebench-expert-line"
VERSION = 1
LINE_COLUMNS = ("s_m", "x_m", "y_m", "kappa_radpm", "w_left_m", "w_right_m", "d_m", "d_spread_m",
                "n_laps", "measured", "x_race_m", "y_race_m")
LAP_COLUMNS = ("lap", "x_m", "y_m", "s_m", "d_m")


@dataclass
class ExpertDataset:
    """One track's dataset as read back from its files."""

    name: str
    columns: dict[str, np.ndarray]
    meta: dict
    laps: dict[str, np.ndarray] | None
    """Registered lap points by column, or None without a ``.laps.csv``."""


def paths(name: str, directory: Path | str | None = None) -> tuple[Path, Path, Path]:
    root = Path(directory) if directory else dataset_dir()
    return root / f"{name}.csv", root / f"{name}.json", root / f"{name}.laps.csv"


def write_dataset(name: str, columns: dict[str, np.ndarray], meta: dict, laps: dict[str, np.ndarray],
                  directory: Path | str | None = None) -> Path:
    """Write the three files of one track; returns the ``.csv`` path."""
    line_path, meta_path, laps_path = paths(name, directory)
    line_path.parent.mkdir(parents=True, exist_ok=True)
    missing = [c for c in LINE_COLUMNS if c not in columns]
    if missing:
        raise ValueError(f"dataset columns missing: {missing}")
    _write_csv(line_path, LINE_COLUMNS, columns,
               f"{FORMAT} v{VERSION}: expert line of {name} on its TUM reference line (docs/dataset.md)")
    _write_csv(laps_path, LAP_COLUMNS, laps, f"{FORMAT} v{VERSION}: registered lap points of {name}")
    meta = {"format": FORMAT, "version": VERSION, "track": name, **meta}
    meta_path.write_text(json.dumps(meta, indent=1, default=_json_default) + "\n")
    return line_path


def _write_csv(path: Path, cols, data: dict[str, np.ndarray], title: str) -> None:
    arr = np.column_stack([np.asarray(data[c], float) for c in cols])
    tmp = path.with_suffix(path.suffix + ".partial")
    np.savetxt(tmp, arr, delimiter=",", fmt="%.9g", header=f"{title}\n" + ",".join(cols), comments="# ")
    tmp.replace(path)


def _json_default(obj):
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def read_dataset(name: str, directory: Path | str | None = None) -> ExpertDataset | None:
    """The dataset of one track, or None if it has no ``.csv`` file there."""
    line_path, meta_path, laps_path = paths(name, directory)
    if not line_path.is_file():
        return None
    columns = _read_csv(line_path, LINE_COLUMNS)
    meta = {}
    if meta_path.is_file():
        try:
            meta = json.loads(meta_path.read_text())
        except json.JSONDecodeError as exc:
            raise InputError(f"{meta_path}: not valid JSON: {exc.msg} at line {exc.lineno}") from None
    laps = _read_csv(laps_path, LAP_COLUMNS) if laps_path.is_file() else None
    return ExpertDataset(name=name, columns=columns, meta=meta, laps=laps)


def _read_csv(path: Path, expected) -> dict[str, np.ndarray]:
    header = None
    with path.open() as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            header = line.lstrip("# ").strip()
    cols = header.split(",") if header else []
    if tuple(cols) != tuple(expected):
        raise InputError(f"{path}: expected columns {','.join(expected)}, found {header!r}")
    try:
        arr = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    except ValueError as exc:
        raise InputError(f"{path}: unreadable numbers ({exc})") from None
    if arr.shape[1] != len(cols) or not len(arr):
        raise InputError(f"{path}: expected {len(cols)} columns of numbers")
    return {c: arr[:, i] for i, c in enumerate(cols)}


def load_expert_line(track: Track, name: str, directory: Path | str | None = None) -> np.ndarray | None:
    """The expert line d(s) of ``name`` on ``track``'s grid, or None if the dataset lacks it.

    The same grid is used as stored; any other step is served by projecting the expert line's
    own points onto the track (periodic cubic spline of d over s).
    """
    ds = read_dataset(name, directory)
    if ds is None:
        return None
    cols = ds.columns
    line_path = paths(name, directory)[0]
    length = float(ds.meta.get("track_length_m", cols["s_m"][-1] + (cols["s_m"][1] - cols["s_m"][0])))
    if abs(length - track.length_m) > 0.005 * track.length_m:
        raise InputError(f"{line_path}: built on a reference line {length:.1f} m long, but track "
                         f"{track.name} is {track.length_m:.1f} m: rebuild with 'bench dataset build'")
    if len(cols["d_m"]) == track.n_points and np.allclose(cols["s_m"], track.s_m, atol=1e-3):
        return cols["d_m"].copy()
    d = track.offsets_of_line(cols["x_race_m"], cols["y_race_m"])
    return np.clip(d, -track.w_right_m, track.w_left_m)
