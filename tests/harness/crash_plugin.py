"""A test plugin loaded in worker processes through RACEBENCH_PLUGINS: a solver whose process
dies on one track (the way a segfaulting solver library would take its worker down)."""

import os
from pathlib import Path

from racebench import SolverResult, hookimpl
from racebench.qss import solve_qss

MARKER_ENV = "RACEBENCH_TEST_CRASH_MARKER"
"""A file holding how many more times the process dies on the chicane (counted down)."""


class CrashOnChicane:
    name = "crash"
    description = "test solver: its process dies on builtin:chicane"
    options = ()

    def skip_reason(self, track, vehicle, initializer):
        return None

    def solve(self, seed, vehicle, options):
        counter = Path(os.environ[MARKER_ENV])
        deaths = int(counter.read_text() or 0)
        if seed.track.name == "builtin:chicane" and deaths > 0:
            counter.write_text(str(deaths - 1))
            os._exit(17)
        return SolverResult(raceline=solve_qss(seed, vehicle))


@hookimpl
def racebench_solvers():
    return [CrashOnChicane()]
