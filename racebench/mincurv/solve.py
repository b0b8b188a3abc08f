"""The iterative QP (IQP): re-linearize, solve, accept only steps that lower the true cost."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from racebench.errors import InputError
from racebench.track import Track
from racebench.mincurv.defaults import (
    BACKENDS, DEFAULT_BACKEND, DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_SPACING_RATIO, DEFAULT_QP_MAX_ITER, DEFAULT_TOL_RADPM,
    DEFAULT_ACTIVE_GUESS, DEFAULT_EARLY_STEP_M, DEFAULT_EARLY_TOL, DEFAULT_REUSE_SOLVER, DEFAULT_SCREEN_M, DEFAULT_WEIGHTED, _OK_STATUSES,
)
from racebench.mincurv.geometry import (
    Linearization, _points, _weights, frame_bounds, line_cost, linearize, offset_bounds, simpson_weights,
)
from racebench.mincurv.qp import LINEARIZATIONS, QpFailure, _J_KEYS, _qp_data, _qp_for

@dataclass
class MinCurvResult:
    """The minimum-curvature line as offsets on the track grid, and how the solve went."""

    d_m: np.ndarray
    kappa_radpm: np.ndarray
    """Curvature of the line (closed chord-length spline through its points)."""
    objective: float
    """:func:`line_cost` of the final line: ∫κ²ds (rad²/m) when weighted, else Σκ² (rad²/m²),
    measured from the line's own points."""
    iterations: int
    """Outer (IQP) iterations, i.e. QPs solved."""
    converged: bool
    solver_status: str
    """The QP solver's status of the last QP ("Solved" from PIQP, else Clarabel's own)."""
    lower_m: np.ndarray
    upper_m: np.ndarray
    timings_s: dict[str, float] = field(default_factory=dict)
    """Wall time [s]: setup (the QP's pattern), jacobian (the QP data at each line), qp (solving
    the QPs; the piqp and clarabel backends split it into qp_assembly, piqp_setup, piqp_solve,
    clarabel_setup, clarabel_solve),
    step_control (each new line's true cost, backtracking), linearize (jacobian + step_control),
    total."""
    history: list[dict[str, float]] = field(default_factory=list)
    stop_reason: str = "converged"
    """Why the IQP stopped: converged, the iteration cap, or no step lowering the cost."""


# ---------------------------------------------------------------------- the solve
MAX_STEP_HALVINGS = 12
"""Backtracking of an IQP step: 1, ½, ¼, ... of the QP's step, until the line's true Σκ² does
not rise; when none of these does, the IQP stops at the current line."""


def _true_cost(track: Track, alpha: np.ndarray, weighted: bool) -> tuple[Linearization, float]:
    lin = linearize(_points(track, alpha))
    return lin, line_cost(lin, weighted)


