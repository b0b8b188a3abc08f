"""The quasi-steady speed profile with the minimum-time model's tyre limits (calibration, full seeds).

:mod:`racebench.qss` is a point mass whose tyres transmit μ·(m·g + c_l·v²) in any direction. The
minimum-time model (:mod:`racebench.mintime.model`) differs in three ways that matter for a
Formula 1 car, and this profile takes over the first two:

1. **Load sensitivity.** mintime's lateral peak per wheel is μ·F_z·(1 + ε·F_z/F_z0). At 6–9 kN per
   wheel with the old f1 tyre (F_z0 = 3 kN, ε = −0.1) that is 20–30 % less than μ·F_z, which qss
   does not know. Here each axle's lateral capacity is μ·F_z,a·(1 + ε·F_z,a/(2·F_z0)) (its two
   wheels at equal load F_z,a/2); the friction circle keeps radius μ·F_z per axle as mintime's
   Kamm circle does (its longitudinal limit has no load sensitivity).
2. **Axles.** Loads per axle from the static split and each axle's own downforce; in steady
   cornering the front axle carries l_r/l of m·v²·κ and the rear l_f/l, so the weaker axle
   limits. Drive and brake forces split by the vehicle's drive/brake shares (RWD: traction from
   the rear axle only).
3. **Lateral load transfer.** With ε < 0 an axle whose wheels carry F_z,a/2 ± ΔF grips less
   than one with equal loads: capacity μ·[F_z,a + (ε/F_z0)·(F_z,a²/2 + 2·ΔF²)], with
   ΔF = k_a·m·a_y·h/t̄ split by the roll share k_a, as mintime's γ_y and
   :func:`racebench.mintime.model.steady_state_lateral_accel` do.
4. **Not modelled** (mintime has it): longitudinal load transfer, the yaw and side-slip
   dynamics, the actuator lags, and the line itself (qss keeps the line fixed, mintime
   optimizes it). The calibration checks the remaining gap against mintime runs and documents it.
Drag, rolling resistance, drive/brake force and power limits are those of qss and mintime.
"""

from __future__ import annotations

import math

import numpy as np

from racebench.qss import forward_backward
from racebench.raceline import Raceline, lap_time_from_speed
from racebench.vehicle import G_MPS2, Vehicle


def _axles(veh: Vehicle):
    """(static load, downforce coeff, lateral demand share, ε/(2F_z0), ΔF per unit a_y) per axle,
    front first."""
    wb = veh.wheelbase_m
    m_g = veh.mass_kg * G_MPS2
    transfer = veh.mass_kg * veh.cog_height_m / (0.5 * (veh.track_width_front_m + veh.track_width_rear_m))
    return (
        (m_g * veh.cog_to_rear_m / wb, veh.lift_coeff_front_kgpm, veh.cog_to_rear_m / wb,
         veh.tyre_front.eps / (2.0 * veh.tyre_front.fz0_n), veh.roll_share_front * transfer),
        (m_g * veh.cog_to_front_m / wb, veh.lift_coeff_rear_kgpm, veh.cog_to_front_m / wb,
         veh.tyre_rear.eps / (2.0 * veh.tyre_rear.fz0_n), (1.0 - veh.roll_share_front) * transfer),
    )


