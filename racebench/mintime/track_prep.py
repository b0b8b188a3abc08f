"""The reference line as the reference implementation prepares it (``track_prep=tum``).

TUM's opt_mintime does not solve on the track as given: it interpolates the reference line
linearly at 1 m, fits a periodic smoothing B-spline through it (order 3, smoothing factor
10 m², the summed squared distance the spline may keep from the points), samples that spline
at N = ⌈L/h⌉ points evenly spaced in the spline's own parameter (close to, not exactly, arc
length), takes κ from finite differences of the headings of the chords between neighbouring
points (over ±1 point at a 3 m step), and integrates with exactly h per interval, so its lap
is N·h long rather than L. This module does the same with scipy, from the line racebench
loaded (already smoothed below ~10 m wavelength, :meth:`racebench.track.Track.from_points`),
not from the raw file.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from racebench.raceline import Raceline
from racebench.track import Track

PREP_STEP_M = 1.0
"""The linear interpolation step before the spline fit [m] (the reference's stepsize_prep)."""
SMOOTHING_M2 = 10.0
"""The spline's smoothing factor [m²] (the reference's s_reg)."""


def tum_track(track: Track, step_m: float) -> Track:
    """``track`` re-fitted, resampled and given κ as the reference prepares its line."""
    from scipy.interpolate import splev, splprep

    n_prep = max(int(np.ceil(track.length_m / PREP_STEP_M)), 8)
    s_prep = np.arange(n_prep) * (track.length_m / n_prep)
    x, y = track.position(s_prep)
    tck, _u = splprep([np.append(x, x[0]), np.append(y, y[0])], k=3, s=SMOOTHING_M2, per=1)
    dense = np.array(splev(np.linspace(0.0, 1.0, 4 * n_prep + 1), tck)).T
    length = float(np.sum(np.hypot(*np.diff(dense, axis=0).T)))
    n = int(np.ceil(length / step_m))
    px, py = (np.asarray(c)[:-1] for c in splev(np.linspace(0.0, 1.0, n + 1), tck))
    s_old, d_old = track.to_frenet(px, py, path=True)
    w_left = track.interp(track.w_left_m, s_old) - d_old
    w_right = track.interp(track.w_right_m, s_old) + d_old
    new = Track.from_grid(px, py, w_right, w_left, length_m=n * step_m, name=track.name,
                          vehicle=track.vehicle, source=track.source, meta=track.meta, check_borders=False)
    return dataclasses.replace(new, kappa_radpm=chord_curvature(px, py))


def chord_curvature(x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """κ [rad/m] of a closed polyline: heading of the chord p[i−1] → p[i+1] at each point,
    then its central difference over the arc length between the neighbours."""
    p = np.column_stack([x_m, y_m])
    chord = np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)
    psi = np.arctan2(chord[:, 1], chord[:, 0])
    seg = np.hypot(*np.diff(np.vstack([p, p[:1]]), axis=0).T)  # seg[i]: p[i] → p[i+1]
    dpsi = np.angle(np.exp(1j * (np.roll(psi, -1) - np.roll(psi, 1))))
    return dpsi / (seg + np.roll(seg, 1))


def seed_on_track(track: Track, seed: Raceline) -> Raceline:
    """The seed's line on another reference line of the same circuit (its points projected)."""
    x, y = seed.track.to_cartesian(seed.track.s_m, seed.d_m)
    return Raceline(track, track.offsets_of_line(x, y))
