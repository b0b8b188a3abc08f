"""One minimum-time solve: grid, initial point (a seed line or a stored solution), optional coarse pass, IPOPT, optimized line."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from racebench.mintime.config import MintimeConfig
from racebench.mintime.diagnose import INFEASIBLE
from racebench.mintime.model import CONTROLS, evaluate
from racebench.mintime.nlp import NlpSolution, OnIteration, Transcription
from racebench.errors import InputError
from racebench.mintime.seed import InitialPoint, full_seed, geometry_seed
from racebench.mintime.warm import mismatch, stored_solution, warm_point, warm_start
from racebench.raceline import Raceline
from racebench.solution import StoredSolution
from racebench.track import Track
from racebench.vehicle import Vehicle


@dataclass
class MintimeRun:
    """Everything one solve produced (the plugin turns it into a SolverResult)."""

    solution: NlpSolution
    transcription: Transcription
    line: Raceline
    timings_s: dict = field(default_factory=dict)
    coarse: NlpSolution | None = None
    initial_violation: float = float("nan")
    """Largest scaled constraint violation of the fine solve's initial point."""
    start_mu_init: float = float("nan")
    """The barrier parameter IPOPT started the fine solve with (after a fallback: the second start)."""
    warm_started: bool = False
    """Whether IPOPT's warm start (``warm_start_init_point``, multipliers given) began the solve."""
    fallback_iterations: int = 0
    """Iterations of a first attempt from the small barrier start that IPOPT found infeasible
    (0: none); the solution's iterations include them."""


def solver_track(track: Track, step_m: float, prep: str = "ours") -> Track:
    """The track on the collocation grid (the seed's grid if its step already matches);
    ``prep="tum"``: the reference's preprocessing (:mod:`racebench.mintime.track_prep`)."""
    if prep == "tum":
        from racebench.mintime.track_prep import tum_track

        return tum_track(track, step_m)
    n = max(int(round(track.length_m / step_m)), 8)
    if n == track.n_points:
        return track
    return track.resampled(track.length_m / n)


def seed_on(track: Track, seed: Raceline) -> Raceline:
    """The seed's d(s) on another grid of the same track (periodic linear interpolation)."""
    if track is seed.track:
        return seed
    if track.length_m != seed.track.length_m or track.x_m[0] != seed.track.x_m[0]:  # another reference line
        from racebench.mintime.track_prep import seed_on_track

        return seed_on_track(track, seed)
    return Raceline(track, seed.track.interp(seed.d_m, track.s_m))


def initial_point(tr: Transcription, line: Raceline, cfg: MintimeConfig) -> InitialPoint:
    if cfg.seed == "full":
        return full_seed(tr.grid, line, tr.vehicle)
    return geometry_seed(tr.grid, line, tr.vehicle, cfg.v_guess_mps)


NEAR_SOLUTION = 1e-3
"""Largest scaled constraint violation of an initial point treated as (nearly) a solution."""
CONSISTENT = 1.0
"""Largest violation of a full seed that still gets the moderate start (docs/seeds.md)."""


def barrier_start(violation: float, cfg: MintimeConfig) -> dict | None:
    """IPOPT's start for a full seed of this constraint violation (None: the configured one).

    A point that satisfies the constraints deserves a small barrier parameter and bound push
    (IPOPT's default start pushes it away from the bounds the optimum sits on); an inconsistent
    one does not (a small barrier start with a violating point is slower than the default).
    Options given as ``ipopt.*`` win.
    """
    if violation <= NEAR_SOLUTION:
        mu, push = 1e-5, 1e-6
    elif violation <= CONSISTENT:
        mu, push = cfg.warm_mu_init, cfg.warm_bound_push
    else:
        return None
    return {"mu_init": mu, "bound_push": push, "bound_frac": push, **cfg.ipopt}


