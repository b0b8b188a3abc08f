"""The line message: waypoints on a closed line plus metadata, and its JSON encoding.

JSON layout (schema ``racebench.raceline/1``), column-oriented so that a client reads each
column into one array::

    {
      "schema": "racebench.raceline/1",
      "meta": {"track": "builtin:roboracer-l", "vehicle": "roboracer", "initializer": "cl",
               "solver": "mintime", "lap_time_s": 5.57, "run_key": "9db1...", "created_utc":
               "2026-12-16T13:20:00.000+00:00", "frame_id": "map", "n_points": 412,
               "length_m": 41.3},
      "columns": {"s_m": [...], "x_m": [...], "y_m": [...], "psi_rad": [...],
                  "kappa_radpm": [...], "vx_mps": [...], "ax_mps2": [...], "d_m": [...],
                  "d_left_m": [...], "d_right_m": [...]}
    }

Conventions: one row per point of the closed lap, the first point *not* repeated; ``s_m`` is the
arc length along the line itself from its first point; ``psi_rad`` the heading of the line in
REP 103 (0 = +x, counter-clockwise positive, in [−π, π)); ``kappa_radpm`` its curvature (left
turn positive); ``d_m`` the lateral offset of the line from the track's reference line (left
positive); ``d_left_m`` / ``d_right_m`` the room from the line to the left / right border
(measured along the reference line's normal).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone

import numpy as np

from racebench.errors import InputError
from racebench.raceline import Raceline

SCHEMA = "racebench.raceline/1"
COLUMNS = ("s_m", "x_m", "y_m", "psi_rad", "kappa_radpm", "vx_mps", "ax_mps2", "d_m", "d_left_m", "d_right_m")


@dataclass(frozen=True)
class LineMeta:
    """Where a line comes from. Empty strings / None where unknown."""

    track: str = ""
    vehicle: str = ""
    initializer: str = ""
    solver: str = ""
    lap_time_s: float | None = None
    run_key: str = ""
    created_utc: str = ""
    frame_id: str = "map"


@dataclass(frozen=True, eq=False)
class LineMessage:
    """A closed line as arrays of equal length N (see the module docstring for conventions)."""

    meta: LineMeta
    columns: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        missing = [c for c in COLUMNS if c not in self.columns]
        if missing:
            raise InputError(f"line message: missing column(s) {', '.join(missing)}")
        cols = {c: np.asarray(self.columns[c], float) for c in COLUMNS}
        n = len(cols["s_m"])
        if n < 3 or any(v.shape != (n,) for v in cols.values()):
            raise InputError(f"line message: columns must be 1-D arrays of one length ≥ 3 (s_m has {n})")
        object.__setattr__(self, "columns", cols)

    def __getattr__(self, name):
        cols = self.__dict__.get("columns", {})
        if name in cols:
            return cols[name]
        raise AttributeError(name)

    @property
    def n_points(self) -> int:
        return len(self.columns["s_m"])

    @property
    def length_m(self) -> float:
        """Length of the closed line, closing segment included."""
        x, y = self.columns["x_m"], self.columns["y_m"]
        return float(np.sum(np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)))

    # ------------------------------------------------------------------ JSON
    def to_json(self) -> bytes:
        meta = {**asdict(self.meta), "n_points": self.n_points, "length_m": round(self.length_m, 6)}
        body = {"schema": SCHEMA, "meta": meta,
                "columns": {c: np.round(v, 9).tolist() for c, v in self.columns.items()}}
        return json.dumps(body, separators=(",", ":")).encode()

    @classmethod
    def from_json(cls, data: bytes | str) -> "LineMessage":
        try:
            body = json.loads(data)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"line message: not valid JSON ({exc})") from None
        if not isinstance(body, dict) or body.get("schema") != SCHEMA:
            raise InputError(f"line message: schema must be '{SCHEMA}'")
        meta = {k: v for k, v in body.get("meta", {}).items() if k in LineMeta.__dataclass_fields__}
        return cls(LineMeta(**meta), {c: np.asarray(v, float) for c, v in body.get("columns", {}).items()})

    def content_hash(self) -> str:
        """SHA-256 of the JSON encoding: equal on both ends of a link."""
        return hashlib.sha256(self.to_json()).hexdigest()


def now_utc() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def wrap_angle_rad(a: np.ndarray) -> np.ndarray:
    return np.mod(np.asarray(a, float) + np.pi, 2 * np.pi) - np.pi


def message_from_raceline(line: Raceline, meta: LineMeta) -> LineMessage:
    """The message of a line that has a speed profile (``line.v_mps``)."""
    if line.v_mps is None:
        raise InputError(f"line on {line.track.name}: has no speed profile (run a solver first)")
    track = line.track
    ax = line.ax_mps2 if line.ax_mps2 is not None else np.zeros(track.n_points)
    if not meta.created_utc:
        meta = LineMeta(**{**asdict(meta), "created_utc": now_utc()})
    if meta.lap_time_s is None and line.lap_time_s is not None:
        meta = LineMeta(**{**asdict(meta), "lap_time_s": float(line.lap_time_s)})
    cols = {
        "s_m": line.s_line_m, "x_m": line.x_m, "y_m": line.y_m, "psi_rad": wrap_angle_rad(line.heading_rad),
        "kappa_radpm": line.kappa_radpm, "vx_mps": line.v_mps, "ax_mps2": ax, "d_m": line.d_m,
        "d_left_m": track.w_left_m - line.d_m, "d_right_m": track.w_right_m + line.d_m,
    }
    return LineMessage(meta, cols)
