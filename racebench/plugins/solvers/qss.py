"""``qss``: the quasi-steady-state speed profile on the seed line (:mod:`racebench.qss`)."""

from __future__ import annotations

import time

from racebench import hookimpl
from racebench.qss import solve_qss
from racebench.raceline import Raceline
from racebench.types import SolverResult
from racebench.vehicle import Vehicle


class QssSolver:
    name = "qss"
    description = "quasi-steady-state forward-backward speed profile on the seed line (line kept fixed)"
    options = ()

    def skip_reason(self, track, vehicle, initializer):
        return None

    def solve(self, seed: Raceline, vehicle: Vehicle, options: dict) -> SolverResult:
        t0 = time.perf_counter()
        line = solve_qss(seed, vehicle)
        dt = time.perf_counter() - t0
        return SolverResult(
            raceline=line, solver_status="converged", timings_s={"solve": dt},
            metrics={"v_max_mps": float(line.v_mps.max()), "v_min_mps": float(line.v_mps.min())},
        )


@hookimpl
def racebench_solvers():
    return [QssSolver()]
