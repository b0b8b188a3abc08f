"""The simulated car: model limits, closed-loop laps on builtin:roboracer-l, line take-over."""

import numpy as np
import pytest

from racebench.bridge import LineMeta, message_from_raceline
from racebench.bridge.controller import ControllerConfig, LineGeometry
from racebench.bridge.drive import drive
from racebench.bridge.model import ModelConfig, SingleTrackModel, initial_state
from racebench.bridge.plot import plot_drive
from racebench.errors import InputError
from racebench.plugins.solvers.qss import solve_qss
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from tests.bridge.helpers import circle_message


@pytest.fixture(scope="module")
def cl_line(roboracer):
    track = BuiltinTracks().load("roboracer-l", 0.1)
    line = solve_qss(Raceline(track, np.zeros(track.n_points)), roboracer)
    return message_from_raceline(line, LineMeta(track=track.name, vehicle="roboracer"))


def test_model_respects_drive_limits(roboracer):
    sim = SingleTrackModel(roboracer)
    state = initial_state(0, 0, 0, 1.0)
    for _ in range(200):  # 1 s of full throttle, straight
        state = sim.step(state, 0.0, 1e6)
    a_max = roboracer.drive_force_max_n / roboracer.mass_kg
    assert 1.0 + 0.5 * a_max < state[3] < 1.0 + a_max  # lag and resistance: below the force limit
    assert abs(state[1]) < 1e-9 and abs(state[2]) < 1e-9  # straight stays straight
    with pytest.raises(InputError, match="dt_s"):
        ModelConfig(dt_s=0)


def test_off_track_excursion_on_the_track(roboracer):
    from racebench.bridge.drive import off_track_excursion_m

    track = BuiltinTracks().load("roboracer-l", 0.1)
    x, y = track.to_cartesian(np.array([1.0, 1.0, 1.0]), np.array([0.0, 0.9, -0.9]))  # centre, on each border
    reach = off_track_excursion_m(track, x, y, roboracer.width_m)
    assert reach[0] == pytest.approx(0.155 - 0.9, abs=1e-6)  # half the car's width inside the 0.9 m
    assert reach[1:] == pytest.approx([0.155, 0.155], abs=1e-6)


def test_projection_on_a_circle():
    geo = LineGeometry(circle_message(radius_m=3.0))
    i, s, e = geo.project(0.0, 3.2)  # a quarter round, 0.2 m outside (to the right of a CCW line)
    assert s == pytest.approx(np.pi / 2 * 3.0, abs=0.01) and e == pytest.approx(-0.2, abs=1e-3)


@pytest.mark.parametrize("share", [0.5, 0.8])
def test_steady_cornering_below_the_friction_limit(roboracer, share):
    """On a circle at a share of the friction-limited speed √(μ·g·R), the car holds the circle."""
    radius = 3.0
    v = share * np.sqrt(roboracer.mu * 9.81 * radius)
    result = drive(circle_message(radius_m=radius, v_mps=v), roboracer, laps=2)
    assert result.aborted == "" and len(result.laps) == 2
    lap = result.laps[1]
    assert lap.lap_time_s == pytest.approx(2 * np.pi * radius / v, rel=0.02)
    assert lap.lat_err_max_m < 0.05 * share / 0.5 and not lap.off_track


def test_closed_loop_laps_on_roboracer_track(cl_line, roboracer, tmp_path):
    scale = 0.8
    track = BuiltinTracks().load("roboracer-l", 0.1)
    result = drive(cl_line, roboracer, laps=2, track=track, controller=ControllerConfig(speed_scale=scale))
    assert result.aborted == "" and len(result.laps) == 2
    planned_s = cl_line.meta.lap_time_s / scale
    for lap in result.laps:
        assert 0.97 * planned_s < lap.lap_time_s < 1.08 * planned_s, lap
        assert lap.lat_err_mean_m < 0.1 and lap.lat_err_max_m < 0.3 and not lap.off_track, lap
        assert lap.mean_speed_mps == pytest.approx(cl_line.length_m / lap.lap_time_s, rel=0.05)
    s = result.summary()
    assert s["laps"] == 2 and s["lap_time_std_s"] < 0.1
    png = plot_drive(result, tmp_path / "drive.png", track=track)
    assert png.stat().st_size > 10_000


def test_new_line_is_taken_over_at_the_start_line(cl_line, roboracer):
    slower = message_from_raceline(
        Raceline(BuiltinTracks().load("roboracer-l", 0.1), cl_line.columns["d_m"]).with_speed(
            0.7 * cl_line.columns["vx_mps"] / 0.8, 0.49 * cl_line.columns["ax_mps2"] / 0.64), LineMeta())
    calls = []

    def source():
        calls.append(1)
        return slower

    result = drive(cl_line, roboracer, laps=2, controller=ControllerConfig(speed_scale=0.8), line_source=source)
    assert result.aborted == "" and len(result.lines) == 2
    first, second = result.laps
    assert first.line_hash != second.line_hash == slower.content_hash()[:12]
    assert second.lap_time_s > first.lap_time_s * 1.05  # the slower line is driven in lap 2
    assert len(calls) == 2  # polled at each start-line crossing only
