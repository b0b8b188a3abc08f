"""Restarting the minimum-time NLP from a stored solution: what is stored, how it is mapped, which start.

**Stored** (:func:`stored_solution`, one ``.npz`` per ok run, :class:`racebench.solution.StoredSolution`):
IPOPT's primal vector ``w``, its bound and constraint multipliers ``lam_x`` and ``lam_g``, the grid
``s_m``, the scales of the block columns, and a header with the step, the track, the vehicle's
name, parameter hash and parameters, and the settings that shape the NLP (``path_points``,
``scaling``, the penalties and the reference regime's row options, :data:`SHAPE_SETTINGS`).

**Mapped** (:func:`warm_point`) onto any transcription of a track with the same block layout:
- another step: every block column (states at the grid points, controls, collocation states,
  γ_y) is interpolated along the lap at its own position in its interval (a state at τ = 0, a
  control at τ = ½, collocation point j at τ_j), periodically, by the fraction of the lap (so a
  track whose length changed a little maps too). The multipliers (``regrid_multipliers``, on by
  default) are mapped by what they are (:func:`regrid_multipliers`): those of the collocation
  and continuity rows are the costate (times the quadrature weight B_j, in the scaled rows),
  the same on any step, so they are interpolated as they are; those of the point constraints
  (path rows, actuator rates, every bound) are a multiplier density times the interval length,
  so they are interpolated and scaled by h_new / h_old. Measured against a fine optimum's own
  multipliers on the hairpin (``benchmarks/multiplier_mapping.py``, docs/seeds.md);
- another vehicle: the same physical states and controls and the same multipliers, rescaled by
  the new vehicle's variable scales, then clipped into the new bounds (speed, steering, forces,
  track limits of the new width).

**Started** (:func:`warm_start`): a point with multipliers gets IPOPT's warm start
(``warm_start_init_point``) with a barrier start and pushes chosen from its scaled violation θ₀:
on the same grid μ₀ = 1e-9 for θ₀ ≤ 1e-3 (the optimum itself: docs/seeds.md, 0–7 iterations),
1e-7 for θ₀ ≤ 0.1 (a neighbouring car setup), 1e-3 for θ₀ ≤ 10 (another car); from another grid
:data:`REGRID_MU` for θ₀ ≤ :data:`REGRID_FAR` (at μ₀ = 1e-3 Spielberg 12 m → 3 m took 239
fine iterations, at 1e-4 52; docs/seeds.md). A point without multipliers
(``regrid_multipliers=false`` across grids) or a worse one gives its primal values
only, at μ₀ = bound push = ``warm_mu_init`` / ``warm_bound_push``. A warm start that does not
converge is repeated from the line with the configured start (:func:`racebench.mintime.solve.solve_mintime`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racebench.mintime.model import NU, NX
from racebench.solution import StoredSolution, vehicle_params

FORMAT = 1
"""Version of the stored layout; a file of another version is refused with one line."""
LAYOUT_SETTINGS = ("path_points",)
"""Settings that change the NLP's block layout: a solution maps only onto the same."""
SHAPE_SETTINGS = ("path_points", "scaling", "penalty_steer", "penalty_force", "row_scaling", "friction_lower",
                  "omega_max_radps", "track_prep", "penalty_force_n")
"""Settings that shape the NLP (stored; the nearest-source search prefers equal ones)."""

NEAR_SOLUTION = 1e-3
"""θ₀ up to which a point with multipliers is treated as the optimum itself."""
NEARBY = 0.1
"""θ₀ up to which a point with multipliers is a neighbour's optimum (a small change of the car)."""
FAR = 10.0
"""θ₀ up to which a point with multipliers still gets IPOPT's warm start (another step, another car)."""


@dataclass
class WarmPoint:
    """IPOPT's initial point on a transcription: primal, bound and constraint multipliers."""

    w: np.ndarray
    lam_x: np.ndarray | None
    lam_g: np.ndarray | None
    regridded: bool = False
    """Whether it was mapped from another grid (its start follows :data:`REGRID_MU`)."""


def column_scales(tr) -> np.ndarray:
    """Physical value = scale × NLP variable, for each column of an interval's block."""
    d = tr.grid.colloc.degree
    sc = tr.scales
    return np.concatenate([sc.x, sc.u, np.tile(sc.x, d), np.full(tr.n_alg, sc.u[3])])


def column_offsets(tr) -> np.ndarray:
    """Where in its interval (τ ∈ [0, 1]) each block column lives."""
    tau = tr.grid.colloc.tau[1:]
    return np.concatenate([np.zeros(NX), np.full(NU, 0.5), np.repeat(tau, NX), tau[:tr.n_alg]])


