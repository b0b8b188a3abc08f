"""The quasi-steady-state speed profile on a fixed line (forward–backward method).

The line stays as the seed gives it; only v(s) is computed. Per point, the tyres can transmit
F_max(v) = μ·(m·g + c_l·v²) in total (downforce adds load). Cornering needs F_y = m·v²·|κ|;
what is left for the longitudinal direction follows the friction ellipse,
F_x,avail = F_max·sqrt(1 − (F_y/F_max)²). Driving is further limited by the drive force and the
power (P/v), braking by the brake force; drag c_d·v² and rolling resistance act on both.
A forward pass applies the acceleration limits, a backward pass the braking limits, each
started at the slowest corner and run twice around the closed lap (:func:`forward_backward`,
shared with :mod:`racebench.qss_axles`, the profile with the minimum-time model's tyre limits).
"""

from __future__ import annotations

import math
from typing import Callable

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


def forward_backward(v_lat: np.ndarray, ds_m, accel: Callable[[float, int], float],
                     decel: Callable[[float, int], float]) -> tuple[np.ndarray, np.ndarray]:
    """The forward–backward pass on a closed line: v(s) and a(s) from the cornering limit.

    ``accel(v, i)`` is the largest acceleration [m/s²] at point i driving at v, ``decel(v, j)``
    the largest deceleration [m/s²] (positive) at point j; ``ds_m[i]`` is the distance from
    point i to i+1. Each pass starts at the slowest corner and goes twice around the lap, so
    the start point is consistent.
    """
    n = len(v_lat)
    ds = np.asarray(ds_m, float).tolist()
    v = np.asarray(v_lat, float).tolist()
    start = int(np.argmin(v_lat))
    for k in range(2 * n):  # forward: acceleration limits
        i = (start + k) % n
        j = (i + 1) % n
        vi = v[i]
        vj2 = vi * vi + 2.0 * accel(vi, i) * ds[i]
        vj = math.sqrt(vj2) if vj2 > 0.0 else 0.0
        if vj < v[j]:
            v[j] = vj
    for k in range(2 * n):  # backward: braking limits
        j = (start - k) % n
        i = (j - 1) % n
        vj = v[j]
        vi = math.sqrt(vj * vj + 2.0 * decel(vj, j) * ds[i])
        if vi < v[i]:
            v[i] = vi
    v_arr = np.asarray(v)
    v_next = np.roll(v_arr, -1)
    a_arr = (v_next**2 - v_arr**2) / (2.0 * np.asarray(ds_m))
    return v_arr, a_arr


def speed_profile(kappa_radpm: np.ndarray, ds_m: np.ndarray, veh: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """v(s) and a(s) of the point mass on a closed line: ``ds_m[i]`` is the distance from point i to i+1."""
    m, mu, cl, cd = veh.mass_kg, veh.mu, veh.lift_coeff_kgpm, veh.drag_coeff_kgpm
    mg, cr = m * G_MPS2, veh.rolling_resistance
    f_drive, f_brake, power = veh.drive_force_max_n, veh.brake_force_max_n, veh.power_max_w
    kap = np.abs(kappa_radpm).tolist()

    def avail(vi: float, ki: float) -> tuple[float, float]:
        fz = mg + cl * vi * vi
        fmax = mu * fz
        fy = m * vi * vi * ki
        r = 1.0 - (fy / fmax) ** 2
        return (fmax * math.sqrt(r) if r > 0.0 else 0.0), fz

    def accel(vi: float, i: int) -> float:
        fx, fz = avail(vi, kap[i])
        fx = min(fx, f_drive, power / max(vi, 1.0))
        return (fx - cd * vi * vi - cr * fz) / m

    def decel(vj: float, j: int) -> float:
        fx, fz = avail(vj, kap[j])
        return (min(fx, f_brake) + cd * vj * vj + cr * fz) / m

    return forward_backward(cornering_speed_limit(kappa_radpm, veh), ds_m, accel, decel)


def solve_qss(line: Raceline, veh: Vehicle) -> Raceline:
    """The line with its QSS speed profile, acceleration and lap time."""
    v, a = speed_profile(line.kappa_radpm, line.ds_m, veh)
    return line.with_speed(v, a)
