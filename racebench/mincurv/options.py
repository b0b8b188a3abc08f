"""The options of the minimum-curvature line (``-o mincurv.<key>=<value>``) and their typed form.

Light on purpose (no scipy, no QP solver): the ``mincurv`` and ``mc`` plugins register these options.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from racebench.limits import MAX_HALF_WIDTH_M
from racebench.options import Option
from racebench.mincurv.defaults import (
    BACKENDS, DEFAULT_ACTIVE_GUESS, DEFAULT_BACKEND, DEFAULT_EARLY_STEP_M, DEFAULT_EARLY_TOL, DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_SPACING_RATIO,
    DEFAULT_QP_MAX_ITER, DEFAULT_REUSE_SOLVER, DEFAULT_SCREEN_M, DEFAULT_TOL_RADPM, DEFAULT_WEIGHTED,
)

if TYPE_CHECKING:  # the solver (scipy, PIQP, Clarabel) is imported by solve(), not with the options
    from racebench.mincurv.solve import MinCurvResult
    from racebench.track import Track

OPTIONS: tuple[Option, ...] = (
    Option("width_m", float, None, "vehicle width the line keeps from the borders [m] (default: the vehicle's optimization_width_m)", low=0, high=2 * MAX_HALF_WIDTH_M),
    Option("margin_m", float, 0.0, "extra distance from each border [m]", low=0, high=MAX_HALF_WIDTH_M),
    Option("weighted", bool, DEFAULT_WEIGHTED, "true: minimize ∫κ²ds (a property of the line); false: Σκ² over the grid points"),
    Option("iterations", int, DEFAULT_MAX_ITERATIONS, "IQP iteration cap", low=1),
    Option("tol_radpm", float, DEFAULT_TOL_RADPM, "stop when the largest curvature change between IQP iterations is below [rad/m]", low=0, low_open=True),
    Option("backend", str, DEFAULT_BACKEND, "piqp: PIQP for each QP, Clarabel for one it does not solve; clarabel: Clarabel's API directly; cvxpy: the same QP through cvxpy (Clarabel)", choices=BACKENDS),
    Option("qp_max_iter", int, DEFAULT_QP_MAX_ITER, "the QP solver's iteration limit per QP (PIQP's at most 40, then Clarabel's)", low=1),
    Option("min_spacing_ratio", float, DEFAULT_MIN_SPACING_RATIO, "the line keeps 1 − d·κ_ref ≥ this (see frame_bounds)", low=0, high=1, high_open=True),
    Option("screen_m", float, DEFAULT_SCREEN_M, "QPs after the first get only the bounds within this + the last step of the line [m], checked against the rest (0: all bounds; same optimum)", low=0, high=2 * MAX_HALF_WIDTH_M),
    Option("early_tol", float, DEFAULT_EARLY_TOL, "the QP solver's gap/feasibility tolerance for the first QP and those after a step larger than early_step_m (0: every QP at 1e-8, the old path)", low=0, high=1, high_open=True),
    Option("early_step_m", float, DEFAULT_EARLY_STEP_M, "QPs after a step of the line larger than this [m] are early (early_tol); later ones are solved to 1e-8", low=0, high=2 * MAX_HALF_WIDTH_M),
    Option("reuse_solver", bool, DEFAULT_REUSE_SOLVER, "one Clarabel solver per call: later QPs with the same or a few fewer rows go through its data update (measured: no gain)"),
    Option("active_guess", bool, DEFAULT_ACTIVE_GUESS, "exact QPs after an exact one: first try the last answer's active bounds as equalities, kept if it is the QP's optimum (measured: no gain)"),
)
"""The options of the minimum-curvature line (``-o mincurv.<key>=<value>``)."""


@dataclass(frozen=True)
class MinCurvOptions:
    """Typed settings of :func:`min_curvature`; ``width_m`` None means the vehicle's width."""

    width_m: float | None = None
    margin_m: float = 0.0
    weighted: bool = DEFAULT_WEIGHTED
    iterations: int = DEFAULT_MAX_ITERATIONS
    tol_radpm: float = DEFAULT_TOL_RADPM
    backend: str = DEFAULT_BACKEND
    qp_max_iter: int = DEFAULT_QP_MAX_ITER
    min_spacing_ratio: float = DEFAULT_MIN_SPACING_RATIO
    screen_m: float = DEFAULT_SCREEN_M
    early_tol: float = DEFAULT_EARLY_TOL
    early_step_m: float = DEFAULT_EARLY_STEP_M
    reuse_solver: bool = DEFAULT_REUSE_SOLVER
    active_guess: bool = DEFAULT_ACTIVE_GUESS

    def solve(self, track: Track, vehicle_width_m: float) -> MinCurvResult:
        from racebench.mincurv.solve import min_curvature

        width = vehicle_width_m if self.width_m is None else self.width_m
        return min_curvature(track, width, margin_m=self.margin_m, weighted=self.weighted,
                             max_iterations=self.iterations, tol_radpm=self.tol_radpm,
                             backend=self.backend, qp_max_iter=self.qp_max_iter,
                             min_spacing_ratio=self.min_spacing_ratio, screen_m=self.screen_m,
                             early_tol=self.early_tol, early_step_m=self.early_step_m,
                             reuse_solver=self.reuse_solver, active_guess=self.active_guess)

    def metrics(self, res: MinCurvResult) -> dict[str, float]:
        """Scalars of a result for a results row."""
        last = res.history[-1]
        return {
            "kappa_sq_sum": res.objective, "kappa_abs_max_radpm": float(abs(res.kappa_radpm).max()),
            "iqp_converged": float(res.converged), "dkappa_max_radpm": last["dkappa_max_radpm"],
            "qp_iterations_total": float(sum(h["qp_iterations"] for h in res.history)),
        }
