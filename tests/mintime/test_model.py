"""The vehicle model: loads, tyre forces and the steady-state cornering limit."""

from dataclasses import replace

import numpy as np
import pytest

from racebench.mintime.model import (build_model, evaluate, magic_formula, steady_state_lateral_accel,
                                     steady_state_speed)
from racebench.vehicle import G_MPS2


def test_straight_line_cruise_has_static_loads_and_no_side_force(tum_racecar):
    fns = build_model(tum_racecar)
    v = 30.0
    x = np.array([[v, 0.0, 0.0, 0.0, 0.0]])
    u = np.array([[0.0, 0.0, 0.0, 0.0]])
    fx, fy, fz = evaluate(fns.forces, x, u)
    veh = tum_racecar
    downforce = veh.lift_coeff_kgpm * v**2
    # total load = weight + downforce, independent of the longitudinal transfer of drag/rolling
    assert fz.sum() == pytest.approx(veh.mass_kg * G_MPS2 + downforce, rel=1e-12)
    assert np.allclose(fy, 0.0, atol=1e-9)
    assert fx.sum() == pytest.approx(-veh.rolling_resistance * veh.mass_kg * G_MPS2, rel=1e-12)
    dx, sf = evaluate(fns.dynamics, x, u, np.zeros((1, 1)))
    assert sf[0, 0] == pytest.approx(1.0 / v)
    # coasting: drag and rolling resistance decelerate, dv/ds = a / v
    a = -(veh.drag_coeff_kgpm * v**2 + veh.rolling_resistance * veh.mass_kg * G_MPS2) / veh.mass_kg
    assert dx[0, 0] == pytest.approx(a / v, rel=1e-9)
    assert np.allclose(dx[0, 1:], 0.0, atol=1e-12)


def test_magic_formula_peak_is_load_sensitive_friction(tum_racecar):
    import casadi as ca

    tyre = tum_racecar.tyre_front
    alpha = ca.SX.sym("a")
    f = ca.Function("f", [alpha], [magic_formula(alpha, 3000.0, tyre, 1.0)])
    grid = np.linspace(0, 0.3, 3001)
    peak = float(np.max(np.asarray(f.map(len(grid))(grid[None, :]))))
    assert peak == pytest.approx(3000.0 * (1 + tyre.eps), rel=1e-6)  # D = μ F_z (1 + eps F_z/F_z0)


@pytest.mark.parametrize("name, low_cog, rel", [
    ("tum_racecar", True, 0.005), ("f1", True, 0.005),   # closed form exact up to slip-angle drag
    ("tum_racecar", False, 0.015),                        # + longitudinal transfer of that drag
])
def test_closed_form_limit_matches_the_model_steady_state(name, low_cog, rel, request):
    """The closed-form axle limit (load sensitivity, lateral load transfer) is the model's
    steady state on a wide circle, up to the small drag of the slip angles."""
    veh = request.getfixturevalue(name).with_aero()
    if low_cog:
        veh = replace(veh, cog_height_m=0.01 * veh.wheelbase_m / 3, rolling_resistance=0.0)
    radius = 30 * veh.wheelbase_m
    v = steady_state_speed(veh, radius)
    assert v**2 / radius == pytest.approx(steady_state_lateral_accel(veh), rel=rel)


def test_no_steady_state_beyond_the_steering_lock(f1):
    with pytest.raises(ValueError, match="no steady state"):
        steady_state_speed(f1.with_aero(), 1.5 * f1.wheelbase_m)  # needs δ ≈ l/R ≈ 0.67 rad ≫ steer_max_rad


def test_load_transfer_lowers_the_limit(tum_racecar):
    veh = tum_racecar.with_aero()
    low = replace(veh, cog_height_m=0.01)
    assert steady_state_lateral_accel(veh) < steady_state_lateral_accel(low) < veh.mu * G_MPS2
    assert steady_state_speed(veh, 50.0) < steady_state_speed(low, 50.0)
