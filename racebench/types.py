"""The public plugin types: what an initializer, a solver and a track provider look like."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from racebench.options import Option
from racebench.raceline import Raceline
from racebench.solution import StoredSolution
from racebench.track import Track
from racebench.vehicle import Vehicle


@dataclass
class InitialGuess:
    """A seed that is more than a line: the line and, optionally, a solver's stored solution
    (primal values with or without multipliers, :class:`racebench.solution.StoredSolution`).

    An initializer may return one instead of a plain :class:`Raceline`. A solver that can restart
    from the solution (``takes_initial_guess = True``, as ``mintime``) receives the whole guess;
    every other solver receives ``line``, the seed file is ``line`` either way, and ``line.info``
    goes into the row (``seed_*``; ``warm`` records its source run there as ``seed_source``).
    """

    line: Raceline
    solution: StoredSolution | None = None


def seed_line(seed: Raceline | InitialGuess) -> Raceline:
    """The line of a seed, whichever of the two an initializer returned."""
    return seed.line if isinstance(seed, InitialGuess) else seed


@runtime_checkable
class Initializer(Protocol):
    """Makes a seed line for a track: ``cl``, ``mc``, ``gt``, a neural network...

    ``generate`` returns a :class:`Raceline` or an :class:`InitialGuess` (a line with a solver's
    stored state). An initializer that reads earlier results sets ``uses_results_folder = True``:
    the runner then adds the run's results folder to its options under :data:`RESULTS_FOLDER`
    (a reserved key, never a declared option, never in the run key)."""

    name: str
    description: str
    options: tuple[Option, ...]
    """The options it takes (``-o <name>.<key>=<value>``); ``()`` for none."""

    def skip_reason(self, track: Track, vehicle: Vehicle) -> str | None:
        """Why this initializer declines the combination, or None to run it."""

    def generate(self, track: Track, vehicle: Vehicle, options: dict[str, Any]) -> Raceline | InitialGuess:
        """The seed line on ``track``'s grid. Its wall time is recorded as generation time.

        ``options`` holds a typed value for each of its declared options, defaults filled in.
        """


RESULTS_FOLDER = "_results_folder"
"""The options key under which an initializer with ``uses_results_folder`` gets the run's folder."""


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
    solution: StoredSolution | None = None
    """The solver's own state to restart from (``mintime``: primal, multipliers, grid); stored as
    ``lines/<key>.solution.npz`` beside an ok run's line."""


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
        """Solve from ``seed``; ``options`` as for :meth:`Initializer.generate`.

        A solver with ``takes_initial_guess = True`` may get an :class:`InitialGuess` instead of
        a line (when the initializer returned one that carries a solution)."""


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
