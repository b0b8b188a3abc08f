"""A dynamic single-track (bicycle) model of the car, with the vehicle's tyres and actuator limits.

State (body frame at the centre of gravity): x, y [m], yaw ψ [rad], longitudinal and lateral
speed vx, vy [m/s], yaw rate r [rad/s], front steering angle δ [rad], longitudinal force Fx [N].
Inputs: steering command δ_cmd and force command Fx_cmd.

* Tyres: the vehicle's simplified Pacejka magic formula per axle,
  F_y = D·sin(C·atan(B·α − E·(B·α − atan(B·α)))), D = μ·F_z·(1 + eps·F_z/F_z0), with static
  axle loads, longitudinal load transfer (Fx·h/L) and aero lift; each axle's force is kept inside
  its friction circle (|F_x| ≤ D first, then |F_y| ≤ √(D² − F_x²)).
* Longitudinal: Fx is split front/rear by ``drive_share_front`` / ``brake_share_front``; drag
  c_d·vx² and rolling resistance c_r·m·g oppose it.
* Actuators (the limits of the simulation): δ follows δ_cmd with the first-order time constant
  ``t_steer_s``, rate-limited to ``steer_rate_max_radps``, saturated at ``steer_max_rad``; Fx
  follows Fx_cmd with ``t_drive_s`` / ``t_brake_s``, saturated at ``brake_force_max_n`` and
  min(``drive_force_max_n``, ``power_max_w``/v), no drive above ``v_max_mps``.
* Below ``v_kinematic_mps`` the slip angles are ill-defined and a kinematic bicycle is used.

Integrated with classic Runge–Kutta 4 at ``dt_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from racebench.errors import InputError
from racebench.vehicle import G_MPS2, Tyre, Vehicle

STATE = ("x_m", "y_m", "psi_rad", "vx_mps", "vy_mps", "r_radps", "delta_rad", "fx_n")


@dataclass(frozen=True)
class ModelConfig:
    """Simulation settings that are not vehicle parameters."""

    dt_s: float = 0.005
    """Integration step (RK4)."""
    steer_rate_max_radps: float = 3.2
    """Steering servo rate limit (the F1TENTH gym's sv_max)."""
    v_kinematic_mps: float = 0.5
    slip_control_share: float = 0.8
    """ABS / traction control: an axle's longitudinal force stays below this share of its
    friction limit; what one axle cannot take goes to the other (up to the same share)."""

    def __post_init__(self):
        if not 0 < self.slip_control_share <= 1:
            raise InputError(f"slip_control_share must be in (0, 1] (got {self.slip_control_share})")
        for name in ("dt_s", "steer_rate_max_radps", "v_kinematic_mps"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0 (got {getattr(self, name)})")


def _pacejka(t: Tyre, mu: float, alpha: float, fz: float) -> tuple[float, float]:
    """Lateral force [N] and friction limit D [N] of one axle."""
    d = mu * fz * (1.0 + t.eps * fz / t.fz0_n)
    ba = t.B * alpha
    return d * math.sin(t.C * math.atan(ba - t.E * (ba - math.atan(ba)))), d


class SingleTrackModel:
    """The car: ``step(state, delta_cmd, fx_cmd)`` advances one ``dt_s``."""

    def __init__(self, vehicle: Vehicle, config: ModelConfig | None = None):
        self.vehicle = vehicle
        self.config = config or ModelConfig()

    def force_limits(self, vx_mps: float) -> tuple[float, float]:
        """(most negative, most positive) longitudinal force command [N] at speed vx."""
        v = self.vehicle
        drive = 0.0 if vx_mps >= v.v_max_mps else min(v.drive_force_max_n, v.power_max_w / max(vx_mps, 0.1))
        return -v.brake_force_max_n, drive

    def derivatives(self, s: list[float], delta_cmd: float, fx_cmd: float) -> list[float]:
        veh, cfg = self.vehicle, self.config
        x, y, psi, vx, vy, r, delta, fx = s
        lf, lr = veh.cog_to_front_m, veh.cog_to_rear_m
        wb, m = lf + lr, veh.mass_kg
        # actuators
        ddelta = (delta_cmd - delta) / veh.t_steer_s
        ddelta = max(-cfg.steer_rate_max_radps, min(cfg.steer_rate_max_radps, ddelta))
        dfx = (fx_cmd - fx) / (veh.t_drive_s if fx_cmd >= fx and fx_cmd > 0 else veh.t_brake_s)
        cpsi, spsi = math.cos(psi), math.sin(psi)
        dx, dy = vx * cpsi - vy * spsi, vx * spsi + vy * cpsi
        resist = veh.drag_coeff_kgpm * vx * abs(vx) + (veh.rolling_resistance * m * G_MPS2 if vx > 0.01 else 0.0)
        if vx < cfg.v_kinematic_mps:  # kinematic bicycle: no slip
            dvx = (fx - resist) / m
            r_kin = vx * math.tan(delta) / wb
            return [dx, dy, r_kin, dvx, 0.0, 0.0, ddelta, dfx]
        v2 = vx * vx
        transfer = fx * veh.cog_height_m / wb
        fz_f = m * G_MPS2 * lr / wb - transfer + veh.lift_coeff_front_kgpm * v2
        fz_r = m * G_MPS2 * lf / wb + transfer + veh.lift_coeff_rear_kgpm * v2
        fz_f, fz_r = max(fz_f, 0.0), max(fz_r, 0.0)
        alpha_f = delta - math.atan2(vy + lf * r, vx)
        alpha_r = -math.atan2(vy - lr * r, vx)
        fy_f, d_f = _pacejka(veh.tyre_front, veh.mu, alpha_f, fz_f)
        fy_r, d_r = _pacejka(veh.tyre_rear, veh.mu, alpha_r, fz_r)
        share = veh.drive_share_front if fx >= 0 else veh.brake_share_front
        fx_f, fx_r = _split(fx, share, cfg.slip_control_share * d_f, cfg.slip_control_share * d_r)
        fx_f, fy_f = _circle(fx_f, fy_f, d_f)
        fx_r, fy_r = _circle(fx_r, fy_r, d_r)
        cd, sd = math.cos(delta), math.sin(delta)
        dvx = (fx_r + fx_f * cd - fy_f * sd - resist) / m + vy * r
        dvy = (fy_r + fx_f * sd + fy_f * cd) / m - vx * r
        dr = (lf * (fy_f * cd + fx_f * sd) - lr * fy_r) / veh.yaw_inertia_kgm2
        return [dx, dy, r, dvx, dvy, dr, ddelta, dfx]

    def step(self, state: list[float], delta_cmd: float, fx_cmd: float) -> list[float]:
        """One RK4 step of ``dt_s`` with the commands saturated at the actuator limits."""
        veh = self.vehicle
        delta_cmd = max(-veh.steer_max_rad, min(veh.steer_max_rad, delta_cmd))
        lo, hi = self.force_limits(state[3])
        fx_cmd = max(lo, min(hi, fx_cmd))
        h = self.config.dt_s
        f = self.derivatives
        k1 = f(state, delta_cmd, fx_cmd)
        k2 = f([s + 0.5 * h * k for s, k in zip(state, k1)], delta_cmd, fx_cmd)
        k3 = f([s + 0.5 * h * k for s, k in zip(state, k2)], delta_cmd, fx_cmd)
        k4 = f([s + h * k for s, k in zip(state, k3)], delta_cmd, fx_cmd)
        out = [s + h / 6.0 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)]
        out[6] = max(-veh.steer_max_rad, min(veh.steer_max_rad, out[6]))
        if out[3] < 0.0:  # the model does not reverse
            out[3] = 0.0
        return out


def _split(fx: float, share_front: float, cap_f: float, cap_r: float) -> tuple[float, float]:
    """Front and rear longitudinal force: ``share_front`` of fx in front, each axle capped, the
    excess of one moved to the other while it has room."""
    mag, sign = abs(fx), math.copysign(1.0, fx)
    f, r = share_front * mag, (1.0 - share_front) * mag
    if f > cap_f:
        r, f = r + f - cap_f, cap_f
    if r > cap_r:
        f, r = min(f + r - cap_r, cap_f), cap_r
    return sign * f, sign * r


def _circle(fx: float, fy: float, d: float) -> tuple[float, float]:
    """Keep one axle's force inside its friction circle of radius d."""
    fx = max(-d, min(d, fx))
    room = math.sqrt(max(d * d - fx * fx, 0.0))
    return fx, max(-room, min(room, fy))


def initial_state(x_m: float, y_m: float, psi_rad: float, v_mps: float) -> list[float]:
    return [float(x_m), float(y_m), float(psi_rad), float(v_mps), 0.0, 0.0, 0.0, 0.0]


def state_dict(state: list[float]) -> dict[str, float]:
    return dict(zip(STATE, state))

