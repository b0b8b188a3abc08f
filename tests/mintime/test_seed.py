"""Initial points from a seed line: geometry, full, and a coarse solution on a finer grid."""

import numpy as np
import pytest

from racebench.mintime.collocation import legendre
from racebench.mintime.nlp import Grid
from dataclasses import replace

from racebench.mintime.config import config_from_values, OPTIONS
from racebench.mincurv import min_curvature
from racebench.mintime.seed import GRIP_SHARE, drivable_line, full_seed, geometry_seed, inverse_slip_angle
from racebench.mintime.solve import barrier_start
from racebench.options import defaults
from racebench.qss import speed_profile
from racebench.qss_axles import cornering_speed_limit
from racebench.raceline import Raceline
from tests.mintime.helpers import circle


def test_geometry_seed_carries_n_and_path_angle(tum_racecar):
    track = circle(60.0, 6.0, 3.0)
    s = track.s_m
    d = 2.0 * np.sin(2 * np.pi * s / track.length_m * 3)
    grid = Grid(track, legendre(3))
    init = geometry_seed(grid, Raceline(track, d), tum_racecar, 20.0)
    assert np.allclose(init.x[:, 3], d, atol=1e-9)
    assert np.all(init.x[:, 0] == 20.0) and np.all(init.u == 0.0)
    assert np.all(init.x[:, [1, 2]] == 0.0)
    # ξ = atan(n' / (1 − nκ)) with n' the analytic derivative of the offset
    dn = 2.0 * np.cos(2 * np.pi * s / track.length_m * 3) * 2 * np.pi / track.length_m * 3
    expected = np.arctan2(dn, 1 - d * track.kappa_radpm)
    assert np.allclose(init.x[:, 4], expected, atol=2e-3)
    # collocation points lie between the grid points of the same interval
    assert np.allclose(init.xc[:, 0, 3], 2.0 * np.sin(2 * np.pi * grid.s_colloc_m[:, 0] / track.length_m * 3),
                       atol=1e-3)


def test_full_seed_on_a_circle_is_steady_cornering(tum_racecar):
    track = circle(80.0, 6.0, 4.0)
    line = Raceline(track, np.zeros(track.n_points))
    init = full_seed(Grid(track, legendre(3)), line, tum_racecar)
    v = init.x[:, 0]
    assert np.ptp(v) < 5e-3 * v.mean()  # QSS itself dips where it starts its passes
    assert np.allclose(init.x[:, 2], v * line.kappa_radpm)  # ω = v κ
    assert np.allclose(init.x[:, 4], -init.x[:, 1], atol=1e-9)  # ξ + β = 0 on the reference line
    # the axle-limited steady-state speed at GRIP_SHARE of the grip, no faster than the point mass
    v_axles = cornering_speed_limit(line.kappa_radpm[:1], replace(tum_racecar, mu=tum_racecar.mu * GRIP_SHARE))[0]
    assert np.median(v) == pytest.approx(v_axles, rel=1e-6)
    v_qss, _ = speed_profile(line.kappa_radpm, line.ds_m, tum_racecar)
    assert np.all(v <= v_qss + 1e-9)
    delta = init.u[:, 0]
    assert np.all(delta > tum_racecar.wheelbase_m / 80.0) and np.all(delta < tum_racecar.steer_max_rad)
    # constant speed: the drive force balances drag and rolling resistance, the brake is off
    m, g = tum_racecar.mass_kg, 9.81
    expected = tum_racecar.drag_coeff_kgpm * v.mean() ** 2 + tum_racecar.rolling_resistance * m * g
    assert np.median(init.u[:, 1]) == pytest.approx(expected, rel=1e-3)
    assert np.all(init.u[:, 1] > 0.0) and np.all(init.u[:, 2] == 0.0)
    t_mean = 0.5 * (tum_racecar.track_width_front_m + tum_racecar.track_width_rear_m)
    expected_gamma = m * v**2 * line.kappa_radpm * tum_racecar.cog_height_m / t_mean
    assert np.median(init.u[:, 3]) == pytest.approx(np.median(expected_gamma), rel=1e-3)
    assert init.gamma_c.shape == (track.n_points, 3)
    assert np.median(init.gamma_c) == pytest.approx(np.median(expected_gamma), rel=1e-3)


