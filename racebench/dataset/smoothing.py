"""The last step of the expert line: the smoothest d(s) inside the corridor close to the mean.

Raw position fixes are 10–25 m apart, so wiggles shorter than a few tens of metres are
sampling artefacts, yet they dominate the line's curvature and with it any speed profile.
The averaged d(s) is therefore smoothed by a quadratic program (cvxpy, Clarabel)::

    min  Σ wᵢ (dᵢ − mᵢ)² h  +  λ Σ ((D₂ d)ᵢ)² h      s.t.  −w_right + margin ≤ d ≤ w_left − margin

with D₂ the periodic second difference (1/h²) and λ = (cutoff/2π)⁴, which halves a wave of
length ``cutoff_m`` and keeps longer ones. Bridged parts (a layout change, no data) have
weight 0, so the smoothness term alone fills them. On the inside of corners tighter than the
corridor is wide (1 − d·κ → 0, where the Frenet frame folds), d is also kept to
|d| ≤ (1 − ``min_fold``)/|κ|.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from racebench.errors import RacebenchError
from racebench.track import Track

CUTOFF_M = 40.0
MIN_FOLD = 0.3


def corridor_bounds(track: Track, margin_m: float = 0.0, min_fold: float = MIN_FOLD) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of d on the grid: the borders, and the fold limit in tight corners."""
    k = track.kappa_radpm
    with np.errstate(divide="ignore"):
        fold = np.where(np.abs(k) > 1e-9, (1.0 - min_fold) / np.abs(k), np.inf)
    upper = np.where(k > 0, np.minimum(track.w_left_m, fold), track.w_left_m) - margin_m
    lower = -np.where(k < 0, np.minimum(track.w_right_m, fold), track.w_right_m) + margin_m
    if np.any(lower > upper):
        i = int(np.argmax(lower > upper))
        raise RacebenchError(f"track {track.name}: corridor empty at s = {track.s_m[i]:.1f} m "
                             f"(margin {margin_m} m)")
    return lower, upper


def smooth_in_corridor(track: Track, d_m: np.ndarray, weight: np.ndarray, *, cutoff_m: float = CUTOFF_M,
                       margin_m: float = 0.0, min_fold: float = MIN_FOLD) -> np.ndarray:
    """The corridor-constrained smoothing of ``d_m`` (NaN allowed where ``weight`` is 0)."""
    import cvxpy as cp

    n, h = track.n_points, track.step_m
    w = np.where(np.isfinite(d_m), np.asarray(weight, float), 0.0)
    m = np.nan_to_num(np.asarray(d_m, float))
    lam = (cutoff_m / (2 * np.pi)) ** 4
    idx = np.arange(n)
    rows = np.r_[idx, idx, idx]
    cols = np.r_[(idx - 1) % n, idx, (idx + 1) % n]
    vals = np.r_[np.ones(n), -2.0 * np.ones(n), np.ones(n)] / h ** 2
    d2 = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    lower, upper = corridor_bounds(track, margin_m, min_fold)
    d = cp.Variable(n)
    objective = h * cp.sum_squares(cp.multiply(np.sqrt(w), d - m)) + lam * h * cp.sum_squares(d2 @ d)
    problem = cp.Problem(cp.Minimize(objective), [d >= lower, d <= upper])
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise RacebenchError(f"track {track.name}: smoothing the expert line failed ({exc})") from None
    if problem.status not in ("optimal", "optimal_inaccurate") or d.value is None:
        raise RacebenchError(f"track {track.name}: smoothing the expert line failed (Clarabel: {problem.status})")
    return np.clip(np.asarray(d.value), lower, upper)