def rows_per_interval(tr) -> int:
    """Constraint rows of one interval: collocation, continuity, power, friction ×4, load
    transfer, pedal, rates ×3, and 6 path rows per collocation point with ``path_points=all``."""
    nx_rows = NX * tr.grid.colloc.degree + NX
    return nx_rows + 10 + 6 * tr.n_alg


def row_offsets(tr) -> np.ndarray:
    """Where in its interval (τ ∈ [0, 1]) each constraint row of an interval lives, in the order
    of :func:`rows_per_interval`: collocation rows at τ_j, continuity and the end path rows at
    X_{k+1} (τ = 1), the actuator rates at X_k (τ = 0), the path rows of collocation point j at τ_j."""
    tau = tr.grid.colloc.tau[1:]
    return np.concatenate([np.repeat(tau, NX), np.ones(NX), np.ones(7), np.zeros(3), np.repeat(tau[:tr.n_alg], 6)])


def costate_rows(tr) -> np.ndarray:
    """Which rows of an interval are dynamics rows (collocation, continuity): their multipliers
    are the costate, the same on any step; every other row is a point constraint."""
    return np.arange(rows_per_interval(tr)) < NX * tr.grid.colloc.degree + NX


def stored_solution(tr, sol, vehicle_hash: str) -> StoredSolution:
    """What an ok solve stores to be restarted from (primal, multipliers, grid, header)."""
    track = tr.grid.track
    arrays = {"w": sol.w, "lam_x": sol.lam_x, "lam_g": sol.lam_g, "s_m": track.s_m,
              "column_scales": column_scales(tr), "narrow_idx": np.asarray(tr.narrow_idx, np.int64)}
    meta = {
        "solver": "mintime", "format": FORMAT, "track": track.name, "length_m": float(track.length_m),
        "intervals": int(tr.grid.n), "step_m": float(tr.grid.h_m), "block": int(tr.BLOCK),
        "vehicle": tr.vehicle.name, "vehicle_hash": vehicle_hash, "vehicle_params": vehicle_params(tr.vehicle),
        "settings": {k: getattr(tr.cfg, k) for k in SHAPE_SETTINGS},
        "lap_time_s": float(sol.lap_time_s), "iterations": int(sol.iterations),
    }
    return StoredSolution(arrays=arrays, meta=meta)


def mismatch(stored: StoredSolution, tr) -> str | None:
    """Why ``stored`` cannot seed this transcription (another solver, format or layout), or None."""
    meta = stored.meta
    where = f"stored solution of run {stored.source_key or '?'}"
    if stored.solver != "mintime":
        return f"{where} is from solver '{stored.solver}', not mintime"
    if meta.get("format") != FORMAT:
        return f"{where} has format {meta.get('format')!r}, this racebench reads {FORMAT}"
    for key in LAYOUT_SETTINGS:
        theirs, mine = meta.get("settings", {}).get(key), getattr(tr.cfg, key)
        if theirs != mine:
            return f"{where} was solved with mintime.{key}={theirs}, this run uses {mine} (another NLP layout)"
    need = ("w", "lam_x", "lam_g", "s_m", "column_scales")
    missing = [k for k in need if k not in stored.arrays]
    if missing or int(meta.get("block", -1)) != tr.BLOCK:
        return f"{where} is damaged (arrays {', '.join(missing) or 'of another block size'})"
    n = int(meta.get("intervals", -1))
    if stored.arrays["w"].shape != (n * tr.BLOCK,) or stored.arrays["lam_x"].shape != (n * tr.BLOCK,):
        return f"{where} is damaged (w or lam_x does not match its {n} intervals)"
    return None


def _resample(values: np.ndarray, offsets: np.ndarray, n_from: int, n_to: int) -> np.ndarray:
    """(n_from, m) values at (k + offset_j) / n_from of the lap → the same on n_to intervals
    (periodic linear interpolation per column; identity when the grids agree)."""
    if n_from == n_to:
        return values.copy()
    out = np.empty((n_to, values.shape[1]))
    for j, off in enumerate(offsets):
        src = (np.arange(n_from) + off) / n_from
        dst = (np.arange(n_to) + off) / n_to
        out[:, j] = np.interp(dst, src, values[:, j], period=1.0)
    return out


