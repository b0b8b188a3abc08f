"""Every hook a racebench plugin can implement.

A plugin is a module (or object) with functions named like the hooks below, each decorated
with ``racebench.hookimpl``. Built-in plugins are such modules too, listed in
:data:`racebench.harness.plugins.BUILTIN_PLUGINS`; third-party packages register theirs in the
``racebench`` entry-point group of their ``pyproject.toml``::

    [project.entry-points.racebench]
    shortest = "racebench_shortest.plugin"

Every hook returns a list; the harness concatenates the lists of all plugins and refuses two
objects of one kind with the same name, naming both plugins.
"""

from __future__ import annotations

import pluggy

hookspec = pluggy.HookspecMarker("racebench")


@hookspec
def racebench_initializers() -> list:
    """Return :class:`racebench.types.Initializer` objects (seed lines: ``cl``, ``gt``, ...).

    ``generate`` returns a :class:`racebench.raceline.Raceline` or a
    :class:`racebench.types.InitialGuess`: a line with a solver's stored state (primal values with
    or without multipliers), which a solver with ``takes_initial_guess`` restarts from (``mintime``:
    IPOPT's warm start) and every other solver sees as its line. An initializer that reads earlier
    results sets ``uses_results_folder = True`` and gets the run's folder in its options under
    :data:`racebench.types.RESULTS_FOLDER`; its optional ``source_problem(track, options, planned)``
    is asked before any run (the ``warm`` initializer, docs/architecture.md).
    """


@hookspec
def racebench_solvers() -> list:
    """Return :class:`racebench.types.Solver` objects (``qss``, ``mincurv``, ``mintime``, ...)."""


@hookspec
def racebench_track_providers() -> list:
    """Return :class:`racebench.types.TrackProvider` objects, one per namespace.

    A provider that also has ``accepts(spec) -> bool`` is asked about track specs that name no
    namespace, such as file paths.
    """


@hookspec
def racebench_vehicles() -> list:
    """Return vehicles as :class:`racebench.vehicle.Vehicle` objects or paths to TOML files."""


@hookspec
def racebench_telemetry_sources() -> list:
    """Return telemetry sources for the expert-raceline dataset (see racebench.dataset)."""


@hookspec
def racebench_commands() -> list:
    """Return :class:`click.Command` objects (or groups) to add to the ``bench`` command line.

    Built-in commands that live beside their library (``bench dataset``, ``bench train``,
    ``bench stream``) come in through this hook too; two commands with one name are an error.
    """


@hookspec
def racebench_before_runs(tracks: list, initializers: list, registry, console) -> bool:
    """Called by ``bench run`` once its plan is checked, with the plan's canonical track names and
    initializer names: a plugin can prepare what its runs need (the ``gt`` plugin builds missing
    expert lines here, with a progress bar on the rich ``console``). Return True when tracks
    carry new data, so that the harness loads them again."""


@hookspec
def racebench_run_finished(record, store_root) -> None:
    """Called in the driver process after each run's files are written (ok, failed, skipped).

    ``record`` is the :class:`racebench.harness.records.RunRecord`; ``store_root`` the run
    folder (its line is ``store_root / record.line_file`` when the run produced one). A bridge
    can publish the new line from here. An exception raised here is reported, never fatal.
    """
