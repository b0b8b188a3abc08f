"""``f1-race``: one folder per TUM track with ``lap_<N>.json`` ({"x": [...], "y": [...]}) and
``meta.json`` (season, event, driver, per-lap timing), as in ``shared/data/telemetry/f1-2025-race``.

Positions are FastF1/TracingInsights coordinates in 1/10 m unless ``meta.json`` gives ``units_m``.
"""

from __future__ import annotations

import re
from pathlib import Path

from racebench.data import LOOKUP_ORDER, find_data
from racebench.dataset.model import Session, lap_positions, timing_frame
from racebench.dataset.sources import read_json
from racebench.errors import InputError

DEFAULT_RELATIVE = "telemetry/f1-2025-race"
LAP_FILE = re.compile(r"^lap_(\d+)\.json$")


class F1RaceLaps:
    name = "f1-race"
    description = "per-circuit folders of lap_<N>.json + meta.json (shared/data/telemetry/f1-2025-race)"

    def default_location(self) -> str | None:
        found = find_data(DEFAULT_RELATIVE)
        return str(found) if found else None

    def tracks(self, location: str) -> list[str]:
        root = _root(location)
        return sorted(p.name for p in root.iterdir()
                      if p.is_dir() and (any(p.glob("lap_*.json")) or (p / "meta.json").is_file()))

    def session(self, track: str, location: str, *, session: str = "Race", driver: str | None = None) -> Session:
        folder = _root(location) / track
        if not folder.is_dir():
            raise InputError(f"{folder}: no telemetry folder for track '{track}' "
                             f"(have: {', '.join(self.tracks(location)) or 'none'})")
        meta_path = folder / "meta.json"
        meta = read_json(meta_path) if meta_path.is_file() else {}
        notes = [] if meta else [f"{meta_path}: missing, so no lap timing could be checked"]
        drv = str(meta.get("driver") or driver or "?")
        if driver and meta.get("driver") and driver != meta["driver"]:
            raise InputError(f"{meta_path}: holds laps of {meta['driver']}, not of driver {driver}")
        files = {int(LAP_FILE.match(p.name).group(1)): p.name for p in folder.iterdir() if LAP_FILE.match(p.name)}
        rows, seen = [], set()
        for i, entry in enumerate(meta.get("laps", [])):
            if "lap" not in entry:
                raise InputError(f"{meta_path}: laps[{i}] has no 'lap' number")
            lap = int(entry["lap"])
            seen.add(lap)
            files.setdefault(lap, entry.get("file") or f"lap_{lap}.json")
            rows.append({
                "driver": drv, "lap": lap, "lap_time_s": entry.get("lap_time_s"),
                "compound": entry.get("compound"), "stint": entry.get("stint"),
                "track_status": _status(entry.get("status")), "position": entry.get("position"),
                "pit_in": entry.get("pit_in"), "pit_out": entry.get("pit_out"),
                "accurate": entry.get("accurate"), "deleted": entry.get("deleted"),
                "rainfall": entry.get("rainfall"),
            })
        rows += [{"driver": drv, "lap": lap} for lap in sorted(set(files) - seen)]
        if not rows:
            raise InputError(f"{folder}: no lap_<N>.json files and no laps in meta.json")
        for key in ("notes", "selection"):
            if meta.get(key):
                notes.append(f"meta.json {key}: {meta[key]}")

        def load_lap(drv_: str, lap: int):
            path = folder / files[lap]
            data = read_json(path)
            if not isinstance(data, dict) or "x" not in data or "y" not in data:
                raise InputError(f"{path}: expected an object with 'x' and 'y' arrays")
            return lap_positions(drv_, lap, data["x"], data["y"], str(path))

        return Session(
            track=track, source=self.name, location=str(folder), season=meta.get("season"),
            event=str(meta.get("event", "")), session=str(meta.get("session", session)),
            units_m=_units(meta, meta_path), timing=timing_frame(rows), load_lap=load_lap,
            notes=notes,
        )


def _units(meta: dict, path: Path) -> float | None:
    """Metres per position unit: meta ``units_m`` (null: unknown, estimated by registration), else 0.1."""
    value = meta.get("units_m", 0.1)
    if value is None:
        return None
    try:
        units = float(value)
    except (TypeError, ValueError):
        units = -1.0
    if not units > 0:
        raise InputError(f"{path}: units_m must be a positive number of metres per unit (got {value!r})")
    return units


def _status(value) -> str | None:
    """'1', '1 (inferred from rcm.json)', 12 → the leading status code string; None stays None."""
    if value is None:
        return None
    match = re.match(r"\s*(\d+)", str(value))
    return match.group(1) if match else None


def _root(location: str | None) -> Path:
    if not location:
        raise InputError(f"f1-race: no telemetry folder given and none found (looked in {LOOKUP_ORDER})")
    root = Path(location).expanduser()
    if not root.is_dir():
        raise InputError(f"{root}: telemetry folder does not exist")
    return root