def regrid_multipliers(stored: StoredSolution, tr) -> tuple[np.ndarray, np.ndarray]:
    """The stored multipliers on another grid (``lam_x``, ``lam_g``), each kind by what it is.

    The discrete Lagrangian of the collocation NLP is a quadrature of the continuous one, so:
    the multipliers of the collocation rows (h·f − Σ C_rj X_r = 0 at τ_j) are B_j × costate ×
    state scale and those of the continuity rows costate × state scale: independent of h,
    interpolated as they are. A point constraint c(X_k, U_k) ≤ 0 (the path rows at the end and
    the collocation points, the actuator rates, the bounds of every variable) carries a share
    h × ν(s) of a multiplier density ν: interpolated and scaled by h_new / h_old, which keeps
    each kind's total along the lap. The rows of track points narrower than the car get 0.
    Measured against the fine optimum's own (``benchmarks/multiplier_mapping.py``): per kind
    the costate of v, n, ξ and the power and force-bound totals agree within a few per cent;
    friction and load transfer are shared differently between the end row and the collocation
    rows (their sums within ~15 % on the hairpin), and the fast yaw states' costate and the
    track-limit multipliers at the apexes are not reproduced point by point (docs/seeds.md)."""
    a, meta = stored.arrays, stored.meta
    n_old, n_new = int(meta["intervals"]), tr.grid.n
    ratio = tr.grid.h_m / float(meta["step_m"])
    lam_x = _resample(np.asarray(a["lam_x"], float).reshape(n_old, -1) / np.asarray(a["column_scales"], float),
                      column_offsets(tr), n_old, n_new) * column_scales(tr) * ratio
    rows = rows_per_interval(tr)
    lam_g = _resample(np.asarray(a["lam_g"], float)[:n_old * rows].reshape(n_old, rows), row_offsets(tr), n_old, n_new)
    lam_g[:, ~costate_rows(tr)] *= ratio
    tail = np.zeros(len(tr.lbg) - n_new * rows)
    return lam_x.ravel(), np.concatenate([lam_g.ravel(), tail])


def warm_point(stored: StoredSolution, tr) -> WarmPoint:
    """The stored solution mapped onto ``tr`` (another step, another vehicle), inside its bounds;
    across grids with multipliers only with ``regrid_multipliers`` (:func:`regrid_multipliers`)."""
    a, meta = stored.arrays, stored.meta
    n_old, n_new, block = int(meta["intervals"]), tr.grid.n, tr.BLOCK
    old_scale, new_scale = np.asarray(a["column_scales"], float), column_scales(tr)
    offsets = column_offsets(tr)
    z = _resample(np.asarray(a["w"], float).reshape(n_old, block) * old_scale, offsets, n_old, n_new)
    w = np.clip((z / new_scale).ravel(), tr.lbx, tr.ubx)
    if n_old != n_new:
        lam_x, lam_g = regrid_multipliers(stored, tr) if tr.cfg.regrid_multipliers else (None, None)
        return WarmPoint(w=w, lam_x=lam_x, lam_g=lam_g, regridded=True)
    lam_x = (np.asarray(a["lam_x"], float).reshape(n_old, block) / old_scale * new_scale).ravel()
    rows = rows_per_interval(tr)
    lam_g_old = np.asarray(a["lam_g"], float)
    tail = np.zeros(len(tr.lbg) - n_new * rows)
    if len(tail) == len(lam_g_old) - n_old * rows and np.array_equal(a.get("narrow_idx", np.zeros(0)), tr.narrow_idx):
        tail = lam_g_old[n_old * rows:]
    return WarmPoint(w=w, lam_x=lam_x, lam_g=np.concatenate([lam_g_old[:n_old * rows], tail]))


WARM_STARTS = ((NEAR_SOLUTION, 1e-9), (NEARBY, 1e-7), (FAR, 1e-3))
"""(largest θ₀, μ₀ = pushes) of IPOPT's warm start: measured on the builtin hairpin (docs/seeds.md)."""
REGRID_MU = 1e-4
"""μ₀ = pushes of IPOPT's warm start from a solution of another grid with its multipliers:
measured 1e-5–1e-2 on the hairpin 12 → 6 m (30 iterations at 1e-4, 36 at 1e-3) and 3e-5–1e-3
on Spielberg 12 → 3 m (43–52 fine iterations for 3e-5–3e-4, 239 at 1e-3; docs/seeds.md)."""
REGRID_FAR = 2.0
"""θ₀ up to which a point mapped from another grid keeps its multipliers. Above it the coarse
grid did not resolve the fine optimum (the hairpin 30 → 15 m: θ₀ = 4.5, and the multipliers
held IPOPT in another local optimum, 0.34 s slower; 24 → 12 m: θ₀ = 3.1, no iteration saved):
its primal values only, as without ``regrid_multipliers``."""


def warm_start(violation: float, has_multipliers: bool, user_ipopt: dict, regridded: bool = False) -> dict | None:
    """IPOPT's start for a mapped solution of this scaled violation θ₀ (None: primal only, the
    full seed's rule decides); ``regridded``: mapped from another grid. Options given as
    ``ipopt.*`` win."""
    if regridded:
        small = REGRID_MU if violation <= REGRID_FAR else None
    else:
        small = next((mu for limit, mu in WARM_STARTS if violation <= limit), None)
    if not has_multipliers or small is None:
        return None
    pushes = ("warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
              "warm_start_slack_bound_frac", "warm_start_mult_bound_push")
    return {"warm_start_init_point": "yes", "mu_init": small, **{p: small for p in pushes}, **user_ipopt}
