"""The last step of the expert line: smooth d(s), then move it into the corridor gently.

Raw position fixes are 10–25 m apart, so wiggles shorter than a few tens of metres are
sampling artefacts, yet they dominate the line's curvature and with it any speed profile. Two
quadratic programs (cvxpy, Clarabel), both of the form::

    min  Σ wᵢ (xᵢ − tᵢ)² h  +  λ Σ ((D₂ x)ᵢ)² h      s.t.  lower ≤ x ≤ upper

(D₂ the periodic second difference over h², λ = (cutoff/2π)⁴, which halves a wave of length
``cutoff`` and keeps longer ones):

1. :func:`smooth_line`: x = d, t = the averaged line, cutoff ``CUTOFF_M`` (40 m). Bridged parts
   (a layout change, no data) have weight 0, so the smoothness term alone fills them.
2. :func:`fit_into_corridor`: x = a displacement e of the smoothed line, t = 0, cutoff
   ``DISPLACEMENT_CUTOFF_M`` (150 m), bounds = the borders minus the line. Where the expert ran
   over a kerb beyond the reference's border, the line is shifted inside over a long stretch
   instead of being clipped, so its curvature barely changes (clipping made the QSS lap time
   on the expert line 5–8 % slower on such circuits, see docs/dataset.md).

On the inside of corners tighter than the corridor is wide (1 − d·κ → 0, where the Frenet frame
folds), both keep |d| ≤ (1 − ``min_fold``)/|κ|.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from racebench.errors import RacebenchError
from racebench.track import Track

CUTOFF_M = 40.0
DISPLACEMENT_CUTOFF_M = 150.0
MIN_FOLD = 0.3


def periodic_second_difference(n: int, step_m: float) -> sp.csr_matrix:
    """D₂: (x_{i−1} − 2x_i + x_{i+1}) / step² on a closed lap of ``n`` points (sparse, periodic)."""
    idx = np.arange(n)
    return sp.csr_matrix((np.r_[np.ones(n), -2.0 * np.ones(n), np.ones(n)] / step_m ** 2,
                          (np.r_[idx, idx, idx], np.r_[(idx - 1) % n, idx, (idx + 1) % n])), shape=(n, n))


def fold_limits(track: Track, min_fold: float = MIN_FOLD) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of d where the Frenet frame stays valid: 1 − d·κ ≥ ``min_fold``."""
    k = track.kappa_radpm
    with np.errstate(divide="ignore"):
        fold = np.where(np.abs(k) > 1e-9, (1.0 - min_fold) / np.abs(k), np.inf)
    return np.where(k < 0, -fold, -np.inf), np.where(k > 0, fold, np.inf)


def corridor_bounds(track: Track, margin_m: float = 0.0, min_fold: float = MIN_FOLD) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of d on the grid: the borders (minus a margin) and the fold limit."""
    f_lo, f_hi = fold_limits(track, min_fold)
    upper = np.minimum(track.w_left_m, f_hi) - margin_m
    lower = np.maximum(-track.w_right_m, f_lo) + margin_m
    if np.any(lower > upper):
        i = int(np.argmax(lower > upper))
        raise RacebenchError(f"track {track.name}: corridor empty at s = {track.s_m[i]:.1f} m "
                             f"(margin {margin_m} m)")
    return lower, upper


def smooth_line(track: Track, d_m: np.ndarray, weight: np.ndarray, *, cutoff_m: float = CUTOFF_M,
                min_fold: float = MIN_FOLD) -> np.ndarray:
    """Stage 1: ``d_m`` with waves shorter than ``cutoff_m`` damped (NaN allowed where weight is 0)."""
    w = np.where(np.isfinite(d_m), np.asarray(weight, float), 0.0)
    lower, upper = fold_limits(track, min_fold)
    return _penalized_fit(track, np.nan_to_num(np.asarray(d_m, float)), w, cutoff_m, lower, upper)


def fit_into_corridor(track: Track, d_m: np.ndarray, *, cutoff_m: float = DISPLACEMENT_CUTOFF_M,
                      margin_m: float = 0.0, min_fold: float = MIN_FOLD) -> np.ndarray:
    """Stage 2: ``d_m`` plus the smallest smooth displacement that puts it inside the corridor
    (``cutoff_m`` = 0: plain clipping, for comparison)."""
    lower, upper = corridor_bounds(track, margin_m, min_fold)
    d = np.asarray(d_m, float)
    if cutoff_m == 0 or np.all((d >= lower) & (d <= upper)):
        return np.clip(d, lower, upper)
    e = _penalized_fit(track, np.zeros_like(d), np.ones_like(d), cutoff_m, lower - d, upper - d)
    return np.clip(d + e, lower, upper)


def smooth_in_corridor(track: Track, d_m: np.ndarray, weight: np.ndarray, *, cutoff_m: float = CUTOFF_M,
                       displacement_cutoff_m: float = DISPLACEMENT_CUTOFF_M, margin_m: float = 0.0,
                       min_fold: float = MIN_FOLD) -> np.ndarray:
    """Both stages: the expert line as stored in the dataset."""
    smooth = smooth_line(track, d_m, weight, cutoff_m=cutoff_m, min_fold=min_fold)
    return fit_into_corridor(track, smooth, cutoff_m=displacement_cutoff_m, margin_m=margin_m,
                             min_fold=min_fold)


def _penalized_fit(track: Track, target: np.ndarray, weight: np.ndarray, cutoff_m: float,
                   lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    import cvxpy as cp

    if not cutoff_m > 0:
        raise RacebenchError(f"smoothing cutoff must be > 0 m (got {cutoff_m})")
    n, h = track.n_points, track.step_m
    lam = (cutoff_m / (2 * np.pi)) ** 4
    d2 = periodic_second_difference(n, h)
    x = cp.Variable(n)
    objective = h * cp.sum_squares(cp.multiply(np.sqrt(weight), x - target)) + lam * h * cp.sum_squares(d2 @ x)
    constraints = []
    lo_ok, hi_ok = np.isfinite(lower), np.isfinite(upper)
    if lo_ok.any():
        constraints.append(x[np.flatnonzero(lo_ok)] >= lower[lo_ok])
    if hi_ok.any():
        constraints.append(x[np.flatnonzero(hi_ok)] <= upper[hi_ok])
    problem = cp.Problem(cp.Minimize(objective), constraints)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise RacebenchError(f"track {track.name}: smoothing the expert line failed ({exc})") from None
    if problem.status not in ("optimal", "optimal_inaccurate") or x.value is None:
        raise RacebenchError(f"track {track.name}: smoothing the expert line failed (Clarabel: {problem.status})")
    return np.asarray(x.value)
