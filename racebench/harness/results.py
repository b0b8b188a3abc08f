"""Results: one tidy row per run, plus the run's line arrays, written so that nothing is lost.

Layout of ``<out>/<run-name>/``::

    runs/<key>.json        one row per run (the source of truth; written atomically)
    lines/<key>.parquet    the run's line on the grid: s_m, x_m, y_m, d_m, psi_rad, kappa_radpm,
                           vx_mps, ax_mps2 and any solver extras (controls, slip, ...)
    lines/<key>.csv        the same line in the common race-trajectory CSV layout of TUM's
                           traj_race_cl.csv (``racebench.export``: s_m; x_m; y_m; psi_rad;
                           kappa_radpm; vx_mps; ax_mps2, closed lap, ψ = 0 north)
    history/<key>.parquet  per-iteration convergence (iteration, objective, inf_pr, inf_du)
    results.parquet        all rows as one table (rebuilt atomically after every run)

Every file is written to a temporary name and moved into place with ``os.replace``, so a crash
or Ctrl-C leaves either the old file or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from racebench.export import trajectory_text
from racebench.raceline import Raceline

def atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_frame(path: Path, frame: pd.DataFrame) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        if path.suffix == ".csv":
            frame.to_csv(tmp, index=False, float_format="%.6f")
        else:
            frame.to_parquet(tmp, index=False)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class ResultStore:
    """The folder of one named benchmark run."""

    def __init__(self, root: Path | str):
        self.root = Path(root)

    @property
    def table_path(self) -> Path:
        return self.root / "results.parquet"

    def run_path(self, key: str) -> Path:
        return self.root / "runs" / f"{key}.json"

    def rows(self) -> list[dict]:
        out = []
        for p in sorted((self.root / "runs").glob("*.json")):
            try:
                out.append(json.loads(p.read_text()))
            except (OSError, json.JSONDecodeError):
                continue  # a foreign or damaged file: never fatal, never overwritten
        return out

    def done_keys(self) -> set[str]:
        """Runs that need no re-run on ``--resume``: finished ok or skipped."""
        return {r["run_key"] for r in self.rows() if r.get("status") in ("ok", "skipped")}

    def write_run(self, row: dict, line: Raceline | None = None, history: list[dict] | None = None) -> None:
        """Arrays first, the row last: a row on disk always has its files."""
        key = row["run_key"]
        if line is not None:
            arrays = {k: np.asarray(v) for k, v in line.arrays().items() if np.ndim(v) == 1}
            atomic_write_frame(self.root / "lines" / f"{key}.parquet", pd.DataFrame(arrays))
            atomic_write_bytes(self.root / "lines" / f"{key}.csv", trajectory_text(line).encode())
            row["line_file"] = f"lines/{key}.parquet"
        if history:
            atomic_write_frame(self.root / "history" / f"{key}.parquet", pd.DataFrame(history))
            row["history_file"] = f"history/{key}.parquet"
        atomic_write_bytes(self.run_path(key), json.dumps(row, indent=1, default=_json_default).encode())

    def consolidate(self) -> pd.DataFrame:
        """Rebuild results.parquet from the per-run rows."""
        frame = pd.DataFrame(self.rows())
        if not frame.empty:
            frame = frame.sort_values("timestamp").reset_index(drop=True)
            atomic_write_frame(self.table_path, frame)
        return frame

    def line(self, key: str) -> pd.DataFrame:
        return pd.read_parquet(self.root / "lines" / f"{key}.parquet")


def _json_default(obj):
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
