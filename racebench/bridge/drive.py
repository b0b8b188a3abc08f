"""Closed-loop laps: the simulated car driven along a line by the pure-pursuit controller.

The car starts on the line's first point with the line's heading, speed and curvature (yaw rate
and steering set to match: a flying lap), and
a lap ends each time it crosses the line's start again. Per lap: lap time, mean speed (distance
driven / lap time), lateral tracking error |e| (distance from the centre of gravity to the
planned line: mean ± std and max over the control samples of the lap), and whether the car's
body (``width_m`` wide) left the track: with the ``track`` given, from the car's Frenet offset on
the track's reference line against the border widths (exact); without it, from the lateral error
against the line's ``d_left_m`` / ``d_right_m`` room (an approximation where the line's normal and
the reference line's differ much).

A new line (``line_source`` returns a message with another content) is taken over at the next
start-line crossing: a safe point, where the lap's numbers stay those of one line.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from racebench.bridge.controller import ControllerConfig, LineGeometry, PurePursuit
from racebench.bridge.message import LineMessage
from racebench.bridge.model import ModelConfig, SingleTrackModel, initial_state
from racebench.errors import InputError
from racebench.track import Track
from racebench.vehicle import Vehicle


@dataclass(frozen=True)
class LapResult:
    lap: int
    lap_time_s: float
    mean_speed_mps: float
    lat_err_mean_m: float
    lat_err_std_m: float
    lat_err_max_m: float
    off_track: bool
    off_track_max_m: float
    """How far the car's body got beyond a border at worst in this lap (0 on track)."""
    line_hash: str
    """SHA-256 (first 12 hex digits) of the line driven in this lap."""


@dataclass
class DriveResult:
    laps: list[LapResult]
    trace: dict[str, np.ndarray]
    """Per control sample: t_s, x_m, y_m, v_mps, lat_err_m, lap."""
    lines: list[LineMessage] = field(default_factory=list)
    """The lines driven, in order of take-over."""
    aborted: str = ""
    """Why the run stopped early (``""``: all laps done)."""

    def summary(self) -> dict[str, float]:
        """Mean ± std over the completed laps (lap time, mean speed, lateral error)."""
        if not self.laps:
            return {}
        lt = np.array([l.lap_time_s for l in self.laps])
        err = np.concatenate([self.trace["lat_err_m"][self.trace["lap"] == l.lap] for l in self.laps])
        return {
            "laps": len(self.laps), "lap_time_mean_s": float(lt.mean()), "lap_time_std_s": float(lt.std()),
            "mean_speed_mps": float(np.mean([l.mean_speed_mps for l in self.laps])),
            "lat_err_mean_m": float(np.mean(np.abs(err))), "lat_err_std_m": float(np.std(np.abs(err))),
            "lat_err_max_m": float(np.max(np.abs(err))), "off_track_laps": int(sum(l.off_track for l in self.laps)),
            "off_track_max_m": float(max(l.off_track_max_m for l in self.laps)),
        }


def _line_hash(msg: LineMessage) -> str:
    return msg.content_hash()[:12]


def off_track_excursion_m(track: Track, x_m: np.ndarray, y_m: np.ndarray, width_m: float) -> np.ndarray:
    """How far a car ``width_m`` wide at (x, y) reaches beyond the nearer border (≤ 0: on track)."""
    s, d = track.to_frenet(x_m, y_m)
    half = 0.5 * width_m
    return np.maximum(d + half - track.interp(track.w_left_m, s), -d + half - track.interp(track.w_right_m, s))


