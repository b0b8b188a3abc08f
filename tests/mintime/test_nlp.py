"""The transcription: variable layout, bounds and the rows that stand for track limits."""

import numpy as np
import pytest

from racebench.mintime.config import parse_options
from racebench.mintime.model import NU, NX
from racebench.mintime.nlp import Transcription, make_scales
from tests.mintime.helpers import circle


def test_pack_unpack_round_trip_and_sizes(tum_racecar):
    track = circle(40.0, 5.0, 5.0)
    for points, block in (("end", NX + NU + 3 * NX), ("all", NX + NU + 3 * NX + 3)):
        tr = Transcription(track, tum_racecar, parse_options({"step_m": "5", "path_points": points}, tum_racecar))
        n = tr.grid.n
        rng = np.random.default_rng(0)
        x, u, xc = rng.normal(size=(n, NX)), rng.normal(size=(n, NU)), rng.normal(size=(n, 3, NX))
        w = tr.pack(x, u, xc)
        assert tr.BLOCK == block and len(w) == tr.n_vars == n * block
        x2, u2, xc2 = tr.unpack(w)
        assert np.allclose(x, x2) and np.allclose(u, u2) and np.allclose(xc, xc2)
        assert len(tr.lbg) == len(tr.ubg) and np.all(tr.lbg <= tr.ubg)


def test_bounds_put_the_car_inside_the_track(tum_racecar):
    track = circle(40.0, 5.0, 5.0)
    tr = Transcription(track, tum_racecar, parse_options({"step_m": "5"}, tum_racecar))
    lbx = tr.lbx.reshape(tr.grid.n, tr.BLOCK) * np.r_[tr.scales.x, tr.scales.u, np.tile(tr.scales.x, 3), np.full(3, tr.scales.u[3])]
    ubx = tr.ubx.reshape(tr.grid.n, tr.BLOCK) * np.r_[tr.scales.x, tr.scales.u, np.tile(tr.scales.x, 3), np.full(3, tr.scales.u[3])]
    half = 5.0 - 0.5 * tum_racecar.optimization_width_m
    assert np.allclose(lbx[:, 3], -half) and np.allclose(ubx[:, 3], half)
    assert np.allclose(lbx[:, NX], -tum_racecar.steer_max_rad) and np.allclose(ubx[:, NX + 1], tum_racecar.drive_force_max_n)
    assert np.allclose(lbx[:, NX + 2], -tum_racecar.brake_force_max_n) and np.all(ubx[:, NX + 2] == 0)
    assert np.allclose(ubx[:, 0], tum_racecar.v_max_mps)
    assert not tr.narrow_idx.size


def test_narrow_points_become_conflicting_rows_not_bounds(tum_racecar):
    track = circle(40.0, 5.0, 5.0)
    w = track.w_left_m.copy()
    w[10:12] = 1.0  # 2 m wide there, the car needs 3.4 m
    from racebench.track import Track
    narrow = Track.from_grid(track.x_m, track.y_m, w, w, length_m=track.length_m, name="narrow")
    tr = Transcription(narrow, tum_racecar, parse_options({"step_m": "5"}, tum_racecar))
    assert list(tr.narrow_idx) == [10, 11]
    assert np.all(tr.lbx <= tr.ubx)
    assert len(tr.lbg) == tr.grid.n * len(tr._row_bounds()[0]) + 4


def test_scaling_modes(tum_racecar):
    track = circle(40.0, 5.0, 5.0)
    assert np.all(make_scales("none", tum_racecar, track).x == 1.0)
    assert make_scales("tum", tum_racecar, track).u[1] == 7500.0
    sc = make_scales("vehicle", tum_racecar, track)
    assert sc.x[0] == pytest.approx(0.5 * tum_racecar.v_max_mps) and sc.u[2] == tum_racecar.brake_force_max_n


def test_ctrl_c_in_a_watched_solve_stops_ipopt_and_interrupts(tum_racecar):
    """With the iteration callback, Ctrl-C is a KeyboardInterrupt after IPOPT's next iteration,
    not a solve that failed with NonIpopt_Exception_Thrown (and an interrupt lost)."""
    import signal

    from racebench.mintime.seed import geometry_seed
    from racebench.raceline import Raceline

    track = circle(40.0, 5.0, 10.0)
    tr = Transcription(track, tum_racecar, parse_options({"step_m": "10"}, tum_racecar))
    init = geometry_seed(tr.grid, Raceline(track, np.zeros(track.n_points)), tum_racecar, 20.0)
    seen = []

    def on_iteration(i, objective, violation):
        seen.append(i)
        if i == 2:
            signal.raise_signal(signal.SIGINT)

    # Python's own Ctrl-C handler, as in a bench process (a pytest-xdist worker may run with another)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            tr.solve(tr.pack(init.x, init.u, init.xc, init.gamma_c), on_iteration=on_iteration)
        assert seen == [0, 1, 2] and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)


def test_the_reference_rows_and_bounds_are_the_same_constraints_rescaled(tum_racecar):
    """row_scaling=tum multiplies each path row and its bounds by one factor (the feasible set
    stays); friction_lower=0 gives the friction rows a lower bound; omega_max_radps the ω bound."""
    track = circle(40.0, 5.0, 10.0)
    base = Transcription(track, tum_racecar, parse_options({"step_m": "10", "path_points": "end"}, tum_racecar))
    ref = Transcription(track, tum_racecar, parse_options(
        {"step_m": "10", "path_points": "end", "scaling": "tum", "row_scaling": "tum", "friction_lower": "0",
         "omega_max_radps": "1.5"}, tum_racecar))
    kinds = ref.row_kinds()
    power = np.flatnonzero(kinds == "power")[0]
    assert ref.ubg[power] == pytest.approx(tum_racecar.power_max_w / (50.0 * 7500.0))
    assert np.all(ref.lbg[kinds == "friction"] == 0.0) and np.all(base.lbg[kinds == "friction"] == -np.inf)
    assert np.all(ref.ubg[kinds == "friction"] == 1.0)
    rate = np.flatnonzero(kinds == "rate_steer")[0]
    assert ref.ubg[rate] == pytest.approx(tum_racecar.steer_max_rad / tum_racecar.t_steer_s / 0.5)
    omega = ref.ubx.reshape(track.n_points, -1)[:, 2] * ref.scales.x[2]
    assert np.allclose(omega, 1.5)
    # the same physical point has the same rows up to those factors
    x = np.tile([20.0, 0.01, 0.3, 0.5, 0.02], (track.n_points, 1))
    u = np.tile([0.02, 2000.0, -500.0, 800.0], (track.n_points, 1))
    xc = np.repeat(x[:, None, :], 3, axis=1)
    g_base = np.asarray(base.g_fn(base.pack(x, u, xc))).ravel()
    g_ref = np.asarray(ref.g_fn(ref.pack(x, u, xc))).ravel()
    load = kinds == "load_transfer"
    assert np.allclose(g_ref[load], g_base[load] * base.scales.u[3])
    assert np.allclose(g_ref[kinds == "friction"], g_base[kinds == "friction"])
