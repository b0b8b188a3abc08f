"""Export a line in the common race-trajectory CSV layout that existing controllers read.

The layout of TUM's ``traj_race_cl.csv`` (global_racetrajectory_optimization), read by many
race stacks: ``# s_m; x_m; y_m; psi_rad; kappa_radpm; vx_mps; ax_mps2``, semicolon separated,
one row per point, the first point repeated at the end with s = lap length (closed lap).
``s_m`` is the arc length along the line itself; ``psi_rad`` is the heading in TUM's
convention (0 = north, i.e. +y, counter-clockwise positive, in [−π, π)) unless
``psi_zero="east"``; ``kappa_radpm`` the curvature of the line; ``vx_mps``/``ax_mps2`` its speed
and longitudinal acceleration (NaN for a line without a speed profile).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench.errors import InputError
from racebench.raceline import Raceline

COLUMNS = ("s_m", "x_m", "y_m", "psi_rad", "kappa_radpm", "vx_mps", "ax_mps2")


def trajectory_array(line: Raceline, *, closed: bool = True, psi_zero: str = "north") -> np.ndarray:
    """(N(+1), 7) rows in :data:`COLUMNS` order."""
    if psi_zero not in ("north", "east"):
        raise InputError(f"psi_zero must be 'north' or 'east' (got {psi_zero!r})")
    n = line.track.n_points
    psi = line.heading_rad - (np.pi / 2 if psi_zero == "north" else 0.0)
    psi = np.mod(psi + np.pi, 2 * np.pi) - np.pi
    v = line.v_mps if line.v_mps is not None else np.full(n, np.nan)
    a = line.ax_mps2 if line.ax_mps2 is not None else np.full(n, np.nan)
    rows = np.column_stack([line.s_line_m, line.x_m, line.y_m, psi, line.kappa_radpm, v, a])
    if closed:
        last = rows[:1].copy()
        last[0, 0] = line.length_m
        rows = np.vstack([rows, last])
    return rows


def trajectory_text(raceline: Raceline, *, closed: bool = True, psi_zero: str = "north",
                    comment: str | None = None) -> str:
    """The file content of :func:`write_trajectory_csv` (a comment line, the header, the rows)."""
    rows = trajectory_array(raceline, closed=closed, psi_zero=psi_zero)
    lines = []
    info = comment if comment is not None else (
        f"track {raceline.track.name}" + (f", lap time {raceline.lap_time_s:.3f} s" if raceline.lap_time_s else ""))
    if info:
        lines.append(f"# {info}")
    lines.append("# " + "; ".join(COLUMNS))
    row_format = "; ".join(["%.7f"] * rows.shape[1])
    lines += [row_format % tuple(row) for row in rows.tolist()]
    return "\n".join(lines) + "\n"


def write_trajectory_csv(raceline: Raceline, path: Path | str, *, closed: bool = True,
                         psi_zero: str = "north", comment: str | None = None) -> Path:
    """Write ``raceline`` to ``path`` in the race-trajectory layout; returns the path."""
    path = Path(path)
    text = trajectory_text(raceline, closed=closed, psi_zero=psi_zero, comment=comment)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError as exc:
        raise InputError(f"{path}: cannot write trajectory ({exc.strerror})") from None
    return path


def read_trajectory_csv(path: Path | str) -> np.ndarray:
    """The rows of a race-trajectory CSV (``#`` lines skipped; ``;`` or ``,`` separated)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    text = path.read_text().replace(";", ",")
    rows = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    try:
        out = np.array([[float(v) for v in line.split(",")] for line in rows])
    except ValueError:
        raise InputError(f"{path}: not a numeric race-trajectory file") from None
    if out.ndim != 2 or out.shape[1] != len(COLUMNS):
        raise InputError(f"{path}: expected {len(COLUMNS)} columns ({', '.join(COLUMNS)})")
    return out