def min_curvature(
    track: Track,
    width_m: float,
    *,
    margin_m: float = 0.0,
    weighted: bool = DEFAULT_WEIGHTED,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    tol_radpm: float = DEFAULT_TOL_RADPM,
    backend: str = DEFAULT_BACKEND,
    bounds_m: tuple[np.ndarray, np.ndarray] | None = None,
    qp_max_iter: int = DEFAULT_QP_MAX_ITER,
    min_spacing_ratio: float = DEFAULT_MIN_SPACING_RATIO,
    linearization: str = "exact",
    screen_m: float = DEFAULT_SCREEN_M,
    early_tol: float = DEFAULT_EARLY_TOL,
    early_step_m: float = DEFAULT_EARLY_STEP_M,
    reuse_solver: bool = DEFAULT_REUSE_SOLVER,
    active_guess: bool = DEFAULT_ACTIVE_GUESS,
    start_m: np.ndarray | None = None,
) -> MinCurvResult:
    """The minimum-curvature line on ``track`` for a vehicle ``width_m`` wide.

    Each IQP iteration solves the QP linearized at the current line, then measures the true
    Σκ² of the result (the chord-length spline through its own points) and backtracks the step
    until that does not rise (:data:`MAX_STEP_HALVINGS`); so the objective never increases from
    the reference line's. ``max_iterations`` = 1 solves the single QP linearized at the
    reference line; more re-linearize until max |κ_k − κ_{k−1}| < ``tol_radpm``, or until no
    step lowers Σκ². ``linearization``: ``exact`` (the chord knots and first derivatives move
    with the line, :func:`curvature_jacobian`) or ``frozen`` (Heilmeier et al.: both frozen,
    which favours the inside of a corner: on a ring it stops where the frozen model says so).
    ``backend``: ``piqp`` (default: PIQP for each QP, Clarabel for one PIQP does not solve),
    ``clarabel`` (Clarabel alone, the path before) or ``cvxpy`` (Clarabel through cvxpy). Raises
    :class:`InputError` for infeasible bounds or bad options, :class:`QpFailure` when Clarabel
    does not solve a QP. ``bounds_m`` = (lb, ub) replaces the bounds from
    ``width_m``/``margin_m`` (used to compare with another line inside that line's own limits);
    ``qp_max_iter`` is the QP solver's iteration limit per QP; ``min_spacing_ratio``: see
    :func:`frame_bounds`. ``screen_m`` > 0 (Clarabel, also where it stands in for PIQP): the QPs after the first get only
    the bounds within ``screen_m`` + the last step's largest |Δd| of the current line, and the
    answer is checked against all others (re-solved with those it crosses: the same optimum,
    ~10 % less CPU time; 0: every QP gets all bounds, the path before this option). ``early_tol``
    > 0 (piqp and clarabel backends, exact linearization): the first QP, and those after a step that moved the line by more
    than ``early_step_m``, are solved to this gap and feasibility tolerance instead of Clarabel's
    1e-8 (~20 % fewer interior-point iterations); all later QPs (and the last one allowed) are
    solved to 1e-8, and an inexact QP never ends the IQP (0: every QP at 1e-8, the path before this option).
    ``reuse_solver`` and ``active_guess`` (Clarabel backend, both off: measured, no gain; see
    :class:`~racebench.mincurv.qp._ClarabelQP`) keep a Clarabel solver, or the last answer's active
    bounds, between the QPs of one call. ``start_m``: the IQP starts from this line (offsets on the
    track grid, clipped to the bounds) instead of the reference line; its cost is the one that never
    rises. The same inputs give bit-identical results whatever ran before.
    """
    if backend not in BACKENDS:
        raise InputError(f"unknown minimum-curvature backend '{backend}' (known: {', '.join(BACKENDS)})")
    if linearization not in LINEARIZATIONS:
        raise InputError(f"unknown minimum-curvature linearization '{linearization}' "
                         f"(known: {', '.join(LINEARIZATIONS)})")
    if int(max_iterations) < 1:
        raise InputError(f"max_iterations must be ≥ 1 (got {max_iterations})")
    if not (np.isfinite(tol_radpm) and tol_radpm > 0):
        raise InputError(f"tol_radpm must be > 0 (got {tol_radpm})")
    if not (np.isfinite(screen_m) and screen_m >= 0):
        raise InputError(f"screen_m must be ≥ 0 m (got {screen_m})")
    if not (np.isfinite(early_tol) and 0 <= early_tol < 1):
        raise InputError(f"early_tol must be in [0, 1) (got {early_tol})")
    if not (np.isfinite(early_step_m) and early_step_m >= 0):
        raise InputError(f"early_step_m must be ≥ 0 m (got {early_step_m})")
    for name, value in (("reuse_solver", reuse_solver), ("active_guess", active_guess)):
        if value and backend != "clarabel":
            raise InputError(f"{name} applies to the clarabel backend (got backend '{backend}')")
    if int(qp_max_iter) < 1:
        raise InputError(f"qp_max_iter must be ≥ 1 (got {qp_max_iter})")
    t_start = time.perf_counter()
    if bounds_m is None:
        lb, ub = offset_bounds(track, width_m, margin_m)
    else:
        lb, ub = (np.broadcast_to(np.asarray(b, float), track.s_m.shape) for b in bounds_m)
        bad = np.flatnonzero(~(lb <= ub))  # also catches NaN
        if len(bad):
            raise InputError(f"track {track.name}: lower bound above upper bound at s = {track.s_m[bad[0]]:.1f} m")
    lb, ub = frame_bounds(track, lb, ub, min_spacing_ratio)
    n = track.n_points
    exact = linearization == "exact"
    iqp = dict(weighted=weighted, max_iterations=int(max_iterations), tol_radpm=tol_radpm, backend=backend,
               qp_max_iter=int(qp_max_iter), exact=exact, screen_m=screen_m, early_tol=early_tol,
               early_step_m=early_step_m, reuse_solver=bool(reuse_solver), active_guess=bool(active_guess))
    if start_m is None:
        alpha0 = np.zeros(n)
    else:
        alpha0 = np.asarray(start_m, float)
        if alpha0.shape != (n,) or not np.all(np.isfinite(alpha0)):
            raise InputError(f"track {track.name}: start_m must be {n} finite offsets, one per grid point "
                             f"(got shape {alpha0.shape})")
        alpha0 = np.clip(alpha0, lb, ub)
    alpha, lin, cost, k, converged, status, stop, history, timings, qp = _iqp(track, lb, ub, alpha0, **iqp)
    timings["linearize"] = timings["jacobian"] + timings["step_control"]
    timings.update(getattr(qp, "timings_s", {}))  # the piqp and clarabel backends' split of "qp"
    timings["total"] = time.perf_counter() - t_start
    return MinCurvResult(
        d_m=alpha, kappa_radpm=lin.kappa_radpm, objective=cost, iterations=k,
        converged=converged, solver_status=status, lower_m=lb, upper_m=ub, timings_s=timings,
        history=history, stop_reason=stop,
    )


