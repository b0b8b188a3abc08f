"""``fastf1``: a session loaded with FastF1 (optional extra: ``pip install 'racebench[fastf1]'``).

Location ``SEASON[/EVENT[/SESSION]]``, e.g. ``fastf1:2025`` (the event comes from the track:
Sakhir → Bahrain Grand Prix) or ``fastf1:2025/Bahrain Grand Prix/R``. FastF1 keeps its own cache
under ``<racebench cache>/fastf1``. Everything after FastF1 hands over its DataFrames
(:func:`session_from_fastf1`) works without FastF1 installed, which is how it is tested.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from racebench.data import cache_dir
from racebench.dataset.model import Session, gaps_at_line, lap_positions, timing_frame
from racebench.dataset.sources import EVENT_NAMES
from racebench.errors import InputError

if TYPE_CHECKING:  # pandas is imported where FastF1's tables are converted
    import pandas as pd

POSITION_UNITS_M = 0.1
"""FastF1 X/Y position channels are in 1/10 m."""


class FastF1Laps:
    name = "fastf1"
    description = "FastF1 live-timing data (optional extra); location SEASON[/EVENT[/SESSION]]"

    def default_location(self) -> str | None:
        return None

    def tracks(self, location: str) -> list[str]:
        season, event, _ = parse_location(location)
        if event:
            return [t for t, ev in EVENT_NAMES.items() if ev.lower() == event.lower()]
        fastf1 = import_fastf1()
        schedule = fastf1.get_event_schedule(season, include_testing=False)
        held = {str(name).lower() for name in schedule["EventName"]}
        return sorted(t for t, ev in EVENT_NAMES.items() if ev.lower() in held)

    def session(self, track: str, location: str, *, session: str = "Race", driver: str | None = None) -> Session:
        season, event, sess = parse_location(location)
        event = event or EVENT_NAMES.get(track)
        if not event:
            raise InputError(f"fastf1:{location}: no Grand Prix is known for track '{track}'; "
                             f"give it: fastf1:{season}/EVENT/SESSION")
        fastf1 = import_fastf1()
        cache = cache_dir() / "fastf1"
        cache.mkdir(parents=True, exist_ok=True)
        fastf1.Cache.enable_cache(str(cache))
        try:
            ses = fastf1.get_session(season, event, sess or session)
            ses.load(laps=True, telemetry=True, weather=True, messages=False)
        except Exception as exc:  # FastF1 raises many kinds; the user needs one line
            raise InputError(f"fastf1:{season}/{event}/{sess or session}: cannot be loaded ({exc})") from None
        laps = ses.laps

        def get_pos(drv: str, lap: int) -> pd.DataFrame:
            return laps.pick_drivers(drv).pick_laps(lap).get_pos_data()

        return session_from_fastf1(track, laps, ses.weather_data, get_pos, season=season, event=event,
                                   session=str(sess or session), location=f"{season}/{event}/{sess or session}",
                                   driver=driver)


def parse_location(location: str) -> tuple[int, str | None, str | None]:
    parts = [p.strip() for p in str(location).split("/") if p.strip()]
    try:
        season = int(parts[0])
    except (IndexError, ValueError):
        raise InputError(f"fastf1:{location}: expected SEASON[/EVENT[/SESSION]], "
                         "e.g. 2025/Bahrain Grand Prix/R") from None
    return season, (parts[1] if len(parts) > 1 else None), (parts[2] if len(parts) > 2 else None)


def import_fastf1():
    try:
        import fastf1
    except ImportError:
        raise InputError("the fastf1 source needs FastF1: pip install 'racebench[fastf1]'") from None
    return fastf1


def _seconds(series: pd.Series) -> np.ndarray:
    import pandas as pd

    return pd.to_timedelta(series).dt.total_seconds().to_numpy(dtype=float)


def timing_from_fastf1(laps: pd.DataFrame, weather: pd.DataFrame | None = None) -> pd.DataFrame:
    """FastF1 ``Laps`` (+ ``weather_data``) → the pipeline's timing table (see TIMING_COLUMNS)."""
    need = ("Driver", "LapNumber", "LapTime", "Time")
    missing = [c for c in need if c not in laps.columns]
    if missing:
        raise InputError(f"FastF1 laps: missing column(s) {', '.join(missing)}")
    n = len(laps)

    def opt(col, fn=lambda s: s.tolist()):
        return fn(laps[col]) if col in laps.columns else [None] * n

    end_s = _seconds(laps["Time"])
    df = timing_frame([dict(zip(
        ("driver", "lap", "lap_time_s", "compound", "stint", "track_status", "pit_in", "pit_out",
         "accurate", "deleted", "position"), row)) for row in zip(
        laps["Driver"].astype(str), laps["LapNumber"].astype(float).astype(int), _seconds(laps["LapTime"]),
        opt("Compound"), opt("Stint"), opt("TrackStatus"),
        opt("PitInTime", lambda s: s.notna().tolist()), opt("PitOutTime", lambda s: s.notna().tolist()),
        opt("IsAccurate"), opt("Deleted"), opt("Position"))])
    df["gap_ahead_s"], df["gap_behind_s"] = gaps_at_line(df["driver"], end_s)
    if weather is not None and len(weather) and {"Time", "Rainfall"} <= set(weather.columns):
        if "LapStartTime" in laps.columns:
            start_s = _seconds(laps["LapStartTime"])
        else:
            start_s = end_s - df["lap_time_s"].to_numpy()
        rain = rain_during(start_s, end_s, _seconds(weather["Time"]), weather["Rainfall"].to_numpy(dtype=bool))
        import pandas as pd

        df["rainfall"] = pd.Series(rain, index=df.index, dtype=object)
    return df


