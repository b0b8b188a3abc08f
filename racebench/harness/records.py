"""The record of one run: a typed, serializable row (what ``results.parquet`` holds per run)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Any

import numpy as np


class Status(str, Enum):
    """How a run ended. A skipped run was declined by a plugin (with a reason); never a failure."""

    OK = "ok"
    FAILED = "failed"
    SKIPPED = "skipped"

    def __str__(self) -> str:
        return self.value


PREFIXES = {"timings_s": ("time_", "_s"), "metrics": ("metric_", ""), "seed_info": ("seed_", "")}
"""Dict fields flattened into row columns: ``timings_s["ipopt"]`` → ``time_ipopt_s``, ..."""


@dataclass
class RunRecord:
    """Everything recorded about one run; :meth:`to_row` gives the flat results row."""

    run_key: str
    run_name: str
    track: str
    vehicle: str
    initializer: str
    solver: str
    repetition: int = 0
    step_m: float = 0.0
    """The track grid the run actually used [m] (a provider may refine the requested step)."""
    step_requested_m: float = 0.0
    options: str = "{}"
    """The options given for this run's plugins, as JSON ``{"plugin.key": "value"}``."""
    solver_options: str = "{}"
    """The solver's share of ``options`` (runs that differ only in the seed pair on this)."""
    status: Status = Status.FAILED
    message: str = ""
    solver_status: str = ""
    iterations: int | None = None
    init_time_s: float | None = None
    solve_time_s: float | None = None
    total_time_s: float | None = None
    lap_time_s: float | None = None
    timings_s: dict[str, float] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    seed_info: dict[str, Any] = field(default_factory=dict)
    """What the initializer reports about its line (checkpoint, variant, ...)."""
    line_file: str | None = None
    seed_file: str | None = None
    history_file: str | None = None
    solution_file: str | None = None
    """The solver's stored state (``lines/<key>.solution.npz``) of an ok run, when it gives one."""
    traceback: str | None = None
    code_version: str = ""
    machine: dict[str, str] = field(default_factory=dict)
    """Host, CPU, library versions, worker count... (one column each)."""
    timestamp: str = ""
    resumed: bool = field(default=False, compare=False)
    """Set on records read back by ``--resume`` instead of run again (never stored)."""

    @property
    def shown_status(self) -> str:
        return "resumed" if self.resumed else str(self.status)

    def to_row(self) -> dict[str, Any]:
        """The flat results row: scalars, then ``time_*_s``, ``metric_*``, ``seed_*``, machine keys."""
        row: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in PREFIXES:
                pre, post = PREFIXES[f.name]
                row.update({f"{pre}{k}{post}": _plain(v) for k, v in value.items()})
            elif f.name == "machine":
                row.update(value)
            elif f.name == "status":
                row["status"] = str(value)
            elif f.name != "resumed" and not (value is None and f.name in ("traceback", "line_file", "seed_file", "history_file", "solution_file")):
                row[f.name] = _plain(value)
        return row

    def to_json(self) -> str:
        return json.dumps(self.to_row(), indent=1)

    @classmethod
    def from_row(cls, row: dict[str, Any]) -> "RunRecord":
        """Read back a row written by :meth:`to_row` (unknown columns go to ``machine``)."""
        names = {f.name for f in fields(cls)} - set(PREFIXES) - {"machine", "resumed"}
        kwargs: dict[str, Any] = {k: {} for k in PREFIXES}
        machine = {}
        for key, value in row.items():
            if key in names:
                kwargs[key] = value
                continue
            for fname, (pre, post) in PREFIXES.items():
                if key.startswith(pre) and key.endswith(post) and len(key) > len(pre) + len(post):
                    kwargs[fname][key[len(pre):len(key) - len(post)]] = value
                    break
            else:
                machine[key] = value
        kwargs["status"] = Status(kwargs.get("status", "failed"))
        return cls(machine=machine, **kwargs)


ROW_TYPES = {f.name: frozenset(t.strip() for t in str(f.type).split("|")) for f in fields(RunRecord)
             if f.name not in (*PREFIXES, "machine", "resumed")}
"""The type names a stored row's own columns may hold (``{"float", "None"}`` for ``lap_time_s``), from
the annotations of :class:`RunRecord`; ``status`` must be one of :class:`Status`."""
_PYTHON_TYPES = {"str": (str,), "int": (int,), "float": (int, float), "bool": (bool,), "None": (type(None),),
                 "Status": (str,)}
_WORDS = {"str": "a text", "int": "an integer", "float": "a number", "bool": "true or false", "Status": "a text"}


def row_problem(row) -> str | None:
    """What is wrong with a row read back from a results folder, or None.

    A row is input like any other: a known column must hold its declared type (a number for
    ``lap_time_s``, an integer for ``iterations``, a text for ``line_file``; ``True`` is no number)
    and ``status`` one of ok|failed|skipped. Unknown columns (machine facts, ``time_*_s``, ...) are
    left as they are."""
    if not isinstance(row, dict):
        return f"a row must be a JSON object (got {type(row).__name__})"
    if not isinstance(row.get("run_key"), str) or not row["run_key"]:
        return "field 'run_key' must be a non-empty text"
    for name, allowed in ROW_TYPES.items():
        if name not in row:
            continue
        value = row[name]
        types = tuple(t for a in allowed for t in _PYTHON_TYPES.get(a, (object,)))
        if not isinstance(value, types) or (isinstance(value, bool) and "bool" not in allowed):
            kind = next(_WORDS[a] for a in sorted(allowed) if a != "None")
            want = kind + (" or null" if "None" in allowed else "")
            return f"field '{name}' must be {want} (got {json.dumps(value, default=str)[:60]})"
    if "status" in row and row["status"] not in {s.value for s in Status}:
        return f"field 'status' must be one of {', '.join(s.value for s in Status)} (got {row['status']!r})"
    return None


def _plain(value):
    """numpy scalars and enums as plain JSON values."""
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else value
    return value

