"""``mincurv``: the minimum-curvature line (Heilmeier et al. 2020) with its QSS speed profile.

The fixed-trajectory result: the line from :func:`racebench.mincurv.min_curvature` (sparse QP,
Clarabel, IQP re-linearization), then the ``qss`` forward-backward speed profile and lap time
on it. The seed only supplies the track: the IQP always starts at the reference line, so the
result does not depend on the seed.

Options (``--option key=value``): ``width_m`` (default: the vehicle's optimization_width_m),
``margin_m`` (0), ``weighted`` (true: ∫κ²ds; false: Σκ² over the grid points), ``iterations`` (IQP
cap, 20), ``tol_radpm`` (stop when max |Δκ| between iterations is below, 1e-3),
``backend`` (``clarabel``: Clarabel's API directly; ``cvxpy``: the same QP through cvxpy),
``qp_max_iter`` (Clarabel's iteration limit per QP, 200), ``min_spacing_ratio`` (0.5: the line
keeps 1 − d·κ_ref ≥ this, see racebench.mincurv.frame_bounds). The runner hands every solver
all options: ``mincurv.<key>`` addresses this one only (an unknown such key is an error);
plain keys it does not know are left to the other solvers and named in the run's message.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from racebench import hookimpl
from racebench.errors import InputError
from racebench.mincurv import (
    BACKENDS, DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_SPACING_RATIO, DEFAULT_QP_MAX_ITER,
    DEFAULT_TOL_RADPM, DEFAULT_WEIGHTED, MinCurvResult, QpFailure, min_curvature,
)
from racebench.plugins.solvers.qss import solve_qss
from racebench.raceline import Raceline
from racebench.track import Track
from racebench.types import SolverResult
from racebench.vehicle import Vehicle

PREFIX = "mincurv."


@dataclass(frozen=True)
class MinCurvOptions:
    """The user's options, parsed; ``width_m`` None means the vehicle's optimization width."""

    width_m: float | None = None
    margin_m: float = 0.0
    weighted: bool = DEFAULT_WEIGHTED
    iterations: int = DEFAULT_MAX_ITERATIONS
    tol_radpm: float = DEFAULT_TOL_RADPM
    backend: str = "clarabel"
    qp_max_iter: int = DEFAULT_QP_MAX_ITER
    min_spacing_ratio: float = DEFAULT_MIN_SPACING_RATIO

    @classmethod
    def parse(cls, options: dict[str, str], where: str = "mincurv") -> tuple["MinCurvOptions", list[str]]:
        """The options, and the keys left unused (the runner hands every solver all options).

        ``mincurv.key`` addresses this solver only: an unknown one is an error.
        """
        known = {"width_m": float, "margin_m": float, "weighted": _bool, "iterations": int,
                 "tol_radpm": float, "backend": str, "qp_max_iter": int, "min_spacing_ratio": float}
        values, unused = {}, []
        for raw_key, text in options.items():
            key = raw_key.removeprefix(PREFIX)
            if key not in known:
                if raw_key.startswith(PREFIX):
                    raise InputError(f"{where}: unknown option '{raw_key}' (known: {', '.join(known)})")
                unused.append(raw_key)
                continue
            try:
                values[key] = known[key](str(text).strip())
            except ValueError:
                raise InputError(f"{where}: option {key}={text!r} is not {_KIND[known[key]]}") from None
        opts = cls(**values)
        if opts.backend not in BACKENDS:
            raise InputError(f"{where}: option backend={opts.backend!r} (known: {', '.join(BACKENDS)})")
        return opts, unused

    def solve(self, track: Track, vehicle: Vehicle) -> MinCurvResult:
        width = vehicle.optimization_width_m if self.width_m is None else self.width_m
        return min_curvature(track, width, margin_m=self.margin_m, weighted=self.weighted,
                             max_iterations=self.iterations, tol_radpm=self.tol_radpm,
                             backend=self.backend, qp_max_iter=self.qp_max_iter,
                             min_spacing_ratio=self.min_spacing_ratio)


def _bool(text: str) -> bool:
    """true/false, yes/no, on/off, 1/0."""
    low = text.lower()
    if low in ("1", "true", "yes", "on"):
        return True
    if low in ("0", "false", "no", "off"):
        return False
    raise ValueError(text)


def result_metrics(res: MinCurvResult) -> dict[str, float]:
    """Scalars for the results row."""
    last = res.history[-1]
    return {
        "kappa_sq_sum": res.objective, "kappa_abs_max_radpm": float(abs(res.kappa_radpm).max()),
        "iqp_converged": float(res.converged), "dkappa_max_radpm": last["dkappa_max_radpm"],
        "qp_iterations_total": float(sum(h["qp_iterations"] for h in res.history)),
    }


_KIND = {float: "a number", int: "a whole number", str: "a name", _bool: "true or false"}


class MinCurvSolver:
    name = "mincurv"
    description = "minimum-curvature line (sparse QP, Clarabel, IQP) + QSS speed profile"

    def skip_reason(self, track, vehicle, initializer):
        return None

    def solve(self, seed: Raceline, vehicle: Vehicle, options: dict[str, str]) -> SolverResult:
        opts, unused = MinCurvOptions.parse(options)
        try:
            res = opts.solve(seed.track, vehicle)
        except QpFailure as exc:
            return SolverResult(raceline=None, status="failed", message=str(exc), solver_status=exc.status)
        t0 = time.perf_counter()
        line = solve_qss(Raceline(seed.track, res.d_m), vehicle)
        t_qss = time.perf_counter() - t0
        notes = [] if res.converged else [
            f"IQP stopped at the cap of {res.iterations} iterations with a curvature change of "
            f"{res.history[-1]['dkappa_max_radpm']:.2e} rad/m (tol {opts.tol_radpm:.0e})"]
        if [k for k in unused if k != "seed"]:
            notes.append(f"options not used by mincurv: {', '.join(k for k in unused if k != 'seed')}")
        message = "; ".join(notes)
        return SolverResult(
            raceline=line, solver_status=res.solver_status, message=message,
            iterations=res.iterations,
            timings_s={"qp": res.timings_s["qp"], "linearize": res.timings_s["linearize"],
                       "mincurv": res.timings_s["total"], "qss": t_qss},
            metrics=result_metrics(res), history=res.history,
        )


@hookimpl
def racebench_solvers():
    return [MinCurvSolver()]