def rain_during(start_s, end_s, weather_t_s, rainfall) -> list[bool | None]:
    """Whether any weather sample from the last one before a lap's start to its end reports rain."""
    order = np.argsort(weather_t_s)
    t, rain = np.asarray(weather_t_s)[order], np.asarray(rainfall)[order]
    wet_count = np.concatenate([[0], np.cumsum(rain)])
    out: list[bool | None] = []
    for a, b in zip(start_s, end_s):
        if not (np.isfinite(a) and np.isfinite(b)):
            out.append(None)
            continue
        i0 = max(np.searchsorted(t, a, side="right") - 1, 0)
        i1 = np.searchsorted(t, b, side="right")
        out.append(bool(wet_count[i1] - wet_count[i0] > 0) if i1 > i0 else None)  # Python bools
    return out


def positions_from_fastf1(driver: str, lap: int, pos: pd.DataFrame, label: str):
    """FastF1 position data of one lap (``get_pos_data()`` or merged telemetry) → LapPositions.

    Points flagged ``Status != 'OnTrack'`` are dropped; where a ``Source`` column exists, the
    points it marks ``pos`` are the raw fixes (the others are interpolated onto car-data times).
    """
    for col in ("X", "Y"):
        if col not in pos.columns:
            raise InputError(f"{label}: FastF1 position data has no '{col}' column")
    if "Status" in pos.columns:
        pos = pos[pos["Status"].astype(str) == "OnTrack"]
    raw = (pos["Source"].astype(str) == "pos").to_numpy() if "Source" in pos.columns else None
    return lap_positions(driver, lap, pos["X"].to_numpy(), pos["Y"].to_numpy(), label, raw=raw)


def session_from_fastf1(track: str, laps: pd.DataFrame, weather: pd.DataFrame | None,
                        get_pos: Callable[[str, int], pd.DataFrame], *, season: int, event: str,
                        session: str, location: str, driver: str | None = None) -> Session:
    """A :class:`Session` from what FastF1 hands over: Laps, weather and per-lap position data."""
    timing = timing_from_fastf1(laps, weather)
    if driver:
        if driver not in set(timing["driver"]):
            raise InputError(f"fastf1:{location}: no laps of driver {driver}")
        timing = timing[timing["driver"] == driver].reset_index(drop=True)

    def load_lap(drv: str, lap: int):
        label = f"fastf1:{location} {drv} lap {lap}"
        try:
            pos = get_pos(drv, lap)
        except Exception as exc:
            raise InputError(f"{label}: no position data ({exc})") from None
        return positions_from_fastf1(drv, lap, pos, label)

    return Session(track=track, source="fastf1", location=location, season=season, event=event,
                   session=session, units_m=POSITION_UNITS_M, timing=timing, load_lap=load_lap)
