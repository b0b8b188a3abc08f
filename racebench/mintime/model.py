"""The vehicle model of the minimum-time problem (Christ et al. 2021, constant friction).

A double-track model in curvilinear coordinates with the arc length s of the reference line as
independent variable. States x = (v, β, ω_z, n, ξ): speed [m/s], side slip [rad], yaw rate
[rad/s], lateral offset from the reference line (left positive) [m] and heading relative to it
[rad]. Controls u = (δ, F_drive, F_brake, γ_y): steering [rad], drive force ≥ 0 [N], brake force
≤ 0 [N] and the quasi-steady lateral load transfer [N]. Wheel loads follow from the static
loads, aerodynamic downforce and quasi-steady longitudinal/lateral transfer; lateral tyre
forces from a simplified Pacejka magic formula with load sensitivity, per wheel.

Everything here is in physical units; :mod:`racebench.mintime.nlp` scales the variables.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from racebench.vehicle import G_MPS2, Tyre, Vehicle

STATES = ("v_mps", "beta_rad", "omega_z_radps", "n_m", "xi_rad")
CONTROLS = ("delta_rad", "f_drive_n", "f_brake_n", "gamma_y_n")
NX, NU = len(STATES), len(CONTROLS)
WHEELS = ("fl", "fr", "rl", "rr")


@dataclass(frozen=True)
class ModelFunctions:
    """CasADi functions of the model (SX inside, physical units).

    ``dynamics(x, u, kappa) -> (dx/ds, dt/ds)``; ``forces(x, u) -> (fx[4], fy[4], fz[4])`` per
    wheel fl, fr, rl, rr; ``path(x, u) -> (power_w, kamm[4], load_transfer_residual_n,
    accel[2])`` where kamm is (F_x/(μF_z))² + (F_y/(μF_z))² per wheel and accel = (a_x, a_y).
    """

    dynamics: ca.Function
    forces: ca.Function
    path: ca.Function


def magic_formula(alpha, fz, tyre: Tyre, mu: float):
    """Lateral tyre force [N]: μ·F_z·(1 + eps·F_z/F_z0)·sin(C·atan(Bα − E(Bα − atan Bα)))."""
    b_alpha = tyre.B * alpha
    shape = ca.sin(tyre.C * ca.atan(b_alpha - tyre.E * (b_alpha - ca.atan(b_alpha))))
    return mu * fz * (1.0 + tyre.eps * fz / tyre.fz0_n) * shape


def build_model(veh: Vehicle) -> ModelFunctions:
    """The model equations of ``veh`` as CasADi functions."""
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    kappa = ca.SX.sym("kappa")
    v, beta, omega, n, xi = (x[i] for i in range(NX))
    delta, f_drive, f_brake, gamma_y = (u[i] for i in range(NU))

    m, g = veh.mass_kg, G_MPS2
    lf, lr = veh.cog_to_front_m, veh.cog_to_rear_m
    wb = lf + lr
    tf, tr = veh.track_width_front_m, veh.track_width_rear_m
    h = veh.cog_height_m
    k_roll = veh.roll_share_front
    k_drive, k_brake = veh.drive_share_front, veh.brake_share_front

    f_drag = veh.drag_coeff_kgpm * v**2
    f_roll_total = veh.rolling_resistance * m * g
    roll_f = 0.5 * veh.rolling_resistance * m * g * lr / wb  # per front wheel
    roll_r = 0.5 * veh.rolling_resistance * m * g * lf / wb  # per rear wheel

    # wheel loads: static + downforce + quasi-steady longitudinal and lateral transfer
    long_transfer = 0.5 * h / wb * (f_drive + f_brake - f_drag - f_roll_total)
    fz_f = 0.5 * m * g * lr / wb + 0.5 * veh.lift_coeff_front_kgpm * v**2 - long_transfer
    fz_r = 0.5 * m * g * lf / wb + 0.5 * veh.lift_coeff_rear_kgpm * v**2 + long_transfer
    fz = [fz_f - k_roll * gamma_y, fz_f + k_roll * gamma_y,
          fz_r - (1.0 - k_roll) * gamma_y, fz_r + (1.0 - k_roll) * gamma_y]

    # slip angles
    vx_b, vy_b = v * ca.cos(beta), v * ca.sin(beta)
    alpha = [
        delta - ca.atan((vy_b + lf * omega) / (vx_b - 0.5 * tf * omega)),
        delta - ca.atan((vy_b + lf * omega) / (vx_b + 0.5 * tf * omega)),
        ca.atan((-vy_b + lr * omega) / (vx_b - 0.5 * tr * omega)),
        ca.atan((-vy_b + lr * omega) / (vx_b + 0.5 * tr * omega)),
    ]
    tyres = [veh.tyre_front, veh.tyre_front, veh.tyre_rear, veh.tyre_rear]
    fy = [magic_formula(a, z, t, veh.mu) for a, z, t in zip(alpha, fz, tyres)]

    fx_front = 0.5 * k_drive * f_drive + 0.5 * k_brake * f_brake - roll_f
    fx_rear = 0.5 * (1.0 - k_drive) * f_drive + 0.5 * (1.0 - k_brake) * f_brake - roll_r
    fx = [fx_front, fx_front, fx_rear, fx_rear]

    fx_f, fx_r = fx[0] + fx[1], fx[2] + fx[3]
    fy_f, fy_r = fy[0] + fy[1], fy[2] + fy[3]
    cd, sd = ca.cos(delta), ca.sin(delta)

    # time per arc length of the reference line
    sf = (1.0 - n * kappa) / (v * ca.cos(xi + beta))
    dv = sf / m * (fx_r * ca.cos(beta) + fx_f * ca.cos(delta - beta) + fy_r * ca.sin(beta)
                   - fy_f * ca.sin(delta - beta) - f_drag * ca.cos(beta))
    dbeta = sf * (-omega + (-fx_r * ca.sin(beta) + fx_f * ca.sin(delta - beta) + fy_r * ca.cos(beta)
                            + fy_f * ca.cos(delta - beta) + f_drag * ca.sin(beta)) / (m * v))
    domega = sf / veh.yaw_inertia_kgm2 * (
        (fx[3] - fx[2]) * tr / 2 - fy_r * lr
        + ((fx[1] - fx[0]) * cd + (fy[0] - fy[1]) * sd) * tf / 2
        + (fy_f * cd + fx_f * sd) * lf
    )
    dn = sf * v * ca.sin(xi + beta)
    dxi = sf * omega - kappa
    dynamics = ca.Function("dynamics", [x, u, kappa], [ca.vertcat(dv, dbeta, domega, dn, dxi), sf],
                           ["x", "u", "kappa"], ["dx_ds", "dt_ds"])

    fx_v, fy_v, fz_v = ca.vertcat(*fx), ca.vertcat(*fy), ca.vertcat(*fz)
    forces = ca.Function("forces", [x, u], [fx_v, fy_v, fz_v], ["x", "u"], ["fx", "fy", "fz"])

    mu = veh.mu
    kamm = ca.vertcat(*[(fx[i] / (mu * fz[i])) ** 2 + (fy[i] / (mu * fz[i])) ** 2 for i in range(4)])
    lat_force = fy_f * cd + fy_r + fx_f * sd
    load_transfer = lat_force * h / (0.5 * (tf + tr)) - gamma_y
    ax = (fx_r + fx_f * cd - fy_f * sd - f_drag) / m
    ay = (fx_f * sd + fy_r + fy_f * cd) / m
    path = ca.Function("path", [x, u], [v * f_drive, kamm, load_transfer, ca.vertcat(ax, ay)],
                       ["x", "u"], ["power_w", "kamm", "load_transfer_n", "accel_mps2"])
    return ModelFunctions(dynamics=dynamics, forces=forces, path=path)


def evaluate(fn: ca.Function, *args: np.ndarray) -> list[np.ndarray]:
    """Evaluate a model function column-wise on arrays of shape (n, dim) → list of (n, dim_out)."""
    n = args[0].shape[0]
    mapped = fn.map(n)
    outs = mapped(*[np.atleast_2d(np.asarray(a, float).reshape(n, -1)).T for a in args])
    outs = outs if isinstance(outs, tuple) else (outs,)
    return [np.asarray(o).T for o in outs]


def steady_state_lateral_accel(veh: Vehicle) -> float:
    """Largest steady-state lateral acceleration [m/s²] of the model without aero.

    Closed form: each axle carries the share of m·a_y that yaw balance gives it (front
    l_r/l, rear l_f/l); its capacity is Σ μ·F_z,i(1 + eps·F_z,i/F_z0) over its two wheels, with
    the lateral load transfer γ_y = m·a_y·h/t̄ split by the roll share. Equating demand and
    capacity is a quadratic in a_y per axle; the limiting axle gives the answer. Neglects the small drag induced by the slip angles and rolling resistance.
    """
    m, g = veh.mass_kg, G_MPS2
    wb = veh.wheelbase_m
    t_mean = 0.5 * (veh.track_width_front_m + veh.track_width_rear_m)
    transfer_per_ay = m * veh.cog_height_m / t_mean
    out = []
    for fz_axle, demand_share, share, tyre in (
        (m * g * veh.cog_to_rear_m / wb, veh.cog_to_rear_m / wb, veh.roll_share_front, veh.tyre_front),
        (m * g * veh.cog_to_front_m / wb, veh.cog_to_front_m / wb, 1.0 - veh.roll_share_front, veh.tyre_rear),
    ):
        # demand m·s·a = capacity μ[Fz + eps/Fz0 (Fz²/2 + 2 (share·T·a)²)] = c − A a²
        a_coef = -veh.mu * tyre.eps / tyre.fz0_n * 2.0 * (share * transfer_per_ay) ** 2
        b_coef = m * demand_share
        c_coef = veh.mu * (fz_axle + tyre.eps / tyre.fz0_n * fz_axle**2 / 2.0)
        if abs(a_coef) < 1e-12:
            out.append(c_coef / b_coef)
        else:  # A a² + b a − c = 0, the root that tends to c/b as A → 0
            disc = b_coef**2 + 4.0 * a_coef * c_coef
            if disc < 0:
                raise ValueError("no steady state: the load-sensitivity quadratic has no real root")
            out.append((-b_coef + np.sqrt(disc)) / (2.0 * a_coef))
    return float(min(out))


def steady_state_speed(veh: Vehicle, radius_m: float) -> float:
    """Fastest steady-state speed [m/s] of the full model on a circle of radius ``radius_m``.

    A small NLP over (v, β, δ, F_drive, F_brake, γ_y) with dv/ds = dβ/ds = dω_z/ds = 0,
    ω_z = v/R, ξ = −β, the load-transfer equation and the friction circles, i.e. the same
    equations as the lap problem without any discretization. Left turn, reference line on the
    circle (n = 0, κ = 1/R).
    """
    v, beta, delta, f_drive, f_brake, gamma = (ca.SX.sym(n) for n in ("v", "b", "d", "fd", "fb", "g"))
    fns = build_model(veh)
    x = ca.vertcat(v, beta, v / radius_m, 0.0, -beta)
    u = ca.vertcat(delta, f_drive, f_brake, gamma)
    dx, _sf = fns.dynamics(x, u, 1.0 / radius_m)
    power, kamm, load, _acc = fns.path(x, u)
    w = ca.vertcat(v, beta, delta, f_drive, f_brake, gamma)
    g = ca.vertcat(dx[0], dx[1], dx[2], load, kamm, power)
    solver = ca.nlpsol("steady_state", "ipopt", {"x": w, "f": -v, "g": g},
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}})
    mg = veh.mass_kg * G_MPS2
    v0 = min(np.sqrt(0.7 * steady_state_lateral_accel(veh) * radius_m), 0.9 * veh.v_max_mps)
    ay0 = v0**2 / radius_m
    t_mean = 0.5 * (veh.track_width_front_m + veh.track_width_rear_m)
    x0 = [v0, veh.cog_to_rear_m / radius_m - 0.02,
          min(veh.wheelbase_m / radius_m + 0.03, 0.9 * veh.steer_max_rad),
          0.05 * veh.mass_kg * ay0, 0.0, veh.mass_kg * ay0 * veh.cog_height_m / t_mean]
    sol = solver(x0=x0,
                 lbx=[1.0, -0.5, -veh.steer_max_rad, 0.0, -veh.brake_force_max_n, -10 * mg],
                 ubx=[veh.v_max_mps, 0.5, veh.steer_max_rad, veh.drive_force_max_n, 0.0, 10 * mg],
                 lbg=[0, 0, 0, 0, -np.inf, -np.inf, -np.inf, -np.inf, -np.inf],
                 ubg=[0, 0, 0, 0, 1, 1, 1, 1, veh.power_max_w])
    if not solver.stats()["success"]:
        raise ValueError(f"no steady state on R = {radius_m} m: {solver.stats()['return_status']}")
    return float(sol["x"][0])
