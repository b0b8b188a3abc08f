"""Helpers of the mintime tests (fixtures live in tests/conftest.py)."""

from __future__ import annotations

import numpy as np

from racebench.track import Track


def circle(radius_m: float, half_width_m: float, step_m: float, name: str = "circle") -> Track:
    """A counter-clockwise circle of constant width, points exactly on it (no smoothing)."""
    n = int(round(2 * np.pi * radius_m / step_m))
    th = np.arange(n) * 2 * np.pi / n
    w = np.full(n, half_width_m)
    return Track.from_grid(radius_m * np.cos(th), radius_m * np.sin(th), w, w.copy(),
                           length_m=2 * np.pi * radius_m, name=name)


def centerline_start(tr) -> np.ndarray:
    """The transcription vector of ``tr``'s initial point from the centerline (its configured seed mode)."""
    from racebench.mintime.solve import initial_point
    from racebench.raceline import Raceline

    init = initial_point(tr, Raceline(tr.grid.track, np.zeros(tr.grid.n)), tr.cfg)
    return tr.pack(init.x, init.u, init.xc, init.gamma_c)
