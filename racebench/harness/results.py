"""Results: one tidy row per run, plus the run's line arrays, written so that nothing is lost.

Layout of ``<out>/<run-name>/``::

    runs/<key>.json        one row per run (the source of truth; written atomically)
    claims/<key>.json      a run being executed (pid, host), removed when its row is written
    lines/<key>.parquet    the run's line on the grid: s_m, x_m, y_m, d_m, psi_rad, kappa_radpm,
                           vx_mps, ax_mps2 and any solver extras (controls, slip, ...)
    lines/<key>.csv        the same line in the common race-trajectory CSV layout of TUM's
                           traj_race_cl.csv (``racebench.export``: s_m; x_m; y_m; psi_rad;
                           kappa_radpm; vx_mps; ax_mps2, closed lap, ψ = 0 north)
    lines/<key>.seed.parquet  the seed line the solver started from (s_m, x_m, y_m, d_m, ...)
    lines/<key>.solution.npz  the solver's own state of an ok run, to restart from (``mintime``:
                           primal, multipliers, grid, vehicle hash, NLP settings;
                           :mod:`racebench.solution`, docs/seeds.md)
    history/<key>.parquet  per-iteration convergence (iteration, objective, inf_pr, inf_du)
    results.parquet        all rows as one table (rebuilt atomically once per batch)
    plan.json              what the command asked for: ``--resume`` finishes exactly that plan

Every file is written to a temporary name and moved into place with ``os.replace``, so a crash
or Ctrl-C leaves either the old file or the new one, never half of one. Files get the usual
permissions (0666 less the umask), so a lab's shared results folder stays readable.
One ``bench run`` at a time holds a folder (:meth:`ResultStore.lock`); the table is rebuilt
under a lock of its own, so concurrent writers never lose a row.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from racebench.errors import InputError, RacebenchError
from racebench.export import trajectory_text
from racebench.harness.records import RunRecord, Status, row_problem
from racebench.raceline import Raceline
from racebench.solution import StoredSolution

if TYPE_CHECKING:  # pandas and pyarrow are imported where a table is written or read
    import pandas as pd
    import pyarrow as pa


def _file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def atomic_write_bytes(path: Path, data: bytes, durable: bool = True) -> None:
    """Write ``data`` to a temporary file and rename it over ``path`` (readers see the old file or
    the new one, never half of one); ``durable`` also syncs it to disk before the rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            if durable:
                fh.flush()
                os.fsync(fh.fileno())
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_frame(path: Path, frame: pd.DataFrame | pa.Table) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        if isinstance(frame, pa.Table):
            pq.write_table(frame, tmp)
        elif path.suffix == ".csv":
            frame.to_csv(tmp, index=False, float_format="%.6f")
        else:
            frame.to_parquet(tmp, index=False)
        os.chmod(tmp, _file_mode())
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
        """The stored rows, each checked (:func:`~racebench.harness.records.row_problem`).

        A file that is no JSON is skipped (a foreign or damaged file: never fatal, never
        overwritten); a row with a wrong type in a known column is refused with one error naming
        the file and the field, since a report or a resume built on it would be wrong."""
        out = []
        for p in sorted((self.root / "runs").glob("*.json")):
            try:
                row = json.loads(p.read_text())
            except (OSError, json.JSONDecodeError, UnicodeDecodeError):
                continue
            problem = row_problem(row)
            if problem:
                raise InputError(f"{p}: {problem}; fix or delete the file")
            out.append(row)
        return out

    def row_path(self, row, field: str) -> Path:
        """The file a row names in ``field`` (``line_file``, ``seed_file``, ``history_file``), inside
        the run folder.

        Paths read from results are input: an absolute path, one with ``..`` or a link that leads
        out of the folder is refused, as is a file that is not there, with one error naming the
        field and the row."""
        value = row.get(field)
        where = f"{self.run_path(str(row.get('run_key')))}: field '{field}'"
        if not isinstance(value, str) or not value:
            raise InputError(f"{where} must name a file in the run folder (got {value!r})")
        root = self.root.resolve()
        path = (root / value).resolve()
        if Path(value).is_absolute() or not path.is_relative_to(root):
            raise InputError(f"{where} = {value!r} leaves the run folder {self.root} (only files inside it are read)")
        if not path.is_file():
            raise InputError(f"{where} = {value!r}: no such file in {self.root}")
        return path

    def record(self, key: str) -> RunRecord | None:
        """The stored record of one run, or None."""
        try:
            return RunRecord.from_row(json.loads(self.run_path(key).read_text()))
        except (OSError, json.JSONDecodeError, ValueError, TypeError):
            return None

    def records(self) -> list[RunRecord]:
        return [RunRecord.from_row(r) for r in self.rows()]

    def done_keys(self) -> set[str]:
        """Runs that need no re-run on ``--resume``: finished ok or skipped."""
        return {r["run_key"] for r in self.rows() if r.get("status") in (Status.OK, Status.SKIPPED)}

    def write_run(self, record: RunRecord, line: Raceline | None = None, history: list[dict] | None = None,
                  seed: Raceline | None = None, solution: StoredSolution | None = None) -> RunRecord:
        """Arrays first, the row last: a row on disk always has its files."""
        key = record.run_key
        if solution is not None:
            atomic_write_bytes(self.root / "lines" / f"{key}.solution.npz", solution.to_bytes())
            record.solution_file = f"lines/{key}.solution.npz"
        if line is not None:
            atomic_write_frame(self.root / "lines" / f"{key}.parquet", _line_frame(line))
            atomic_write_bytes(self.root / "lines" / f"{key}.csv", trajectory_text(line).encode(), durable=False)
            record.line_file = f"lines/{key}.parquet"
        if seed is not None:
            atomic_write_frame(self.root / "lines" / f"{key}.seed.parquet", _line_frame(seed))
            record.seed_file = f"lines/{key}.seed.parquet"
        if history:
            import pandas as pd

            atomic_write_frame(self.root / "history" / f"{key}.parquet", pd.DataFrame(history))
            record.history_file = f"history/{key}.parquet"
        atomic_write_bytes(self.run_path(key), json.dumps(record.to_row(), indent=1, default=_json_default).encode())
        return record

    def consolidate(self) -> pd.DataFrame:
        """Rebuild results.parquet from the per-run rows (under a lock: writers never lose a row)."""
        import pandas as pd

        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / ".table.lock", "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            frame = pd.DataFrame(self.rows())
            if not frame.empty:
                frame = frame.sort_values(["timestamp", "run_key"]).reset_index(drop=True)
                atomic_write_frame(self.table_path, frame)
        return frame

    @contextlib.contextmanager
    def lock(self):
        """Hold the folder for one ``bench run``; a second one is refused with one line.

        The lock is an ``flock`` on ``.run.lock`` (released by the kernel when the process dies),
        which holds the holder's pid for the refusal message. The file is removed on release,
        *before* the flock is let go: a process that opened it meanwhile then gets a lock on a
        file no longer in the folder, sees that (:func:`_lock_file`) and locks the path anew, so
        two writers never hold the folder at once."""
        self.root.mkdir(parents=True, exist_ok=True)
        path = self.root / ".run.lock"
        fh = _lock_file(path)
        if fh is None:
            raise RacebenchError(f"{self.root} is in use by another bench run ({_holder(path)}); "
                                 f"wait for it or use another --name")
        try:
            fh.seek(0)
            fh.truncate()
            fh.write(f"pid {os.getpid()}")
            fh.flush()
            yield self
        finally:
            path.unlink(missing_ok=True)
            fcntl.flock(fh, fcntl.LOCK_UN)
            fh.close()

    def claim_path(self, key: str) -> Path:
        return self.root / "claims" / f"{key}.json"

    def claim(self, key: str) -> None:
        """Mark a run as being executed (by this process on this host), until :meth:`release`."""
        import socket

        atomic_write_bytes(self.claim_path(key), json.dumps({"pid": os.getpid(), "host": socket.gethostname()}).encode(),
                           durable=False)

    def release(self, key: str) -> None:
        self.claim_path(key).unlink(missing_ok=True)

    def claimant(self, key: str) -> dict | None:
        """Who claimed a run that has not finished, or None."""
        try:
            return json.loads(self.claim_path(key).read_text())
        except (OSError, json.JSONDecodeError):
            return None

    @property
    def plan_path(self) -> Path:
        return self.root / "plan.json"

    def read_plan(self) -> dict | None:
        try:
            return json.loads(self.plan_path.read_text())
        except FileNotFoundError:
            return None
        except (OSError, json.JSONDecodeError) as exc:
            raise RacebenchError(f"{self.plan_path}: cannot be read ({exc})") from None

    def write_plan(self, request: dict) -> None:
        atomic_write_bytes(self.plan_path, json.dumps(request, indent=1, default=str).encode())

    def solution(self, row: dict) -> StoredSolution:
        """The stored solution a row names (``solution_file``, kept inside the folder)."""
        return StoredSolution.load(self.row_path(row, "solution_file"), source_key=str(row["run_key"]))

    def line(self, key: str) -> pd.DataFrame:
        import pandas as pd

        return pd.read_parquet(self.root / "lines" / f"{key}.parquet")


def _lock_file(path: Path):
    """An open file holding an exclusive ``flock`` on ``path``, or None where another process holds it.

    A lock taken on a file that its holder removed meanwhile (the inode at ``path`` is gone or
    another) protects nothing: then the path is opened and locked again."""
    while True:
        fh = open(path, "a+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.close()
            return None
        try:
            current = os.stat(path)
        except FileNotFoundError:
            current = None
        mine = os.fstat(fh.fileno())
        if current is not None and (current.st_ino, current.st_dev) == (mine.st_ino, mine.st_dev):
            return fh
        fh.close()


def _holder(path: Path) -> str:
    """Who holds a run lock, from its file (its holder may be removing it)."""
    try:
        return path.read_text().strip() or "another process"
    except OSError:
        return "another process"


def _line_frame(line: Raceline) -> pa.Table:
    """The line's per-point arrays as a table (pyarrow directly: pandas' conversion costs more
    than the write)."""
    import pyarrow as pa

    return pa.table({k: np.asarray(v) for k, v in line.arrays().items() if np.ndim(v) == 1})


def _json_default(obj):
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
