"""Why a minimum-time solve failed, in one sentence a user can act on."""

from __future__ import annotations

import numpy as np

from racebench.mintime.config import MintimeConfig
from racebench.track import Track
from racebench.vehicle import Vehicle

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed", "Error_In_Step_Computation",
              "Not_Enough_Degrees_Of_Freedom", "Search_Direction_Becomes_Too_Small")


def narrow_sentence(track: Track, vehicle: Vehicle) -> str | None:
    room = track.w_left_m + track.w_right_m - vehicle.optimization_width_m
    if np.all(room >= 0):
        return None
    i = int(np.argmin(room))
    return (f"the track is narrower than the vehicle's optimization width "
            f"({vehicle.optimization_width_m:.2f} m): {track.w_left_m[i] + track.w_right_m[i]:.2f} m "
            f"at s = {track.s_m[i]:.1f} m")


def turning_sentence(track: Track, vehicle: Vehicle) -> str | None:
    """The car's kinematic turning radius against the tightest corner (generous to the car)."""
    r_car = 1.0 / vehicle.max_curvature_radpm
    i = int(np.argmax(np.abs(track.kappa_radpm)))
    r_track = 1.0 / max(abs(track.kappa_radpm[i]), 1e-9)
    outer = track.w_right_m[i] if track.kappa_radpm[i] > 0 else track.w_left_m[i]
    r_best = r_track + outer - 0.5 * vehicle.optimization_width_m
    if r_car <= r_best:
        return None
    return (f"the vehicle cannot turn the tightest corner: its smallest turning radius is "
            f"{r_car:.1f} m (wheelbase / tan(steer_max_rad = {vehicle.steer_max_rad:g})), the corner at "
            f"s = {track.s_m[i]:.1f} m has radius {r_track:.1f} m and at most {r_best:.1f} m on its outside edge")


def failure_message(status: str, track: Track, vehicle: Vehicle, cfg: MintimeConfig, iterations: int) -> str:
    """A sentence for a failed IPOPT run, naming the cap or the likely physical reason."""
    if status == "Maximum_Iterations_Exceeded":
        return f"IPOPT stopped at the iteration cap (max_iter = {cfg.max_iter}) before converging"
    if status in ("Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded"):
        return (f"IPOPT stopped at the time cap (max_time_s = {cfg.max_time_s:g}) after "
                f"{iterations} iterations, before converging")
    other = "geometry" if cfg.seed == "full" else "full"
    reasons = [r for r in (narrow_sentence(track, vehicle), turning_sentence(track, vehicle)) if r]
    if reasons:
        return f"no feasible lap (IPOPT: {status}): " + "; ".join(reasons)
    if status in INFEASIBLE:
        return (f"IPOPT found no feasible lap ({status}): the vehicle's limits (friction, power, "
                f"steering) may not allow this track, or the seed is too far off; try seed={other}")
    if status == "Invalid_Number_Detected":
        return (f"IPOPT met a NaN/inf in the model (e.g. the speed driven to zero); try seed={other} "
                "or a smaller step_m")
    return f"IPOPT ended with status {status}"
