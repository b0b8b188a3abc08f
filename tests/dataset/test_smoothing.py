"""Corridor-constrained smoothing: long waves pass, short wiggles go, borders hold."""

import numpy as np
import pytest

from racebench.dataset.smoothing import corridor_bounds, smooth_in_corridor
from racebench.track import Track


def _wave(track, wavelength_m, amplitude_m=1.0):
    n_waves = round(track.length_m / wavelength_m)
    return amplitude_m * np.sin(2 * np.pi * n_waves * track.s_m / track.length_m), track.length_m / n_waves


def test_transfer_of_long_and_short_waves(sweepers):
    ones = np.ones(sweepers.n_points)
    long, _ = _wave(sweepers, 400.0)
    short, _ = _wave(sweepers, 12.0)
    at_cut, lc = _wave(sweepers, 40.0)
    assert np.max(np.abs(smooth_in_corridor(sweepers, long, ones, cutoff_m=40.0) - long)) < 0.01
    assert np.max(np.abs(smooth_in_corridor(sweepers, short, ones, cutoff_m=40.0))) < 0.02
    gain = np.max(np.abs(smooth_in_corridor(sweepers, at_cut, ones, cutoff_m=lc)))
    assert gain == pytest.approx(0.5, abs=0.05)


def test_borders_margin_and_bridging(sweepers):
    d = np.where(np.abs(sweepers.s_m - 1000.0) < 100.0, 9.0, 2.0)  # 3 m beyond the left border
    w = np.ones(sweepers.n_points)
    w[np.abs(sweepers.s_m - 2500.0) < 150.0] = 0.0                  # no data here
    d[w == 0] = np.nan
    out = smooth_in_corridor(sweepers, d, w, margin_m=0.5)
    assert out.max() <= 5.5 + 1e-9 and np.isfinite(out).all()
    gap = np.abs(sweepers.s_m - 2500.0) < 150.0
    np.testing.assert_allclose(out[gap], 2.0, atol=0.05)          # bridged at the level of its ends


def test_fold_limit_in_a_corner_tighter_than_the_corridor():
    phi = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = Track.from_points(8.0 * np.cos(phi), 8.0 * np.sin(phi), np.full(200, 7.0), np.full(200, 7.0),
                               name="circle", step_m=0.5)
    lower, upper = corridor_bounds(circle)
    np.testing.assert_allclose(upper, 0.7 * 8.0, rtol=0.03)      # left is inside: 1 - d·κ ≥ 0.3
    np.testing.assert_allclose(lower, -7.0)


def test_a_line_over_the_kerb_is_moved_in_not_clipped(sweepers):
    """1.5 m beyond the border over ~80 m: clipping bends the line sharply, the smooth
    displacement keeps its curvature far lower, and both stay inside."""
    from racebench.dataset.smoothing import fit_into_corridor

    s = sweepers.s_m
    d = 4.0 + 3.5 * np.exp(-0.5 * ((s - 1200.0) / 40.0) ** 2)  # peak 7.5 m, border at 6 m
    clipped = np.clip(d, -6.0, 6.0)
    moved = fit_into_corridor(sweepers, d)
    assert moved.max() <= 6.0 + 1e-9
    curv = lambda x: np.max(np.abs(np.diff(x, 2))) / sweepers.step_m ** 2  # noqa: E731
    assert curv(moved) < 0.5 * curv(clipped)
    far = np.abs(s - 1200.0) > 600.0
    np.testing.assert_allclose(moved[far], d[far], atol=0.05)     # the rest of the lap stays put
