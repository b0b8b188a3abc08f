"""Derived line geometry and lap-time integration with known answers."""

import numpy as np
import pytest

from racebench.raceline import Raceline, lap_time_from_speed


def test_offset_circle_line(circle_track):
    line = Raceline(circle_track, np.full(circle_track.n_points, 2.0))  # 2 m left = inside
    assert np.allclose(line.kappa_radpm, 1 / 98.0, rtol=1e-4)
    assert line.length_m == pytest.approx(2 * np.pi * 98.0, rel=1e-4)
    assert np.allclose(np.hypot(line.x_m, line.y_m), 98.0, atol=1e-6)


def test_lap_time_of_constant_speed(circle_track):
    line = Raceline(circle_track, np.zeros(circle_track.n_points))
    fast = line.with_speed(np.full(circle_track.n_points, 20.0))
    assert fast.lap_time_s == pytest.approx(line.length_m / 20.0, rel=1e-9)
    assert lap_time_from_speed(np.array([1.0, 1.0]), np.array([1.0, 1.0])) == 2.0


def test_arrays_and_shape_check(circle_track):
    line = Raceline(circle_track, np.zeros(circle_track.n_points)).with_speed(
        np.full(circle_track.n_points, 10.0), np.zeros(circle_track.n_points), delta_rad=np.ones(circle_track.n_points))
    cols = line.arrays()
    assert {"s_m", "x_m", "y_m", "d_m", "psi_rad", "kappa_radpm", "vx_mps", "ax_mps2", "delta_rad"} <= set(cols)
    with pytest.raises(ValueError, match="shape"):
        Raceline(circle_track, np.zeros(3))