def drive(line: LineMessage, vehicle: Vehicle, laps: int = 10, *, track: Track | None = None,
          controller: ControllerConfig | None = None, model: ModelConfig | None = None,
          line_source: Callable[[], LineMessage | None] | None = None,
          on_lap: Callable[[LapResult], None] | None = None, realtime_factor: float | None = None,
          max_lateral_error_m: float = 3.0) -> DriveResult:
    """Drive ``laps`` laps; returns per-lap results and the trace.

    ``track`` (optional) makes the off-track check exact. ``line_source()`` is polled at every
    start-line crossing for a newer line. With
    ``realtime_factor`` (e.g. 1.0) the simulation is paced against the wall clock. The run stops
    early if the car is more than ``max_lateral_error_m`` off the line or stops.
    """
    if laps < 1:
        raise InputError(f"laps must be ≥ 1 (got {laps})")
    ctrl_cfg = controller or ControllerConfig()
    if realtime_factor is not None and not realtime_factor > 0:
        raise InputError(f"realtime_factor must be > 0 (got {realtime_factor})")
    sim = SingleTrackModel(vehicle, model)
    substeps = max(int(round(ctrl_cfg.period_s / sim.config.dt_s)), 1)
    period = substeps * sim.config.dt_s
    geo = LineGeometry(line)
    pilot = PurePursuit(geo, vehicle, ctrl_cfg)
    v0, kappa0 = geo.v[0] * ctrl_cfg.speed_scale, float(line.columns["kappa_radpm"][0])
    state = initial_state(geo.x[0], geo.y[0], line.columns["psi_rad"][0], v0)
    state[5], state[6] = v0 * kappa0, math.atan(vehicle.wheelbase_m * kappa0)  # already cornering as planned
    current_hash = _line_hash(line)
    used = [line]
    rec = {k: [] for k in ("t_s", "x_m", "y_m", "v_mps", "lat_err_m", "lap")}
    results: list[LapResult] = []
    t, lap, lap_start_t, off_track, off_max, dist = 0.0, 0, 0.0, False, 0.0, 0.0
    i_near, s_prev = None, 0.0
    half_width = 0.5 * vehicle.width_m
    max_time_s = laps * geo.length_m / max(float(np.min(geo.v)) * ctrl_cfg.speed_scale * 0.3, 0.3) + 10.0
    wall0 = time.monotonic()
    aborted = ""
    while lap < laps:
        delta_cmd, fx_cmd = pilot.command(state)
        x0, y0 = state[0], state[1]
        for _ in range(substeps):
            state = sim.step(state, delta_cmd, fx_cmd)
        t += period
        dist += math.hypot(state[0] - x0, state[1] - y0)
        i_near, s, e = geo.project(state[0], state[1], i_near)
        if track is None:
            beyond = max(e + half_width - geo.interp(geo.d_left, s), -e + half_width - geo.interp(geo.d_right, s))
            if beyond > 0:
                off_track = True
                off_max = max(off_max, beyond)
        for k, v in zip(rec, (t, state[0], state[1], math.hypot(state[3], state[4]), e, lap)):
            rec[k].append(v)
        if s < s_prev - 0.5 * geo.length_m and dist > 0.5 * geo.length_m:  # crossed the start line
            in_lap = np.asarray(rec["lap"]) == lap
            err = np.abs(np.asarray(rec["lat_err_m"])[in_lap])
            if track is not None:
                reach = off_track_excursion_m(track, np.asarray(rec["x_m"])[in_lap], np.asarray(rec["y_m"])[in_lap],
                                              vehicle.width_m)
                off_track, off_max = bool(reach.max() > 0), float(max(reach.max(), 0.0))
            frac = (geo.length_m - s_prev) / max(s + geo.length_m - s_prev, 1e-9)  # crossing within the period
            t_cross = t - period + period * min(max(frac, 0.0), 1.0)
            lap_time = t_cross - lap_start_t
            result = LapResult(lap, lap_time, dist / lap_time, float(err.mean()), float(err.std()),
                               float(err.max()), off_track, off_max, current_hash)
            results.append(result)
            if on_lap is not None:
                on_lap(result)
            lap, lap_start_t, off_track, off_max, dist = lap + 1, t_cross, False, 0.0, 0.0
            newer = line_source() if line_source is not None else None
            if newer is not None and _line_hash(newer) != current_hash:
                geo = LineGeometry(newer)
                pilot = PurePursuit(geo, vehicle, ctrl_cfg)
                current_hash = _line_hash(newer)
                used.append(newer)
                i_near = None
                i_near, s, e = geo.project(state[0], state[1], None)
        s_prev = s
        if abs(e) > max_lateral_error_m:
            aborted = f"left the line by {abs(e):.2f} m at t = {t:.2f} s"
            break
        if state[3] < 0.05:
            aborted = f"stopped at t = {t:.2f} s"
            break
        if t > max_time_s:
            aborted = f"no lap completed within {max_time_s:.0f} s"
            break
        if realtime_factor:
            ahead = t / realtime_factor - (time.monotonic() - wall0)
            if ahead > 0:
                time.sleep(ahead)
    trace = {k: np.asarray(v, float if k != "lap" else int) for k, v in rec.items()}
    return DriveResult(results, trace, used, aborted)