def cornering_speed_limit(kappa_radpm: np.ndarray, veh: Vehicle) -> np.ndarray:
    """Largest v at which both axles carry their share of m·v²·|κ| (load sensitivity and lateral
    load transfer included).

    Per axle, with w = v², F_z = a + b·w, e = ε/(2·F_z0) and ΔF = t·|κ|·w: share·m·|κ|·w =
    μ·[F_z·(1 + e·F_z) + 4·e·ΔF²] is a quadratic A·w² + B·w + C = 0 (A = μ·e·(b² + 4·t²·κ²),
    B = μ·b·(1 + 2·e·a) − share·m·|κ|, C = μ·a·(1 + e·a)); its smallest positive root is the
    limit. Capped at v_max.
    """
    k = np.abs(np.asarray(kappa_radpm, float))
    m, mu = veh.mass_kg, veh.mu
    w_lim = np.full(k.shape, np.inf)
    for a, b, share, e, t in _axles(veh):
        qa = mu * e * (b * b + 4.0 * t * t * k * k)
        qb = mu * b * (1.0 + 2.0 * e * a) - share * m * k
        qc = mu * a * (1.0 + e * a)
        with np.errstate(divide="ignore", invalid="ignore"):
            if np.all(np.abs(qa) < 1e-15):
                w = np.where(qb < 0, -qc / qb, np.inf)
            else:
                disc = np.maximum(qb * qb - 4.0 * qa * qc, 0.0)
                r1 = (-qb - np.sqrt(disc)) / (2.0 * qa)
                r2 = (-qb + np.sqrt(disc)) / (2.0 * qa)
                roots = np.stack([r1, r2])
                roots = np.where(roots > 0, roots, np.inf)
                w = roots.min(axis=0)
        w_lim = np.minimum(w_lim, w)
    return np.minimum(np.sqrt(w_lim), veh.v_max_mps)


def speed_profile(kappa_radpm: np.ndarray, ds_m: np.ndarray, veh: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """v(s) and a(s) on a closed line (:func:`racebench.qss.forward_backward` with these limits)."""
    m, mu, cd, cr = veh.mass_kg, veh.mu, veh.drag_coeff_kgpm, veh.rolling_resistance
    (af, bf, sf, _, _), (ar, br, sr, _, _) = _axles(veh)
    kd, kb = veh.drive_share_front, veh.brake_share_front
    f_drive, f_brake, power = veh.drive_force_max_n, veh.brake_force_max_n, veh.power_max_w
    kap = np.abs(kappa_radpm).tolist()
    resist = cr * (m * G_MPS2)

    def circle(fz: float, fy: float) -> float:
        cap = mu * fz
        r = 1.0 - (fy / cap) ** 2
        return cap * math.sqrt(r) if r > 0.0 else 0.0

    def axle_forces(vi: float, ki: float) -> tuple[float, float]:
        """Longitudinal force each axle has left beside its share of the cornering force."""
        w = vi * vi
        fy = m * w * ki
        return circle(af + bf * w, sf * fy), circle(ar + br * w, sr * fy)

    def accel(vi: float, i: int) -> float:
        fx_f, fx_r = axle_forces(vi, kap[i])
        drive = min(fx_f / kd if kd > 0 else math.inf, fx_r / (1.0 - kd) if kd < 1 else math.inf)
        fx = min(drive, f_drive, power / max(vi, 1.0))
        return (fx - cd * vi * vi - resist) / m

    def decel(vj: float, j: int) -> float:
        fx_f, fx_r = axle_forces(vj, kap[j])
        brake = min(fx_f / kb if kb > 0 else math.inf, fx_r / (1.0 - kb) if kb < 1 else math.inf)
        return (min(brake, f_brake) + cd * vj * vj + resist) / m

    return forward_backward(cornering_speed_limit(kappa_radpm, veh), ds_m, accel, decel)


def lap_time_s(line: Raceline, veh: Vehicle) -> float:
    """Lap time of ``veh`` on the fixed ``line`` with this profile."""
    v, _ = speed_profile(line.kappa_radpm, line.ds_m, veh)
    return lap_time_from_speed(line.ds_m, v)


def lateral_limit_g(veh: Vehicle, v_mps: float) -> float:
    """Steady-state lateral acceleration [g] the profile's tyres allow at speed ``v_mps``
    (weaker axle, load sensitivity included): a plausibility figure for a fitted car."""
    w = v_mps * v_mps
    lo, hi = 0.0, 100.0 * G_MPS2
    for _ in range(60):  # bisection on a_y: capacity with the transfer of a_y against demand
        ay = 0.5 * (lo + hi)
        ok = all(veh.mu * ((a + b * w) * (1.0 + e * (a + b * w)) + 4.0 * e * (t * ay) ** 2) >= share * veh.mass_kg * ay
                 for a, b, share, e, t in _axles(veh))
        lo, hi = (ay, hi) if ok else (lo, ay)
    return float(lo / G_MPS2)
