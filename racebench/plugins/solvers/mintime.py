"""``mintime``: minimum-time optimal control on the seed's track, CasADi + IPOPT.

Christ et al. (2021) double-track model with quasi-steady load transfer and a friction circle
per tyre (see :mod:`racebench.mintime`). The seed line becomes IPOPT's initial point
(``--seed geometry``: n and ξ only; ``--seed full``: every state and control). Every run
records IPOPT's iterations, status, build / IPOPT / function-evaluation times and the
per-iteration objective and infeasibilities; the optimized line carries n, v, a_x, a_y, the
other states and the controls. Options: ``racebench.mintime.config.OPTIONS`` (``bench options mintime``).
CasADi is imported by the first :meth:`MintimeSolver.solve`, not by registering the plugin.
"""

from __future__ import annotations

import time

from racebench import hookimpl
from racebench.harness.progress import iteration_line
from racebench.mintime.config import OPTIONS, STRUCTURED, config_from_values
from racebench.raceline import Raceline
from racebench.types import InitialGuess, SolverResult, seed_line
from racebench.vehicle import Vehicle, parameter_hash


class MintimeSolver:
    name = "mintime"
    description = "minimum-time optimal control, double-track model (Christ et al. 2021), CasADi + IPOPT"
    options = OPTIONS
    takes_initial_guess = True
    """An InitialGuess with a stored solution is mapped onto this grid and car and warm-started."""

    def skip_reason(self, track, vehicle, initializer):
        return None

    def solve(self, seed: Raceline | InitialGuess, vehicle: Vehicle, options: dict) -> SolverResult:
        from racebench.mintime.diagnose import SUCCESS, failure_message
        from racebench.mintime.nlp import CasadiError  # CasADi: imported by the first solve
        from racebench.mintime.verify import verify_solution
        from racebench.mintime.warm import stored_solution

        t0 = time.perf_counter()
        cfg = config_from_values(options, vehicle)
        guess = seed.solution if isinstance(seed, InitialGuess) else None
        seed = seed_line(seed)
        try:
            run = self._solve(seed, vehicle, cfg, guess)
        except CasadiError as exc:
            return SolverResult(raceline=None, status="failed", solver_status="casadi_error",
                                message=str(exc), timings_s={"total": time.perf_counter() - t0})
        sol, tr = run.solution, run.transcription
        timings = dict(run.timings_s)
        metrics = {
            "intervals": float(tr.grid.n), "nlp_variables": float(tr.n_vars),
            "nlp_constraints": float(len(tr.lbg)), "step_m": tr.grid.h_m,
            "objective": sol.objective, "last_iterate_lap_time_s": sol.lap_time_s,
            "initial_violation": run.initial_violation, "start_mu_init": run.start_mu_init,
            "start_fallback_iterations": float(run.fallback_iterations),
            "warm_start": float(run.warm_started),
            "compiled": float(tr.compiled is not None),
            "nlp_solver_fatrop": float(sol.nlp_solver == "fatrop"),
            "nlp_solver_sqp_hpipm": float(sol.nlp_solver == "sqp-hpipm"),
        }
        notes = []
        if cfg.nlp_solver in STRUCTURED:
            name, tag = cfg.nlp_solver, cfg.nlp_solver.replace("-", "_")
            fell_back = sol.nlp_solver != name or (run.coarse is not None and run.coarse.nlp_solver != name)
            metrics["nlp_fallback"] = float(fell_back)
            for label, s in (("coarse pass", run.coarse), ("solve", sol)):
                if s is not None and s.fallback_reason:
                    notes.append(f"{label}: {s.fallback_reason}; IPOPT's answer")
                    timings[f"{tag}_attempt_{label.split()[0]}"] = s.attempt_timings_s.get("wall_s", 0.0)
                    metrics[f"{tag}_attempt_iterations_{label.split()[0]}"] = float(s.attempt_timings_s.get("iterations", 0))
            if "linear_algebra" in sol.timings_s:
                timings["linear_algebra"] = sol.timings_s["linear_algebra"]
        if run.coarse is not None:
            metrics["coarse_iterations"] = float(run.coarse.iterations)
            metrics["coarse_lap_time_s"] = run.coarse.lap_time_s
        ok = sol.return_status in SUCCESS
        if ok and cfg.verify:
            tv = time.perf_counter()
            metrics.update(verify_solution(tr, sol, run.line))
            timings["verify"] = time.perf_counter() - tv
        timings["total"] = time.perf_counter() - t0
        iterations = sol.iterations
        metrics["total_iterations"] = float(sol.iterations + (run.coarse.iterations if run.coarse else 0))
        fallback = f"nlp_solver={cfg.nlp_solver} fell back to IPOPT ({'; '.join(notes)})" if notes else ""
        if ok:
            return SolverResult(raceline=run.line, status="ok", solver_status=sol.return_status,
                                iterations=iterations, timings_s=timings, metrics=metrics,
                                history=sol.history, message=fallback,
                                solution=stored_solution(tr, sol, parameter_hash(vehicle)))
        message = failure_message(sol.return_status, tr.grid.track, vehicle, cfg, sol.iterations)
        message = f"{message}; {fallback}" if fallback else message
        return SolverResult(raceline=None, status="failed", message=message,
                            solver_status=sol.return_status, iterations=iterations,
                            timings_s=timings, metrics=metrics, history=sol.history)

    @staticmethod
    def _solve(seed: Raceline, vehicle: Vehicle, cfg, guess=None):
        """The solve, with IPOPT's iterations shown when ``progress`` asks for them."""
        from racebench.mintime.solve import solve_mintime

        if not cfg.progress:
            return solve_mintime(seed, vehicle, cfg, guess=guess)
        with iteration_line(f"mintime {seed.track.name}", cfg.progress) as report:
            return solve_mintime(seed, vehicle, cfg, guess=guess, on_iteration=lambda i, f, violation: report(
                i, f"IPOPT iteration {i}: objective {f:.6g}, violation {violation:.1e}"))


@hookimpl
def racebench_solvers():
    return [MintimeSolver()]
