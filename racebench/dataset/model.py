"""What a telemetry source hands to the pipeline: a session's lap timing and per-lap positions."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from racebench.errors import InputError

if TYPE_CHECKING:  # pandas is imported where a timing table is made: telemetry plugins register without it
    import pandas as pd

TIMING_COLUMNS: dict[str, str] = {
    "driver": "three-letter driver code",
    "lap": "lap number",
    "lap_time_s": "lap time (NaN where not recorded)",
    "compound": "tyre compound (SOFT, MEDIUM, HARD, INTERMEDIATE, WET) or None",
    "stint": "stint number or NaN",
    "track_status": "track-status codes seen during the lap ('1' = green) or None",
    "pit_in": "True for an in-lap, None where unknown",
    "pit_out": "True for an out-lap, None where unknown",
    "accurate": "timing marked accurate (FastF1 IsAccurate), None where unknown",
    "deleted": "lap time deleted (track limits), None where unknown",
    "rainfall": "rain during the lap, None where unknown",
    "gap_ahead_s": "time to the car ahead at the line, NaN where unknown",
    "gap_behind_s": "time to the car behind at the line, NaN where unknown",
    "position": "race position or NaN",
}
"""Columns of :attr:`Session.timing`, one row per lap; unknown values are None/NaN."""

_FLOAT = ("lap_time_s", "stint", "gap_ahead_s", "gap_behind_s", "position")
_FLAGS = ("pit_in", "pit_out", "accurate", "deleted", "rainfall")


def timing_frame(rows: list[dict]) -> pd.DataFrame:
    """A timing table with every column of :data:`TIMING_COLUMNS`, missing values as None/NaN."""
    import pandas as pd

    df = pd.DataFrame(rows, columns=list(TIMING_COLUMNS))
    df["driver"] = df["driver"].astype(str)
    df["lap"] = df["lap"].astype(int)
    for col in _FLOAT:
        df[col] = pd.to_numeric(df[col], errors="coerce").astype(float)
    for col in _FLAGS:
        df[col] = df[col].map(_flag).astype(object)
    for col in ("compound", "track_status"):
        df[col] = df[col].map(lambda v: None if v is None or (isinstance(v, float) and np.isnan(v))
                              or str(v).strip() in ("", "None", "nan") else str(v).strip())
    return df.reset_index(drop=True)


def _flag(value) -> bool | None:
    """True/False from booleans, numbers and strings; None for missing ('None', NaN, '')."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("", "none", "nan", "null", "nat"):
        return None
    if text in ("true", "1", "yes"):
        return True
    if text in ("false", "0", "no"):
        return False
    return True  # e.g. a pit time stamp: the event happened


@dataclass
class LapPositions:
    """One lap's position trace in the source's own frame and units, in time order."""

    driver: str
    lap: int
    x: np.ndarray
    y: np.ndarray
    raw: np.ndarray | None
    """True where a point is a raw position fix; None where the source cannot tell."""
    file: str
    """Where the positions came from (named in every error and rejection)."""


def lap_positions(driver: str, lap: int, x, y, file: str, raw=None) -> LapPositions:
    """Validated :class:`LapPositions`: equal lengths, numbers, all finite, enough points."""
    try:
        xa = np.asarray(x, dtype=float).ravel()
        ya = np.asarray(y, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{file}: x/y hold values that are not numbers") from None
    if len(xa) != len(ya):
        raise InputError(f"{file}: x has {len(xa)} values but y has {len(ya)}")
    for label, arr in (("x", xa), ("y", ya)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if len(bad):
            raise InputError(f"{file}: {label}[{bad[0]}] is not a finite number ({arr[bad[0]]}); "
                             f"{len(bad)} such values")
    if len(xa) < 20:
        raise InputError(f"{file}: only {len(xa)} position points (a lap needs at least 20)")
    raw_mask = None if raw is None else np.asarray(raw, dtype=bool).ravel()
    if raw_mask is not None and len(raw_mask) != len(xa):
        raise InputError(f"{file}: raw-fix flags have {len(raw_mask)} values, positions {len(xa)}")
    return LapPositions(driver=driver, lap=int(lap), x=xa, y=ya, raw=raw_mask, file=str(file))


@dataclass
class Session:
    """One session of one circuit as a source offers it: timing of every lap, positions on demand."""

    track: str
    """TUM track name (``Sakhir``)."""
    source: str
    location: str
    season: int | None
    event: str
    session: str
    units_m: float | None
    """Metres per position unit (0.1 for FastF1/TracingInsights), None where unknown."""
    timing: pd.DataFrame
    load_lap: Callable[[str, int], LapPositions]
    """``load_lap(driver, lap)``; raises InputError naming the file when a lap cannot be read."""
    notes: list[str] = field(default_factory=list)
    """What the source had to infer or could not check (recorded in the dataset metadata)."""


def gaps_at_line(drivers, lap_end_s) -> tuple[np.ndarray, np.ndarray]:
    """Time to the previous and the next car (any other driver) crossing the line, per lap.

    ``lap_end_s`` are session times (s) at which each lap ended; NaN where unknown. Returns
    (gap_ahead_s, gap_behind_s) aligned with the input, NaN where there is no other car.
    """
    drivers = np.asarray(drivers, dtype=str)
    t = np.asarray(lap_end_s, dtype=float)
    ahead = np.full(len(t), np.nan)
    behind = np.full(len(t), np.nan)
    for drv in np.unique(drivers):
        mine = drivers == drv
        others = np.sort(t[~mine & np.isfinite(t)])
        if not len(others):
            continue
        tm = t[mine]
        idx = np.searchsorted(others, tm)
        prev = np.where(idx > 0, others[np.maximum(idx - 1, 0)], np.nan)
        nxt = np.where(idx < len(others), others[np.minimum(idx, len(others) - 1)], np.nan)
        ahead[mine] = np.where(np.isfinite(tm), tm - prev, np.nan)
        behind[mine] = np.where(np.isfinite(tm), nxt - tm, np.nan)
    return ahead, behind
