"""IPOPT's initial point from a seed line (``geometry`` or ``full``) or from a coarser solution.

``geometry`` (the study's setting): n(s) and ξ(s) from the seed line, every other state and
control from a constant-speed guess (v = v_guess, β = ω_z = 0, controls 0) — with the
centerline this is exactly the reference implementation's default initial point.
``full``: every state and control consistent with the seed line, made drivable first
(:func:`drivable_line`: kinks tighter than the car can steer give way to the mc line). v(s) is the speed profile
the model's own tyres allow on the line (:mod:`racebench.qss_axles`: per-axle grip with load
sensitivity and lateral load transfer, drive/brake shares, power, drag), driven at
:data:`GRIP_SHARE` of that grip: a seed faster than the car can go violates the friction circles
and costs IPOPT far more than one a little slower (docs/seeds.md). Then ω_z = v·κ_line, slip
angles from the axle loads' share of m·v²·κ_line (inverse magic formula), δ and β from the
steady-state kinematics, one signed longitudinal force per interval (drive or brake, never both)
from the acceleration plus drag and rolling resistance, and γ_y from the lateral acceleration
at every collocation point.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from racebench.mincurv import min_curvature
from racebench.mintime.model import NU, NX
from racebench.mintime.nlp import Grid
from racebench.qss_axles import speed_profile
from racebench.raceline import Raceline
from racebench.vehicle import G_MPS2, Tyre, Vehicle


GRIP_SHARE = 0.7
"""Share of the tyres' grip the full seed's speed profile uses (docs/seeds.md)."""
STEERABLE_SHARE = 0.9
"""A line point is too tight for the full seed above this share of the car's kinematic
curvature limit (:attr:`Vehicle.max_curvature_radpm`)."""
REPLACED_M = 30.0
"""How far [m] on each side of a too-tight point the full seed follows the mc line instead."""
RAMP_M = 15.0
"""Width [m] (Gaussian σ) of the transition from the mc line back to the seed line."""


@dataclass
class InitialPoint:
    """Physical states at the grid points (N, NX), controls (N, NU), collocation states (N, d, NX)
    and, where known, the load transfer γ_y at the collocation points (N, d)."""

    x: np.ndarray
    u: np.ndarray
    xc: np.ndarray
    gamma_c: np.ndarray | None = None


def _periodic(s_m, values, length_m) -> CubicSpline:
    return CubicSpline(np.append(s_m, length_m), np.append(values, values[:1], axis=0), axis=0,
                       bc_type="periodic")


def _line_geometry(grid: Grid, d_m: np.ndarray):
    """n, dn/ds and the path angle χ = ξ + β (relative to the reference line) at all points."""
    trk = grid.track
    spl = _periodic(trk.s_m, d_m, trk.length_m)
    s_all = np.concatenate([trk.s_m[:, None], grid.s_colloc_m], axis=1)  # (N, d+1)
    s_w = trk.wrap(s_all.ravel())
    n = spl(s_w)
    dn = spl(s_w, 1)
    kap = trk.interp(trk.kappa_radpm, s_w)
    chi = np.arctan2(dn, 1.0 - n * kap)
    shape = s_all.shape
    return n.reshape(shape), chi.reshape(shape), s_all


def _assemble(per_point: np.ndarray, u: np.ndarray, gamma_c: np.ndarray | None = None) -> InitialPoint:
    """(N, d+1, NX) → grid states and collocation states."""
    return InitialPoint(x=per_point[:, 0, :].copy(), u=u, xc=per_point[:, 1:, :].copy(), gamma_c=gamma_c)


def geometry_seed(grid: Grid, line: Raceline, veh: Vehicle, v_guess_mps: float) -> InitialPoint:
    n, chi, _ = _line_geometry(grid, line.d_m)
    pts = np.zeros(n.shape + (NX,))
    pts[..., 0] = v_guess_mps
    pts[..., 3] = n
    pts[..., 4] = chi
    return _assemble(pts, np.zeros((grid.n, NU)))


def inverse_slip_angle(force_ratio: np.ndarray, tyre: Tyre) -> np.ndarray:
    """Slip angle [rad] on the rising branch of the magic formula for F_y / D (sign kept)."""
    alpha = np.linspace(0.0, 1.0, 4001)
    ba = tyre.B * alpha
    ratio = np.sin(tyre.C * np.arctan(ba - tyre.E * (ba - np.arctan(ba))))
    peak = int(np.argmax(ratio))
    r = np.clip(np.abs(force_ratio), 0.0, ratio[peak] * 0.98)
    return np.sign(force_ratio) * np.interp(r, ratio[:peak + 1], alpha[:peak + 1])


def drivable_line(line: Raceline, veh: Vehicle) -> Raceline:
    """The line, with every stretch that turns tighter than the car can steer replaced by the
    minimum-curvature line's (±:data:`REPLACED_M` around each such point, with a smooth
    transition of :data:`RAMP_M`); the line itself where it has none.

    A centerline or a registered expert line can have kinks of 5–10 m radius (reference-line
    knots, registration spikes). No state of the car follows them, so a full seed built on them
    violates the dynamics there and costs IPOPT twice the iterations (docs/seeds.md); both lines
    lie in the corridor, so their blend does too.
    """
    limit = STEERABLE_SHARE * veh.max_curvature_radpm
    too_tight = np.abs(line.kappa_radpm) > limit
    if not too_tight.any():
        return line
    trk = line.track
    step_m = trk.length_m / trk.n_points
    mc = min_curvature(trk, veh.optimization_width_m).d_m
    d = line.d_m
    for _ in range(3):  # a transition can itself turn a little too tight: widen the stretch there
        stretch = maximum_filter1d(too_tight.astype(float), 2 * int(round(REPLACED_M / step_m)) + 1, mode="wrap")
        # 1 on the stretch (a smoothed step is 1/2 at its edge), then a Gaussian tail of RAMP_M
        weight = np.minimum(2.0 * gaussian_filter1d(stretch, RAMP_M / step_m, mode="wrap"), 1.0)
        d = (1.0 - weight) * d + weight * mc
        line = Raceline(trk, d)
        too_tight = np.abs(line.kappa_radpm) > limit
        if not too_tight.any():
            break
    return line


def full_seed(grid: Grid, line: Raceline, veh: Vehicle, grip_share: float = GRIP_SHARE) -> InitialPoint:
    trk = grid.track
    line = drivable_line(line, veh)
    n, chi, s_all = _line_geometry(grid, line.d_m)
    shape = n.shape
    n, chi = n.ravel(), chi.ravel()
    v_grid, a_grid = speed_profile(line.kappa_radpm, line.ds_m, replace(veh, mu=veh.mu * grip_share))
    s_w = trk.wrap(s_all.ravel())
    v = np.maximum(trk.interp(v_grid, s_w), 1.0)
    ax = trk.interp(a_grid, s_w)
    kap_line = trk.interp(line.kappa_radpm, s_w)
    m, lf, lr = veh.mass_kg, veh.cog_to_front_m, veh.cog_to_rear_m
    wb = lf + lr
    ay = v**2 * kap_line
    omega = v * kap_line
    # axle lateral forces by yaw balance, against axle capacity μ·F_z(1 + eps·F_z,wheel/F_z0)
    fz_f = m * G_MPS2 * lr / wb + veh.lift_coeff_front_kgpm * v**2
    fz_r = m * G_MPS2 * lf / wb + veh.lift_coeff_rear_kgpm * v**2
    tf, tr = veh.tyre_front, veh.tyre_rear
    cap_f = veh.mu * fz_f * (1.0 + tf.eps * 0.5 * fz_f / tf.fz0_n)
    cap_r = veh.mu * fz_r * (1.0 + tr.eps * 0.5 * fz_r / tr.fz0_n)
    alpha_f = inverse_slip_angle(m * ay * lr / wb / cap_f, tf)
    alpha_r = inverse_slip_angle(m * ay * lf / wb / cap_r, tr)
    beta = lr * kap_line - alpha_r
    delta = np.clip(alpha_f + beta + lf * kap_line, -0.98 * veh.steer_max_rad, 0.98 * veh.steer_max_rad)
    xi = chi - beta
    pts = np.stack([v, beta, omega, n, xi], axis=-1).reshape(shape + (NX,))
    # controls: interval averages of the point values
    f_long = m * ax + veh.drag_coeff_kgpm * v**2 + veh.rolling_resistance * m * G_MPS2
    t_mean = 0.5 * (veh.track_width_front_m + veh.track_width_rear_m)
    gamma = (m * ay * veh.cog_height_m / t_mean).reshape(shape)
    # controls are constant on an interval: the mean steering and one signed force, split
    # into drive or brake afterwards (an average of the two would overlap the pedals)
    delta_k = delta.reshape(shape).mean(axis=1)
    f_k = f_long.reshape(shape).mean(axis=1)
    v_k = v.reshape(shape)[:, 0]
    f_drive = np.clip(f_k, 0.0, np.minimum(veh.drive_force_max_n, veh.power_max_w / v_k))
    f_brake = np.clip(f_k, -veh.brake_force_max_n, 0.0)
    u = np.stack([delta_k, f_drive, f_brake, gamma.mean(axis=1)], axis=-1)
    return _assemble(pts, u, gamma_c=gamma[:, 1:].copy())
