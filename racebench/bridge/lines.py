"""Rebuild a :class:`~racebench.raceline.Raceline` from a stored line's columns.

A results line file holds ``s_m`` (the track's arc length), ``d_m``, ``vx_mps``, ``ax_mps2``
and more on the grid its solver used, which may be coarser than the track's (mintime resamples).
The track is resampled to that grid, checked point by point, and the line put on it.
"""

from __future__ import annotations

import numpy as np

from racebench.errors import InputError
from racebench.raceline import Raceline
from racebench.track import Track


def raceline_from_columns(track: Track, columns, lap_time_s: float | None = None, *,
                          tol_m: float = 1e-3) -> Raceline:
    """The line of ``columns`` (a mapping of arrays: s_m, d_m, vx_mps, optional ax_mps2)."""
    for name in ("s_m", "d_m", "vx_mps"):
        if name not in columns:
            raise InputError(f"line columns: missing '{name}'")
    s = np.asarray(columns["s_m"], float)
    if len(s) != track.n_points:
        track = track.resampled(track.length_m / len(s))
    if len(s) != track.n_points or np.max(np.abs(track.s_m - s)) > tol_m:
        raise InputError(f"line columns: s_m does not lie on a grid of track {track.name} "
                         f"({len(s)} points, the track {track.n_points} at {track.step_m:.3f} m)")
    ax = columns["ax_mps2"] if "ax_mps2" in columns else None
    return Raceline(track, np.asarray(columns["d_m"], float)).with_speed(
        np.asarray(columns["vx_mps"], float), None if ax is None else np.asarray(ax, float), lap_time_s)
