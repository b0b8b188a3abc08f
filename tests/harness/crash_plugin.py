"""A test plugin loaded in worker processes through RACEBENCH_PLUGINS: a solver whose process
dies on one track (the way a segfaulting solver library would take its worker down)."""

import os
from pathlib import Path

from racebench import SolverResult, hookimpl
from racebench.qss import solve_qss

MARKER_ENV = "RACEBENCH_TEST_CRASH_MARKER"
"""If set, the process dies only while this file does not exist yet (it is created first)."""


class CrashOnChicane:
    name = "crash"
    description = "test solver: its process dies on builtin:chicane"
    options = ()

    def skip_reason(self, track, vehicle, initializer):
        return None

    def solve(self, seed, vehicle, options):
        if seed.track.name == "builtin:chicane":
            marker = os.environ.get(MARKER_ENV)
            if not marker or not Path(marker).exists():
                if marker:
                    Path(marker).touch()
                os._exit(17)
        return SolverResult(raceline=solve_qss(seed, vehicle))


@hookimpl
def racebench_solvers():
    return [CrashOnChicane()]
