"""The quasi-steady-state speed profile on a fixed line (forward–backward method).

The line stays as the seed gives it; only v(s) is computed. Per point, the tyres can transmit
F_max(v) = μ·(m·g + c_l·v²) in total (downforce adds load). Cornering needs F_y = m·v²·|κ|;
what is left for the longitudinal direction follows the friction ellipse,
F_x,avail = F_max·sqrt(1 − (F_y/F_max)²). Driving is further limited by the drive force and the
power (P/v), braking by the brake force; drag c_d·v² and rolling resistance act on both.
A forward pass applies the acceleration limits, a backward pass the braking limits, each
started at the slowest corner and run twice around the closed lap.
"""

from __future__ import annotations

import math

import numpy as np

from racebench.raceline import Raceline
from racebench.vehicle import G_MPS2, Vehicle


def cornering_speed_limit(kappa_radpm: np.ndarray, veh: Vehicle) -> np.ndarray:
    """Largest v with m·v²·|κ| = μ·(m·g + c_l·v²), capped at v_max."""
    m, mu, cl = veh.mass_kg, veh.mu, veh.lift_coeff_kgpm
    denom = m * np.abs(kappa_radpm) - mu * cl
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.sqrt(np.where(denom > 0, mu * m * G_MPS2 / denom, np.inf))
    return np.minimum(v, veh.v_max_mps)


def speed_profile(kappa_radpm: np.ndarray, ds_m: np.ndarray, veh: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """v(s) and a(s) on a closed line: ``ds_m[i]`` is the distance from point i to i+1."""
    n = len(kappa_radpm)
    v_lat = cornering_speed_limit(kappa_radpm, veh)
    m, mu, cl, cd = veh.mass_kg, veh.mu, veh.lift_coeff_kgpm, veh.drag_coeff_kgpm
    mg, cr = m * G_MPS2, veh.rolling_resistance
    f_drive, f_brake, power = veh.drive_force_max_n, veh.brake_force_max_n, veh.power_max_w
    kap = np.abs(kappa_radpm).tolist()
    ds = np.asarray(ds_m, float).tolist()
    v = v_lat.tolist()
    start = int(np.argmin(v_lat))

    def avail(vi: float, ki: float) -> tuple[float, float]:
        fz = mg + cl * vi * vi
        fmax = mu * fz
        fy = m * vi * vi * ki
        r = 1.0 - (fy / fmax) ** 2
        return (fmax * math.sqrt(r) if r > 0.0 else 0.0), fz

    # forward pass: acceleration limits (twice around so the start point is consistent)
    for k in range(2 * n):
        i = (start + k) % n
        j = (i + 1) % n
        vi = v[i]
        fx, fz = avail(vi, kap[i])
        fx = min(fx, f_drive, power / max(vi, 1.0))
        acc = (fx - cd * vi * vi - cr * fz) / m
        vj2 = vi * vi + 2.0 * acc * ds[i]
        vj = math.sqrt(vj2) if vj2 > 0.0 else 0.0
        if vj < v[j]:
            v[j] = vj
    # backward pass: braking limits
    for k in range(2 * n):
        j = (start - k) % n
        i = (j - 1) % n
        vj = v[j]
        fx, fz = avail(vj, kap[j])
        dec = (min(fx, f_brake) + cd * vj * vj + cr * fz) / m
        vi = math.sqrt(vj * vj + 2.0 * dec * ds[i])
        if vi < v[i]:
            v[i] = vi
    v_arr = np.asarray(v)
    v_next = np.roll(v_arr, -1)
    a_arr = (v_next**2 - v_arr**2) / (2.0 * np.asarray(ds_m))
    return v_arr, a_arr


def solve_qss(line: Raceline, veh: Vehicle) -> Raceline:
    """The line with its QSS speed profile, acceleration and lap time."""
    v, a = speed_profile(line.kappa_radpm, line.ds_m, veh)
    return line.with_speed(v, a)
