"""``csv``: plain CSV files of x, y per lap: ``<location>/<Track>/<lap>.csv`` (any name; the
first number in it is the lap number).

A header row is optional. Columns ``x_m, y_m`` are metres; ``x, y`` (or no header: the first two
columns) are in the units of ``meta.json`` ``units_m`` if the folder has one (same schema as the
``f1-race`` source, which also supplies lap timing), else metres.
"""

from __future__ import annotations

import re
from pathlib import Path

from racebench.dataset.model import Session, lap_positions, timing_frame
from racebench.dataset.sources import read_json
from racebench.errors import InputError

_NUMBER = re.compile(r"(\d+)")


class CsvLaps:
    name = "csv"
    description = "plain CSV of x,y per lap: <location>/<Track>/<lap>.csv (optional meta.json)"

    def default_location(self) -> str | None:
        return None

    def tracks(self, location: str) -> list[str]:
        root = _dir(location)
        return sorted(p.name for p in root.iterdir() if p.is_dir() and any(p.glob("*.csv")))

    def session(self, track: str, location: str, *, session: str = "Race", driver: str | None = None) -> Session:
        folder = _dir(location) / track
        files = sorted(folder.glob("*.csv")) if folder.is_dir() else []
        if not files:
            raise InputError(f"{folder}: no lap CSV files for track '{track}'")
        meta = read_json(folder / "meta.json") if (folder / "meta.json").is_file() else {}
        drv = str(meta.get("driver") or driver or "?")
        laps: dict[int, Path] = {}
        for i, path in enumerate(files, start=1):
            m = _NUMBER.search(path.stem)
            lap = int(m.group(1)) if m else i
            if lap in laps:
                raise InputError(f"{path}: lap number {lap} is also used by {laps[lap].name}")
            laps[lap] = path
        info = {int(e["lap"]): e for e in meta.get("laps", []) if "lap" in e}
        rows = []
        for lap in sorted(laps):
            e = info.get(lap, {})
            rows.append({"driver": drv, "lap": lap, "lap_time_s": e.get("lap_time_s"),
                         "compound": e.get("compound"), "stint": e.get("stint"),
                         "track_status": e.get("status"), "position": e.get("position"),
                         "pit_in": e.get("pit_in"), "pit_out": e.get("pit_out")})
        units = meta.get("units_m")

        def load_lap(drv_: str, lap: int):
            x, y, _ = read_xy_csv(laps[lap])
            return lap_positions(drv_, lap, x, y, str(laps[lap]))

        # Units: metres when the header says so, else meta.json's units_m, else metres.
        metres = _header_metres(laps[min(laps)])
        units_m = 1.0 if metres or units is None else float(units)
        notes = [] if meta else [f"{folder}: no meta.json, so no lap timing could be checked"]
        return Session(track=track, source=self.name, location=str(folder), season=meta.get("season"),
                       event=str(meta.get("event", "")), session=str(meta.get("session", session)),
                       units_m=units_m, timing=timing_frame(rows), load_lap=load_lap, notes=notes)


def read_xy_csv(path: Path) -> tuple[list[float], list[float], bool]:
    """x and y columns of a lap CSV, and whether the header marks them as metres (``x_m``)."""
    try:
        lines = [ln.strip() for ln in path.read_text().splitlines()]
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot be read ({exc})") from None
    lines = [(i, ln) for i, ln in enumerate(lines, start=1) if ln and not ln.startswith("#")]
    if not lines:
        raise InputError(f"{path}: no data rows")
    header = [c.strip().lower() for c in lines[0][1].split(",")]
    ix, iy, metres = 0, 1, False
    if not _is_number(header[0]):
        lines = lines[1:]
        for names, is_m in ((("x_m", "y_m"), True), (("x", "y"), False)):
            if names[0] in header and names[1] in header:
                ix, iy, metres = header.index(names[0]), header.index(names[1]), is_m
                break
        else:
            raise InputError(f"{path}: header has no x/y (or x_m/y_m) columns: {','.join(header)}")
    xs, ys = [], []
    for lineno, line in lines:
        parts = [p.strip() for p in line.split(",")]
        if len(parts) <= max(ix, iy):
            raise InputError(f"{path}: line {lineno}: expected at least {max(ix, iy) + 1} values")
        try:
            xs.append(float(parts[ix]))
            ys.append(float(parts[iy]))
        except ValueError:
            raise InputError(f"{path}: line {lineno}: not a number: {line!r}") from None
    return xs, ys, metres


def _header_metres(path: Path) -> bool:
    """Whether the first row of a lap CSV is a header naming x_m/y_m columns."""
    try:
        with path.open() as fh:
            for line in fh:
                if line.strip() and not line.startswith("#"):
                    return "x_m" in [c.strip().lower() for c in line.split(",")]
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot be read ({exc})") from None
    return False


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _dir(location: str) -> Path:
    root = Path(location).expanduser()
    if not root.is_dir():
        raise InputError(f"{root}: telemetry folder does not exist")
    return root
