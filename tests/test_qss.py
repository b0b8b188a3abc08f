"""The QSS speed profile against closed-form answers."""

from dataclasses import replace

import numpy as np
import pytest

from racebench.qss import cornering_speed_limit, solve_qss, speed_profile
from racebench.raceline import Raceline
from racebench.vehicle import G_MPS2


def test_circle_speed_is_sqrt_mu_g_r(circle_track, f1):
    car = replace(f1.with_aero(), rolling_resistance=0.0)  # no drag, no downforce, no rolling loss
    line = Raceline(circle_track, np.zeros(circle_track.n_points))
    result = solve_qss(line, car)
    expected = np.sqrt(car.mu * G_MPS2 * 100.0)
    assert np.allclose(result.v_mps, expected, rtol=1e-4)
    assert result.lap_time_s == pytest.approx(2 * np.pi * 100.0 / expected, rel=1e-4)


def test_circle_speed_with_downforce(circle_track, f1):
    # m v² κ = μ (m g + c_l v²)  →  v² = μ m g / (m κ − μ c_l)
    kappa = 0.01
    expected = np.sqrt(f1.mu * f1.mass_kg * G_MPS2 / (f1.mass_kg * kappa - f1.mu * f1.lift_coeff_kgpm))
    assert cornering_speed_limit(np.array([kappa]), f1)[0] == pytest.approx(min(expected, f1.v_max_mps))
    # no drag and no rolling resistance, so no longitudinal force is needed to hold the speed
    car = replace(f1.with_aero(drag=0.0, lift_front=f1.lift_coeff_front_kgpm, lift_rear=f1.lift_coeff_rear_kgpm),
                  rolling_resistance=0.0)
    v, _ = speed_profile(np.full(500, kappa), np.full(500, 1.0), car)
    assert np.allclose(v, min(expected, car.v_max_mps), rtol=1e-6)


def test_straight_reaches_drag_limited_top_speed(f1):
    # a long straight: P = c_d v³ + c_roll m g v at top speed, if below v_max
    car = f1
    v, a = speed_profile(np.zeros(20000), np.full(20000, 1.0), car)
    from scipy.optimize import brentq
    v_top = brentq(lambda u: car.power_max_w / u - car.drag_coeff_kgpm * u**2
                   - car.rolling_resistance * (car.mass_kg * G_MPS2 + car.lift_coeff_kgpm * u**2), 10, 200)
    assert v.max() == pytest.approx(min(v_top, car.v_max_mps), rel=2e-3)


def test_braking_distance_matches_kinematics(roboracer):
    # a straight then a tight hairpin: braking at constant deceleration (no aero, tyre/brake limit)
    car = roboracer.with_aero()
    n = 4000
    kappa = np.zeros(n)
    kappa[2000:2100] = 1.0  # radius 1 m
    ds = np.full(n, 0.01)
    v, a = speed_profile(kappa, ds, car)
    v_corner = np.sqrt(car.mu * G_MPS2 * 1.0)
    assert v[2050] == pytest.approx(v_corner, rel=1e-3)
    decel = (min(car.mu * car.mass_kg * G_MPS2, car.brake_force_max_n)
             + car.rolling_resistance * car.mass_kg * G_MPS2) / car.mass_kg
    # 1 m before the corner: v² = v_c² + 2 a d
    assert v[1900] == pytest.approx(np.sqrt(v_corner**2 + 2 * decel * 1.0), rel=5e-3)
    assert np.all(a >= -decel * 1.001)
