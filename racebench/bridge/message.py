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

A received message is input from the network: :meth:`LineMessage.from_json` checks every field's
type (metadata strings of at most ``MAX_META_CHARS`` characters, ``lap_time_s`` a finite number
> 0 or null, columns lists of numbers), and every message, however made, has finite columns of
one length in ``3..MAX_POINTS`` and speeds ``vx_mps`` > 0. A payload above ``MAX_PAYLOAD_BYTES``
is refused before it is parsed (the limits: :mod:`racebench.limits`, ``MAX_LINE_*``). Each
violation is one :class:`~racebench.errors.InputError` naming the field.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone

import numpy as np

from racebench.errors import InputError
from racebench.limits import MAX_LINE_META_CHARS as MAX_META_CHARS
from racebench.limits import MAX_LINE_PAYLOAD_BYTES as MAX_PAYLOAD_BYTES
from racebench.limits import MAX_LINE_POINTS as MAX_POINTS
from racebench.raceline import Raceline

SCHEMA = "racebench.raceline/1"
COLUMNS = ("s_m", "x_m", "y_m", "psi_rad", "kappa_radpm", "vx_mps", "ax_mps2", "d_m", "d_left_m", "d_right_m")
_META_STRINGS = ("track", "vehicle", "initializer", "solver", "run_key", "created_utc", "frame_id")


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
        if not 3 <= n <= MAX_POINTS or any(v.shape != (n,) for v in cols.values()):
            raise InputError(f"line message: columns must be 1-D arrays of one length in 3..{MAX_POINTS} "
                             f"(s_m has {n})")
        for name, v in cols.items():
            bad = np.flatnonzero(~np.isfinite(v))
            if len(bad):
                raise InputError(f"line message: column {name}: {len(bad)} value(s) not finite (NaN/Infinity), "
                                 f"first at index {bad[0]}")
        slow = np.flatnonzero(cols["vx_mps"] <= 0)
        if len(slow):
            raise InputError(f"line message: column vx_mps: speeds must be > 0 (got {cols['vx_mps'][slow[0]]:g} "
                             f"at index {slow[0]}, {len(slow)} such point(s))")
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
        """The message of a JSON payload, every field checked (see the module docstring)."""
        if len(data) > MAX_PAYLOAD_BYTES:
            raise InputError(f"line message: {len(data)} bytes, above the limit of {MAX_PAYLOAD_BYTES}")
        try:
            body = json.loads(data)
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
            raise InputError(f"line message: not valid JSON ({str(exc)[:200]})") from None
        if not isinstance(body, dict) or body.get("schema") != SCHEMA:
            raise InputError(f"line message: schema must be '{SCHEMA}'")
        columns = body.get("columns")
        if not isinstance(columns, dict):
            raise InputError("line message: columns must be an object of column name → list of numbers")
        msg = cls(_meta_from_json(body.get("meta", {})), {c: _column_from_json(c, columns.get(c)) for c in COLUMNS})
        n = body["meta"].get("n_points") if isinstance(body.get("meta"), dict) else None
        if n is not None and n != msg.n_points:
            raise InputError(f"line message: meta.n_points is {n!r} but the columns have {msg.n_points} points")
        return msg

    def content_hash(self) -> str:
        """SHA-256 of the JSON encoding: equal on both ends of a link."""
        return hashlib.sha256(self.to_json()).hexdigest()


def _meta_from_json(meta) -> LineMeta:
    """``meta`` checked field by field: strings are strings, lap_time_s a finite number > 0 or null."""
    if not isinstance(meta, dict):
        raise InputError("line message: meta must be an object")
    out = {}
    for name in _META_STRINGS:
        value = meta.get(name, LineMeta.__dataclass_fields__[name].default)
        if not isinstance(value, str) or len(value) > MAX_META_CHARS:
            raise InputError(f"line message: meta.{name} must be a string of at most {MAX_META_CHARS} characters "
                             f"(got {type(value).__name__}{'' if not isinstance(value, str) else f' of {len(value)}'})")
        out[name] = value
    lap = meta.get("lap_time_s")
    if lap is not None and (isinstance(lap, bool) or not isinstance(lap, (int, float)) or not np.isfinite(lap)
                            or lap <= 0):
        raise InputError(f"line message: meta.lap_time_s must be a finite number > 0 or null (got {str(lap)[:40]!r})")
    return LineMeta(**out, lap_time_s=None if lap is None else float(lap))


def _column_from_json(name: str, values) -> np.ndarray:
    """One column: a JSON list of numbers (integers or floats) → a float array."""
    if values is None:
        raise InputError(f"line message: missing column {name}")
    if not isinstance(values, list) or len(values) > MAX_POINTS:
        raise InputError(f"line message: column {name} must be a list of at most {MAX_POINTS} numbers")
    try:
        arr = np.asarray(values) if values else np.zeros(0)
    except (ValueError, TypeError, OverflowError):  # ragged nesting
        raise InputError(f"line message: column {name} must be a flat list of numbers (got a ragged list)") from None
    if arr.ndim != 1 or arr.dtype.kind not in "iuf":
        raise InputError(f"line message: column {name} must be a flat list of numbers (got {arr.dtype.name} "
                         f"of shape {arr.shape})")
    return arr.astype(float)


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