def _iqp(track: Track, lb: np.ndarray, ub: np.ndarray, alpha0: np.ndarray, *, weighted: bool, max_iterations: int,
         tol_radpm: float, backend: str, qp_max_iter: int, exact: bool, screen_m: float, early_tol: float,
         early_step_m: float, reuse_solver: bool, active_guess: bool):
    """The IQP from the line ``alpha0`` (see :func:`min_curvature`): (α, its linearization, its cost,
    QPs solved, converged, Clarabel's last status, the stop reason, history, timings, the QP object)."""
    n = track.n_points
    alpha = alpha0
    lin, cost = _true_cost(track, alpha, weighted)
    t0 = time.perf_counter()
    qp = _qp_for(backend, n, qp_max_iter, reuse_solver, active_guess)
    timings = {"setup": time.perf_counter() - t0, "jacobian": 0.0, "step_control": 0.0, "qp": 0.0}
    history: list[dict[str, float]] = [
        {"iteration": 0, "objective": cost, "dkappa_max_radpm": float("nan"),
         "lin_error_radpm": float("nan"), "qp_s": 0.0, "qp_iterations": 0, "step": 0.0, "qp_solves": 0,
         "qp_tol": 0.0, "qp_builds": 0, "qp_fallbacks": 0}
    ]
    converged, status, k, stop, last_step = False, "", 0, "iteration cap", 0.0
    tight = False  # once a QP is solved to the full tolerance (1e-8), all later ones are
    for k in range(1, max_iterations + 1):
        t0 = time.perf_counter()
        qd = _qp_data(track, lin, alpha, lb, ub, weighted, exact=exact)
        timings["jacobian"] += time.perf_counter() - t0
        t0, solves, builds = time.perf_counter(), getattr(qp, "solves", 0), getattr(qp, "builds", 0)
        fallbacks = getattr(qp, "fallbacks", 0)
        # after the first QP: the bounds within screen_m + the last step of the line (Clarabel's)
        screen = (alpha, screen_m + last_step) if k > 1 and screen_m > 0 and backend != "cvxpy" else None
        # inexact QPs while the line still moves by metres: it is re-linearized anyway
        loose = (early_tol > 0 and backend != "cvxpy" and exact and not tight and k < max_iterations
                 and (k == 1 or last_step > early_step_m))
        tol = early_tol if loose else None
        tight = tight or not loose
        a_qp, mx, my, status, qp_iters = qp.solve(qd) if backend == "cvxpy" else qp.solve(qd, screen, tol)
        dt = time.perf_counter() - t0
        timings["qp"] += dt
        if status not in _OK_STATUSES or a_qp is None:
            raise QpFailure(
                f"track {track.name}: Clarabel did not solve the minimum-curvature QP of IQP "
                f"iteration {k} (status {status})", status)
        a_qp = np.clip(a_qp, lb, ub)
        t0 = time.perf_counter()
        j, e = qd.blocks[0]
        kappa_pred = e + sum(j[key] * v for key, v in zip(
            _J_KEYS, (a_qp, np.roll(a_qp, -1), mx, np.roll(mx, -1), my, np.roll(my, -1))))
        kappa_pred = kappa_pred / np.sqrt(simpson_weights(lin.h_m, weighted)[0] if exact
                                          else (_weights(lin.h_m) if weighted else 1.0))
        step, a_new = 1.0, a_qp
        lin_new, cost_new = _true_cost(track, a_new, weighted)
        lin_error = float(np.max(np.abs(kappa_pred - lin_new.kappa_radpm)))
        dkappa = float(np.max(np.abs(lin_new.kappa_radpm - lin.kappa_radpm)))
        halvings = 0
        while not cost_new <= cost and halvings < MAX_STEP_HALVINGS:
            halvings += 1
            step *= 0.5
            a_new = alpha + step * (a_qp - alpha)
            lin_new, cost_new = _true_cost(track, a_new, weighted)
        timings["step_control"] += time.perf_counter() - t0
        accepted = cost_new <= cost
        dkappa_step = float(np.max(np.abs(lin_new.kappa_radpm - lin.kappa_radpm))) if accepted else 0.0
        history.append({
            "iteration": k, "objective": cost_new if accepted else cost,
            "dkappa_max_radpm": dkappa_step if accepted else dkappa,
            "lin_error_radpm": lin_error, "qp_s": dt, "qp_iterations": qp_iters,
            "step": step if accepted else 0.0, "qp_solves": getattr(qp, "solves", solves + 1) - solves,
            "qp_tol": tol or 0.0, "qp_builds": getattr(qp, "builds", builds + 1) - builds,
            "qp_fallbacks": getattr(qp, "fallbacks", 0) - fallbacks,
        })
        if loose and (not accepted or dkappa_step < tol_radpm):
            tight = True  # an inexact QP neither stops nor ends the IQP: the next QP is exact
            if accepted:
                alpha, lin, cost, last_step = a_new, lin_new, cost_new, float(np.max(np.abs(a_new - alpha)))
            continue
        if not accepted:
            # no step along the QP's direction lowers the cost: the line is (numerically) stationary
            converged = dkappa < tol_radpm or np.max(np.abs(a_qp - alpha)) < 1e-6
            stop = "converged" if converged else "no step along the QP's direction lowers the cost"
            break
        alpha, lin, cost, last_step = a_new, lin_new, cost_new, float(np.max(np.abs(a_new - alpha)))
        if dkappa_step < tol_radpm:
            converged, stop = True, "converged"
            break
    else:
        stop = "iteration cap"
    return alpha, lin, cost, k, converged, status, stop, history, timings, qp
