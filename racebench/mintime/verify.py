"""Re-evaluate a solution off the collocation grid: is it really a feasible, consistent lap?

IPOPT only enforces the constraints at the collocation and grid points. Here the solution is
checked on a finer grid (``per_interval`` points per interval):

- states between the points come from each interval's collocation polynomial, the controls
  are the interval's, and γ_y is solved from the quasi-steady load-transfer equation at each
  point; the friction circle, power limit and track limits are evaluated there;
- the dynamics are integrated independently (classic RK4, ``substeps`` per interval) from X_k
  with the interval's control, and the end state is compared with X_{k+1} (relative to the
  variable scales);
- the lap time is integrated on the fine grid, and also recomputed from v(s) along the
  optimized line's own geometry, to compare with the objective.
"""

from __future__ import annotations

import numpy as np

from racebench.mintime.model import NX, evaluate
from racebench.mintime.nlp import NlpSolution, Transcription
from racebench.raceline import Raceline, lap_time_from_speed


def fine_states(tr: Transcription, sol: NlpSolution, per_interval: int) -> tuple[np.ndarray, np.ndarray]:
    """(N·M,) arc length and (N·M, NX) states from the collocation polynomials."""
    col = tr.grid.colloc
    tau = (np.arange(per_interval) + 0.5) / per_interval
    basis = col.basis(tau)  # (M, d+1)
    pts = np.concatenate([sol.x[:, None, :], sol.xc], axis=1)  # (N, d+1, NX)
    x = np.einsum("mr,krx->kmx", basis, pts)
    s = tr.grid.track.s_m[:, None] + tau[None, :] * tr.grid.h_m
    return s.ravel(), x.reshape(-1, NX)


def quasi_steady_controls(tr: Transcription, x: np.ndarray, u: np.ndarray, sweeps: int = 30) -> np.ndarray:
    """The controls with γ_y replaced by the solution of the quasi-steady load-transfer equation
    at each point (fixed-point iteration γ ← γ + residual; the map is a contraction)."""
    u = u.copy()
    for _ in range(sweeps):
        _p, _k, load, _a = evaluate(tr.model.path, x, u)
        u[:, 3] += load[:, 0]
    return u


def rk4_defect(tr: Transcription, sol: NlpSolution, substeps: int = 20) -> np.ndarray:
    """Max over intervals of |RK4(X_k, U_k) − X_{k+1}| / scale, per state."""
    trk, h = tr.grid.track, tr.grid.h_m
    n = tr.grid.n
    x = sol.x.copy()
    ds = h / substeps
    f = tr.model.dynamics.map(n)
    u_t = sol.u.T

    def rhs(xs, s):
        kap = trk.interp(trk.kappa_radpm, s)[None, :]
        out = f(xs.T, u_t, kap)[0]
        return np.asarray(out).T

    s = trk.s_m.copy()
    for _ in range(substeps):
        k1 = rhs(x, s)
        k2 = rhs(x + 0.5 * ds * k1, s + 0.5 * ds)
        k3 = rhs(x + 0.5 * ds * k2, s + 0.5 * ds)
        k4 = rhs(x + ds * k3, s + ds)
        x = x + ds / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        s = s + ds
    target = np.roll(sol.x, -1, axis=0)
    return np.max(np.abs(x - target), axis=0) / tr.scales.x


def verify_solution(tr: Transcription, sol: NlpSolution, line: Raceline, per_interval: int = 10) -> dict[str, float]:
    """Constraint violations and lap-time consistency on a finer grid (metrics for the results)."""
    veh, trk = tr.vehicle, tr.grid.track
    s, x = fine_states(tr, sol, per_interval)
    u = quasi_steady_controls(tr, x, np.repeat(sol.u, per_interval, axis=0))
    power, kamm, load, _acc = evaluate(tr.model.path, x, u)
    _dx, sf = evaluate(tr.model.dynamics, x, u, trk.interp(trk.kappa_radpm, s)[:, None])
    n_hi = trk.interp(trk.w_left_m, s) - 0.5 * veh.optimization_width_m
    n_lo = -trk.interp(trk.w_right_m, s) + 0.5 * veh.optimization_width_m
    track_violation = np.maximum(x[:, 3] - n_hi, n_lo - x[:, 3])
    defect = rk4_defect(tr, sol)
    lap_fine = float(np.sum(sf) * tr.grid.h_m / per_interval)  # midpoint rule on the fine grid
    return {
        "verify_kamm_max": float(np.max(kamm)),
        "verify_kamm_p99": float(np.quantile(np.max(kamm, axis=1), 0.99)),
        "verify_power_max_ratio": float(np.max(power) / veh.power_max_w),
        "verify_track_violation_m": float(max(np.max(track_violation), 0.0)),
        "verify_speed_min_mps": float(np.min(x[:, 0])),
        "verify_defect_max": float(np.max(defect)),
        "verify_lap_time_s": lap_fine,
        "line_lap_time_s": lap_time_from_speed(line.ds_m, line.v_mps),
    }