def test_full_seed_never_drives_and_brakes_at_once(tum_racecar):
    """Controls are constant per interval: one signed force, so no pedal overlap anywhere."""
    track = circle(60.0, 8.0, 3.0)
    s = track.s_m
    line = Raceline(track, 5.0 * np.sin(2 * np.pi * s / track.length_m * 4))  # speeds up and brakes 4 times
    init = full_seed(Grid(track, legendre(3)), line, tum_racecar)
    assert np.any(init.u[:, 1] > 0) and np.any(init.u[:, 2] < 0)
    assert np.all(init.u[:, 1] * init.u[:, 2] == 0.0)


def test_the_barrier_start_follows_the_seeds_violation(tum_racecar):
    cfg = config_from_values(defaults(OPTIONS), tum_racecar)
    assert barrier_start(1e-6, cfg) == {"mu_init": 1e-5, "bound_push": 1e-6, "bound_frac": 1e-6}
    assert barrier_start(0.5, cfg)["mu_init"] == cfg.warm_mu_init
    assert barrier_start(4.0, cfg) is None  # an inconsistent point keeps IPOPT's default start
    given = replace(cfg, ipopt={"bound_push": 0.01})
    assert barrier_start(1e-6, given)["bound_push"] == 0.01  # ipopt.* given by the user wins


def test_inverse_slip_angle_inverts_the_magic_formula(tum_racecar):
    tyre = tum_racecar.tyre_front
    alpha = np.array([-0.05, -0.01, 0.0, 0.02, 0.04])
    ba = tyre.B * alpha
    ratio = np.sin(tyre.C * np.arctan(ba - tyre.E * (ba - np.arctan(ba))))
    assert np.allclose(inverse_slip_angle(ratio, tyre), alpha, atol=1e-4)
    assert inverse_slip_angle(np.array([5.0]), tyre)[0] < 0.2  # beyond the peak: clipped, not NaN


def test_a_line_the_car_can_steer_is_kept_as_it_is(tum_racecar):
    track = circle(60.0, 5.0, 3.0)  # radius 60 m: far wider than the car's 8.2 m turning radius
    line = Raceline(track, 2.0 * np.sin(2 * np.pi * track.s_m / track.length_m * 3))
    assert drivable_line(line, tum_racecar) is line


def test_a_kink_tighter_than_the_car_can_steer_gives_way_to_the_mc_line_there_only(tum_racecar):
    track = circle(60.0, 5.0, 2.0)
    s = track.s_m
    bump = 3.0 * np.exp(-0.5 * ((s - 0.5 * track.length_m) / 2.0) ** 2)  # a 2 m wide kink, |κ| ≫ 0.12
    line = Raceline(track, bump)
    limit = tum_racecar.max_curvature_radpm
    assert np.abs(line.kappa_radpm).max() > 3 * limit
    fixed = drivable_line(line, tum_racecar)
    assert np.abs(fixed.kappa_radpm).max() <= limit
    assert np.all((fixed.d_m <= track.w_left_m) & (-fixed.d_m <= track.w_right_m))
    # on the kink the line is the minimum-curvature line (on a ring: its outer border) ...
    mc = min_curvature(track, tum_racecar.optimization_width_m).d_m
    at_kink = np.abs(s - 0.5 * track.length_m) < 20.0
    assert np.allclose(fixed.d_m[at_kink], mc[at_kink], atol=1e-9)
    # ... and half a lap away it is untouched
    far = np.abs(s - 0.5 * track.length_m) > 150.0
    assert np.allclose(fixed.d_m[far], line.d_m[far], atol=1e-6)
