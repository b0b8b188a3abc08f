"""``mincurv``: the minimum-curvature line (Heilmeier et al. 2020) with its QSS speed profile.

The fixed-trajectory result: the line from :func:`racebench.mincurv.min_curvature` (sparse QP,
Clarabel, IQP re-linearization), then the :mod:`racebench.qss` speed profile and lap time on
it. The seed only supplies the track: the IQP always starts at the reference line, so the
result does not depend on the seed. Options: :data:`racebench.mincurv.OPTIONS`.
"""

from __future__ import annotations

import time

from racebench import hookimpl
from racebench.mincurv import OPTIONS, MinCurvOptions
from racebench.qss import solve_qss
from racebench.raceline import Raceline
from racebench.types import SolverResult
from racebench.vehicle import Vehicle


class MinCurvSolver:
    name = "mincurv"
    description = "minimum-curvature line (sparse QP, Clarabel, IQP) + QSS speed profile"
    options = OPTIONS

    def skip_reason(self, track, vehicle, initializer):
        return None

    def solve(self, seed: Raceline, vehicle: Vehicle, options: dict) -> SolverResult:
        from racebench.mincurv.qp import QpFailure

        opts = MinCurvOptions(**options)
        try:
            res = opts.solve(seed.track, vehicle.optimization_width_m)
        except QpFailure as exc:
            return SolverResult(raceline=None, status="failed", message=str(exc), solver_status=exc.status)
        t0 = time.perf_counter()
        line = solve_qss(Raceline(seed.track, res.d_m), vehicle)
        t_qss = time.perf_counter() - t0
        message = "" if res.converged else (
            f"IQP stopped at the cap of {res.iterations} iterations with a curvature change of "
            f"{res.history[-1]['dkappa_max_radpm']:.2e} rad/m (tol {opts.tol_radpm:.0e})"
            if res.stop_reason == "iteration cap" else
            f"IQP stopped after {res.iterations} iterations: {res.stop_reason} (curvature change "
            f"{res.history[-1]['dkappa_max_radpm']:.2e} rad/m, tol {opts.tol_radpm:.0e})")
        return SolverResult(
            raceline=line, solver_status=res.solver_status, message=message,
            iterations=res.iterations,
            timings_s={"qp": res.timings_s["qp"], "linearize": res.timings_s["linearize"],
                       "mincurv": res.timings_s["total"], "qss": t_qss},
            metrics=opts.metrics(res), history=res.history,
        )


@hookimpl
def racebench_solvers():
    return [MinCurvSolver()]
