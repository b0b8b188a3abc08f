"""Cleaning one lap's positions: raw fixes versus interpolated points, and duplicates.

FastF1 (and so TracingInsights) lap files interleave the raw position fixes (~3.7 Hz, whole
numbers of 1/10 m) with positions interpolated onto the car-data timeline. The interpolated
points lie close to the chord between neighbouring fixes, so they add no information and pull
the line inside corners; ``keep="raw"`` drops them (the measurement behind this default is in
``docs/dataset.md``). Where a lap is (nearly) all whole numbers or has almost none, raw fixes
cannot be told apart and every point is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racebench.dataset.choices import KEEP_MODES
from racebench.dataset.model import LapPositions
from racebench.errors import InputError

MIN_DISTINCT_M = 0.05
"""Consecutive points closer than this (m) are duplicates; the first one is kept."""


@dataclass
class CleanLap:
    """A cleaned lap in the source's units, with what was removed."""

    driver: str
    lap: int
    x: np.ndarray
    y: np.ndarray
    file: str
    n_points: int
    n_raw: int | None
    """Raw fixes found (None: cannot tell raw from interpolated in this lap)."""
    n_duplicates: int
    kept: str
    """``raw`` or ``all`` (what was actually kept)."""

    @property
    def xy(self) -> np.ndarray:
        return np.column_stack([self.x, self.y])


def raw_fix_mask(lap: LapPositions) -> np.ndarray | None:
    """Which points are raw fixes: the source's flags, else whole numbers in both x and y."""
    if lap.raw is not None:
        return lap.raw
    whole = (lap.x == np.round(lap.x)) & (lap.y == np.round(lap.y))
    share = whole.mean()
    if share > 0.9 or share < 0.2:
        return None
    return whole


def clean_lap(lap: LapPositions, keep: str = "raw", units_m: float | None = 0.1) -> CleanLap:
    """Drop interpolated points (``keep="raw"``) and consecutive duplicates."""
    if keep not in KEEP_MODES:
        raise InputError(f"keep must be one of {', '.join(KEEP_MODES)} (got '{keep}')")
    raw = raw_fix_mask(lap)
    mask = raw if (keep == "raw" and raw is not None) else np.ones(len(lap.x), bool)
    x, y = lap.x[mask], lap.y[mask]
    tol = MIN_DISTINCT_M / (units_m or 1.0)
    step = np.hypot(np.diff(x), np.diff(y))
    distinct = np.r_[True, step >= tol]
    x, y = x[distinct], y[distinct]
    if len(x) < 20:
        raise InputError(f"{lap.file}: only {len(x)} distinct position points after cleaning")
    return CleanLap(driver=lap.driver, lap=lap.lap, x=x, y=y, file=lap.file, n_points=len(lap.x),
                    n_raw=None if raw is None else int(raw.sum()), n_duplicates=int((~distinct).sum()),
                    kept="raw" if (keep == "raw" and raw is not None) else "all")


def path_length(xy: np.ndarray) -> float:
    """Length of the polyline through the points (their units)."""
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())
