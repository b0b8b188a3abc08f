"""What a calibration fits to: real lap times and real speed traces, each on a line of its circuit.

* **Race laps** (``telemetry/f1-2025-race/<Track>/meta.json``): the dataset's selected clean
  race laps of one driver; the target is the fastest of them.
* **Speed trace** (``telemetry/tracinginsights-2026-sakhir-testing``): speed against distance of
  the fastest timed lap of the session with telemetry.

The line a target is evaluated on is the circuit's minimum-curvature line (``mc``) for the car's
width: the expert line (``gt``) of the dataset follows the drivers' path but carries curvature
spikes of up to 1.3 rad/m (a 0.8 m radius, e.g. Shanghai) from the registration that a fixed-line
speed profile turns into 12–25 km/h corners; the mc line is smooth and, like the real line, close
to time-optimal. Lines are cached under ``$RACEBENCH_CACHE/calibration``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from racebench.data import cache_dir, find_data
from racebench.errors import InputError
from racebench.raceline import Raceline
from racebench.tumdb import load_track

RACE_SOURCE = "telemetry/f1-2025-race"
TESTING_SOURCE = "telemetry/tracinginsights-2026-sakhir-testing"


@dataclass(frozen=True)
class LapTarget:
    """A real lap time on a circuit; the model's lap on ``line`` should be ``factor``·lap_time_s."""

    track: str
    line: Raceline
    lap_time_s: float
    source: str


@dataclass(frozen=True)
class TraceTarget:
    """A real speed trace v(distance) and its lap time, to be matched on ``line``."""

    track: str
    line: Raceline
    distance_m: np.ndarray
    v_mps: np.ndarray
    lap_time_s: float
    source: str


def race_tracks() -> list[str]:
    """The circuits of the 2025 race-lap source (empty if it is not installed)."""
    root = find_data(RACE_SOURCE)
    return sorted(p.parent.name for p in root.glob("*/meta.json")) if root else []


def race_lap_time_s(track: str) -> tuple[float, str]:
    """The fastest selected 2025 race lap of ``track`` and a description of where it comes from."""
    root = find_data(RACE_SOURCE)
    meta_path = root / track / "meta.json" if root else None
    if meta_path is None or not meta_path.is_file():
        known = ", ".join(race_tracks()) or "none installed"
        raise InputError(f"track '{track}': no race lap data ({RACE_SOURCE}/{track}/meta.json; known: {known})")
    meta = json.loads(meta_path.read_text())
    laps = [lap for lap in meta.get("laps", []) if isinstance(lap.get("lap_time_s"), (int, float))]
    if not laps:
        raise InputError(f"track '{track}': {meta_path} has no lap_time_s")
    best = min(laps, key=lambda lap: lap["lap_time_s"])
    return float(best["lap_time_s"]), (f"{meta.get('season')} {meta.get('event')} {meta.get('session')}, "
                                       f"{meta.get('driver')} lap {best.get('lap')} ({best.get('compound')})")


def fit_line(track: str, width_m: float, step_m: float = 2.0) -> Raceline:
    """The minimum-curvature line of TUM circuit ``track`` for a car ``width_m`` wide (cached)."""
    from racebench.mincurv import min_curvature

    tr = load_track(track, step_m)
    path = cache_dir() / "calibration" / f"{track}_mc_w{width_m:g}_s{step_m:g}_n{tr.n_points}.npy"
    if path.is_file():
        d = np.load(path)
        if d.shape == tr.s_m.shape:
            return Raceline(tr, d)
    d = min_curvature(tr, width_m).d_m
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, d)
    return Raceline(tr, d)


def race_target(track: str, width_m: float, step_m: float = 2.0) -> LapTarget:
    lap, source = race_lap_time_s(track)
    return LapTarget(track, fit_line(track, width_m, step_m), lap, source)


@dataclass(frozen=True)
class TestingLap:
    """One lap of the testing session with telemetry: number, time, v and |a_y| over distance."""

    lap: int
    lap_time_s: float
    distance_m: np.ndarray
    v_mps: np.ndarray
    driver: str
    ay_mps2: np.ndarray
    """Lateral acceleration (the source's ``acc_y``), for the grip envelope."""

    def covers(self, track_length_m: float) -> bool:
        """Telemetry over the whole circuit: distance within 3 % of its length, no gap over 100 m."""
        span = self.distance_m[-1] - self.distance_m[0]
        return abs(span / track_length_m - 1) < 0.03 and bool(np.max(np.diff(self.distance_m)) < 100.0)


def testing_laps(driver: str = "VER", session: str = "Practice 1") -> list[TestingLap]:
    """Timed laps of the 2026 Sakhir testing session that have a telemetry file, fastest first."""
    root = find_data(TESTING_SOURCE)
    folder = root / session / driver if root else None
    if folder is None or not (folder / "laptimes.json").is_file():
        raise InputError(f"no testing telemetry for {driver} in {TESTING_SOURCE}/{session}")
    times = json.loads((folder / "laptimes.json").read_text())
    out = []
    for lap, t in zip(times["lap"], times["time"]):
        tel = folder / f"{lap}_tel.json"
        if not isinstance(t, (int, float)) or not tel.is_file():
            continue
        data = json.loads(tel.read_text())["tel"]
        dist = np.asarray(data["distance"], float)
        v = np.asarray(data["speed"], float) / 3.6
        out.append(TestingLap(int(lap), float(t), dist, v, driver, np.asarray(data.get("acc_y", np.full(dist.shape, np.nan)), float)))
    return sorted(out, key=lambda lap: lap.lap_time_s)


def representative_lap(laps: list[TestingLap], track_length_m: float) -> TestingLap:
    """The fastest lap whose telemetry covers the circuit (:meth:`TestingLap.covers`) — an out-lap
    or a lap cut short is no speed reference."""
    for lap in laps:
        if lap.covers(track_length_m):
            return lap
    raise InputError("no testing lap with telemetry covering the whole circuit")


def fastest_covering_laps(laps: list[TestingLap], track_length_m: float, n: int = 10) -> list[TestingLap]:
    """The ``n`` fastest laps that cover the circuit (the grip envelope's sample)."""
    return [lap for lap in laps if lap.covers(track_length_m)][:n]


def trace_target(track: str, width_m: float, step_m: float = 2.0, driver: str = "VER") -> TraceTarget:
    """The fastest representative testing lap of ``track`` (only Sakhir has one) as a trace target."""
    if track != "Sakhir":
        raise InputError(f"track '{track}': no speed trace data (only Sakhir has one, in {TESTING_SOURCE})")
    line = fit_line(track, width_m, step_m)
    lap = representative_lap(testing_laps(driver), line.length_m)
    return TraceTarget(track, line, lap.distance_m - lap.distance_m[0], lap.v_mps, lap.lap_time_s,
                       f"2026 pre-season testing Sakhir, {lap.driver} lap {lap.lap}")


