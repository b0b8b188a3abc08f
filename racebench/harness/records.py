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
            elif f.name != "resumed" and not (value is None and f.name in ("traceback", "line_file", "seed_file", "history_file")):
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


def _plain(value):
    """numpy scalars and enums as plain JSON values."""
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else value
    return value

