"""The reference's preprocessing of the reference line (``track_prep=tum``) on known shapes."""

import numpy as np
import pytest

from racebench.mintime.track_prep import chord_curvature, seed_on_track, tum_track
from racebench.raceline import Raceline
from tests.mintime.helpers import circle


def test_chord_curvature_of_a_regular_polygon_is_the_circles():
    """Points on a circle of radius R, angle θ apart: κ = θ / (2R sin(θ/2)) ≈ 1/R, both senses."""
    radius, n = 40.0, 90
    th = np.arange(n) * 2 * np.pi / n
    x, y = radius * np.cos(th), radius * np.sin(th)
    theta = 2 * np.pi / n
    expected = theta / (2 * radius * np.sin(theta / 2))
    assert np.allclose(chord_curvature(x, y), expected, rtol=1e-12)
    assert np.allclose(chord_curvature(x[::-1], y[::-1]), -expected, rtol=1e-12)


def test_tum_track_of_a_circle_takes_the_exact_step_and_keeps_the_fits_budget():
    """The smoothing spline may leave Σ residual² = 10 m² over the 1 m points (the reference's
    s_reg): on a 315 m circle a wobble of ~0.2 m rms, which the widths follow."""
    track = circle(50.0, 5.0, 2.0)
    prepped = tum_track(track, 3.0)
    n = int(np.ceil(2 * np.pi * 50.0 / 3.0))
    assert prepped.n_points == n and prepped.step_m == 3.0 and prepped.length_m == pytest.approx(3.0 * n)
    off = np.hypot(prepped.x_m, prepped.y_m) - 50.0
    assert np.mean(off**2) < 1.5 * 10.0 / 315 and np.mean(off**2) > 0.2 * 10.0 / 315
    assert np.allclose(prepped.w_left_m - off, 5.0, atol=2e-3) and np.allclose(prepped.w_right_m + off, 5.0, atol=2e-3)
    assert np.mean(prepped.kappa_radpm) == pytest.approx(1 / 50.0, rel=0.01)


def test_a_seed_moves_onto_the_new_reference_line_by_its_points():
    track = circle(50.0, 5.0, 2.0)
    prepped = tum_track(track, 3.0)
    moved = seed_on_track(prepped, Raceline(track, np.full(track.n_points, -1.5)))
    x, y = prepped.to_cartesian(prepped.s_m, moved.d_m)
    assert moved.track is prepped and np.allclose(np.hypot(x, y), 51.5, atol=2e-3)
