"""The public plugin types: what an initializer, a solver and a track provider look like."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from racebench.options import Option
from racebench.raceline import Raceline
from racebench.track import Track
from racebench.vehicle import Vehicle


@runtime_checkable
class Initializer(Protocol):
    """Makes a seed line for a track: ``cl``, ``mc``, ``gt``, a neural network..."""

    name: str
    description: str
    options: tuple[Option, ...]
    """The options it takes (``-o <name>.<key>=<value>``); ``()`` for none."""

    def skip_reason(self, track: Track, vehicle: Vehicle) -> str | None:
        """Why this initializer declines the combination, or None to run it."""

    def generate(self, track: Track, vehicle: Vehicle, options: dict[str, Any]) -> Raceline:
        """The seed line on ``track``'s grid. Its wall time is recorded as generation time.

        ``options`` holds a typed value for each of its declared options, defaults filled in.
        """


@dataclass
class SolverResult:
    """What a solver returns for one run. ``status`` is ``ok`` or ``failed``."""

    raceline: Raceline | None
    status: str = "ok"
    message: str = ""
    solver_status: str = ""
    """The solver's own return status (IPOPT's, Clarabel's), verbatim."""
    iterations: int | None = None
    timings_s: dict[str, float] = field(default_factory=dict)
    """Wall time split by phase, e.g. ``{"build": .., "ipopt": .., "function_evals": ..}``."""
    metrics: dict[str, float] = field(default_factory=dict)
    """Further scalars for the results row."""
    history: list[dict[str, float]] = field(default_factory=list)
    """Per-iteration convergence (e.g. ``iter, objective, inf_pr, inf_du``) for plots."""


@runtime_checkable
class Solver(Protocol):
    """Turns a seed line into an optimized line with a speed profile and a lap time."""

    name: str
    description: str
    options: tuple[Option, ...]
    """The options it takes (``-o <name>.<key>=<value>``); ``()`` for none."""

    def skip_reason(self, track: Track, vehicle: Vehicle, initializer: str) -> str | None:
        """Why this solver declines the combination, or None to run it."""

    def solve(self, seed: Raceline, vehicle: Vehicle, options: dict[str, Any]) -> SolverResult:
        """Solve from ``seed``; ``options`` as for :meth:`Initializer.generate`."""


@runtime_checkable
class TrackProvider(Protocol):
    """A family of tracks under one namespace (``tum:Monza``, ``builtin:roboracer-l``)."""

    namespace: str

    def names(self) -> list[str]:
        """Track names this provider offers for ``--track all``.

        Raise InputError when the provider's data is not installed, with one line that names the
        command that installs it: ``bench list``, ``--track all`` and ``--track ns:X`` show it."""

    def load(self, name: str, step_m: float) -> Track:
        """The named track on a grid of ``step_m``. Raise InputError for unknown names."""


class PathTrackProvider(Protocol):
    """A provider that also takes file paths (``--track path/to/file.csv``)."""

    namespace: str

    def accepts(self, spec: str) -> bool: ...

    def load(self, name: str, step_m: float) -> Track: ...
