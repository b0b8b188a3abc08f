"""``tracinginsights``: the TracingInsights per-lap layout,
``<Event>/<Session>/<DRV>/<lap>_tel.json`` with ``laptimes.json`` beside the lap files.

The location may be a season folder (events named like ``Bahrain Grand Prix``), one event's
folder (sessions inside) or one session's folder (driver folders inside); for an event or session
folder the track is taken from ``--track`` or from a TUM name in the folder's path
(``tracinginsights-2026-sakhir-testing`` → Sakhir). Positions are in 1/10 m.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from racebench.data import LOOKUP_ORDER, find_data
from racebench.dataset.model import Session, gaps_at_line, lap_positions, timing_frame
from racebench.dataset.sources import EVENT_NAMES, read_json, track_from_folder_name
from racebench.errors import InputError
from racebench.tumdb import track_names

DEFAULT_RELATIVE = "telemetry/tracinginsights-2026-sakhir-testing"
TEL_FILE = re.compile(r"^(\d+)_tel\.json$")


class TracingInsightsLaps:
    name = "tracinginsights"
    description = "TracingInsights layout <Event>/<Session>/<DRV>/<lap>_tel.json + laptimes.json"

    def default_location(self) -> str | None:
        found = find_data(DEFAULT_RELATIVE)
        return str(found) if found else None

    def tracks(self, location: str) -> list[str]:
        root = _dir(location)
        kind = _kind(root)
        if kind == "season":
            return sorted(t for t, ev in EVENT_NAMES.items() if (root / ev).is_dir())
        track = _track_from_path(root)
        return [track] if track else []

    def session(self, track: str, location: str, *, session: str = "Race", driver: str | None = None) -> Session:
        root = _dir(location)
        notes: list[str] = []
        kind = _kind(root)
        if kind == "season":
            if track not in EVENT_NAMES:
                raise InputError(f"{root}: no Grand Prix is known for track '{track}' "
                                 f"(known: {', '.join(sorted(EVENT_NAMES))})")
            root, kind = root / EVENT_NAMES[track], "event"
            if not root.is_dir():
                raise InputError(f"{root}: no such event folder for track '{track}'")
        if kind == "event":
            sessions = sorted(p.name for p in root.iterdir() if p.is_dir() and _kind(p) == "session")
            if session in sessions:
                root = root / session
            elif len(sessions) == 1:
                notes.append(f"session '{session}' not in {root}; used its only session '{sessions[0]}'")
                root = root / sessions[0]
            else:
                raise InputError(f"{root}: no session '{session}' (have: {', '.join(sessions) or 'none'})")
        event_dir = root.parent
        drivers = sorted(p.name for p in root.iterdir() if (p / "laptimes.json").is_file())
        if driver and driver not in drivers:
            raise InputError(f"{root}: no folder for driver {driver} (have: {', '.join(drivers)})")
        rows = []
        for drv in drivers:
            rows += _timing_rows(root / drv / "laptimes.json", drv)
        timing = timing_frame(rows)
        end = np.array([r.get("_end_s", np.nan) for r in rows], dtype=float)
        if len(drivers) > 1 and np.isfinite(end).any():
            timing["gap_ahead_s"], timing["gap_behind_s"] = gaps_at_line(timing["driver"], end)
        if driver:
            timing = timing[timing["driver"] == driver].reset_index(drop=True)

        def load_lap(drv: str, lap: int):
            path = root / drv / f"{lap}_tel.json"
            data = read_json(path)
            tel = data.get("tel", data) if isinstance(data, dict) else None
            if not isinstance(tel, dict) or "x" not in tel or "y" not in tel:
                raise InputError(f"{path}: expected {{'tel': {{'x': [...], 'y': [...]}}}}")
            return lap_positions(drv, lap, tel["x"], tel["y"], str(path))

        season = re.search(r"(19|20)\d\d", str(root))
        return Session(
            track=track, source=self.name, location=str(root),
            season=int(season.group(0)) if season else None, event=event_dir.name,
            session=root.name, units_m=0.1, timing=timing, load_lap=load_lap, notes=notes,
        )


def _timing_rows(path: Path, driver: str) -> list[dict]:
    """laptimes.json (parallel arrays, 'None' for missing) → timing rows of one driver."""
    data = read_json(path)
    if not isinstance(data, dict) or "lap" not in data:
        raise InputError(f"{path}: expected parallel arrays with at least 'lap'")
    n = len(data["lap"])
    for key, values in data.items():
        if isinstance(values, list) and len(values) != n:
            raise InputError(f"{path}: '{key}' has {len(values)} values but 'lap' has {n}")

    def col(key):
        values = data.get(key)
        return values if isinstance(values, list) else [None] * n

    fields = {"time": "lap_time_s", "compound": "compound", "stint": "stint", "status": "track_status",
              "pin": "pit_in", "pout": "pit_out", "iacc": "accurate", "del": "deleted",
              "wR": "rainfall", "pos": "position", "sesT": "_end_s"}
    cols = {ours: col(theirs) for theirs, ours in fields.items()}
    rows = []
    for i in range(n):
        row = {"driver": driver, "lap": data["lap"][i]}
        for ours, values in cols.items():
            v = values[i]
            row[ours] = None if v in ("None", "nan", "") else v
        if row["_end_s"] is not None:
            try:
                row["_end_s"] = float(row["_end_s"])
            except (TypeError, ValueError):
                row["_end_s"] = np.nan
        else:
            row["_end_s"] = np.nan
        rows.append(row)
    return rows


def _dir(location: str | None) -> Path:
    if not location:
        raise InputError(f"tracinginsights: no telemetry folder given and none found (looked in {LOOKUP_ORDER})")
    root = Path(location).expanduser()
    if not root.is_dir():
        raise InputError(f"{root}: telemetry folder does not exist")
    return root


def _kind(folder: Path) -> str:
    """'session' (driver folders with laptimes.json), 'event' (session folders) or 'season'."""
    subdirs = [p for p in folder.iterdir() if p.is_dir()]
    if any((p / "laptimes.json").is_file() for p in subdirs):
        return "session"
    if any(any((q / "laptimes.json").is_file() for q in p.iterdir() if q.is_dir()) for p in subdirs):
        return "event"
    return "season"


def _track_from_path(folder: Path) -> str | None:
    known = track_names() or list(EVENT_NAMES)
    for part in [folder, folder.parent, folder.parent.parent]:
        hit = track_from_folder_name(part, known)
        if hit:
            return hit
    return None