def solve_mintime(seed: Raceline, vehicle: Vehicle, cfg: MintimeConfig,
                  on_iteration: OnIteration | None = None, guess: StoredSolution | None = None) -> MintimeRun:
    """Solve on ``cfg.step_m`` from ``guess`` (a stored solution, mapped onto this grid and car:
    :mod:`racebench.mintime.warm`) or from ``seed`` (through a coarse pass when
    ``cfg.coarse_step_m``, whose solution then seeds the fine solve the same way: another grid,
    its multipliers mapped kind by kind unless ``regrid_multipliers`` is off); ``on_iteration`` is told of every IPOPT iteration of every pass (display only)."""
    timings = {"build": 0.0, "compile": 0.0, "seed": 0.0, "ipopt": 0.0, "function_evals": 0.0}
    coarse_sol = None
    source = guess
    if source is None and cfg.coarse_step_m:
        ctrack = solver_track(seed.track, cfg.coarse_step_m, cfg.track_prep)
        ccfg = cfg.with_step(cfg.coarse_step_m)
        ctr = Transcription(ctrack, vehicle, ccfg)
        timings["build"] += ctr.build_time_s
        timings["compile"] += ctr.compile_time_s
        t0 = time.perf_counter()
        cinit = initial_point(ctr, seed_on(ctrack, seed), ccfg)
        timings["seed"] += time.perf_counter() - t0
        coarse_sol = ctr.solve(ctr.pack(cinit.x, cinit.u, cinit.xc, cinit.gamma_c), on_iteration=on_iteration)
        timings["coarse_ipopt"] = coarse_sol.timings_s["ipopt"]
        timings["ipopt"] += coarse_sol.timings_s["ipopt"]
        timings["function_evals"] += coarse_sol.timings_s["function_evals"]
        if coarse_sol.success:
            source = stored_solution(ctr, coarse_sol, "")
    track = solver_track(seed.track, cfg.step_m, cfg.track_prep)
    tr = Transcription(track, vehicle, cfg)
    timings["build"] += tr.build_time_s
    timings["compile"] += tr.compile_time_s
    t0 = time.perf_counter()
    line = seed_on(track, seed)
    lam_x0 = lam_g0 = None
    if source is not None:
        problem = mismatch(source, tr)
        if problem:
            raise InputError(problem)
        point = warm_point(source, tr)
        w0, lam_x0, lam_g0 = point.w, point.lam_x, point.lam_g
        violation = tr.violation(w0)
        start = warm_start(violation, point.lam_x is not None, cfg.ipopt, point.regridded)
        if start is None:  # no multipliers (regrid_multipliers off) or too far off: its primal values, a moderate start
            lam_x0 = lam_g0 = None
            start = barrier_start(min(violation, CONSISTENT), cfg)
    else:
        init = initial_point(tr, line, cfg)
        w0 = tr.pack(init.x, init.u, init.xc, init.gamma_c)
        violation = tr.violation(w0)
        start = barrier_start(violation, cfg) if cfg.seed == "full" and cfg.start == "auto" else None
    timings["seed"] += time.perf_counter() - t0
    sol = tr.solve(w0, lam_x0, lam_g0, ipopt=start, on_iteration=on_iteration)
    fallback_iterations = 0
    if (source is not None and not sol.success) or (start is not None and sol.return_status in INFEASIBLE):
        # the small barrier start was a bet on the initial point's quality, and it lost: solve
        # again from the line with the configured start; both attempts count (iterations, time,
        # history stages 0 and 1)
        first = sol
        timings["ipopt"] += first.timings_s["ipopt"]
        timings["function_evals"] += first.timings_s["function_evals"]
        if source is not None:
            init = initial_point(tr, line, cfg)
            w0 = tr.pack(init.x, init.u, init.xc, init.gamma_c)
        sol = tr.solve(w0, on_iteration=on_iteration)
        fallback_iterations = first.iterations
        sol.iterations += first.iterations
        sol.history = ([{**h, "stage": 0.0} for h in first.history] + [{**h, "stage": 1.0} for h in sol.history])
        start = None
    timings["ipopt"] += sol.timings_s["ipopt"]
    timings["function_evals"] += sol.timings_s["function_evals"]
    timings["ipopt_without_evals"] = timings["ipopt"] - timings["function_evals"]
    t0 = time.perf_counter()
    out_line = optimized_line(tr, sol)
    timings["extract"] = time.perf_counter() - t0
    if coarse_sol is not None:  # one convergence history: the coarse pass first (stage 0)
        sol.history = ([{**h, "stage": 0.0} for h in coarse_sol.history]
                       + [{**h, "stage": 1.0} for h in sol.history])
    mu0 = (start or {}).get("mu_init", cfg.ipopt_options()["mu_init"])
    return MintimeRun(solution=sol, transcription=tr, line=out_line, timings_s=timings, coarse=coarse_sol,
                      initial_violation=violation, start_mu_init=float(mu0), fallback_iterations=fallback_iterations,
                      warm_started=bool(start and start.get("warm_start_init_point") == "yes"))


def optimized_line(tr: Transcription, sol: NlpSolution) -> Raceline:
    """The solution as a Raceline on the collocation grid: n, v, a_x, a_y, controls, states, time."""
    track = tr.grid.track
    x, u = sol.x, sol.u
    dx, sf = evaluate(tr.model.dynamics, x, u, track.kappa_radpm[:, None])
    _power, _kamm, _load, acc = evaluate(tr.model.path, x, u)
    ax = dx[:, 0] / sf[:, 0]  # dv/dt along the path
    dt = _interval_times(tr, sol)
    t = np.concatenate([[0.0], np.cumsum(dt)[:-1]])
    extra = {
        "n_m": x[:, 3].copy(), "beta_rad": x[:, 1].copy(), "omega_z_radps": x[:, 2].copy(),
        "xi_rad": x[:, 4].copy(), "ay_mps2": acc[:, 1].copy(), "t_s": t,
        **{name: u[:, i].copy() for i, name in enumerate(CONTROLS)},
    }
    return Raceline(track, x[:, 3].copy(), v_mps=x[:, 0].copy(), ax_mps2=ax,
                    lap_time_s=sol.lap_time_s, extra=extra)


def _interval_times(tr: Transcription, sol: NlpSolution) -> np.ndarray:
    col, h = tr.grid.colloc, tr.grid.h_m
    kap = tr.grid.kappa_colloc()
    n, d = sol.xc.shape[:2]
    _dx, sf = evaluate(tr.model.dynamics, sol.xc.reshape(-1, sol.xc.shape[2]),
                       np.repeat(sol.u, d, axis=0), kap.reshape(-1, 1))
    return h * (sf.reshape(n, d) * col.B[None, 1:]).sum(axis=1)
