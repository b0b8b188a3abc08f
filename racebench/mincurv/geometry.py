"""The closed chord-length cubic spline through a line's points: curvature, cost, bounds."""

from __future__ import annotations


from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import CubicSpline

from racebench.errors import InputError
from racebench.track import Track

@dataclass(frozen=True)
class Linearization:
    """The closed chord-length cubic spline through a line's points, at its knots."""

    h_m: np.ndarray
    """Knot spacing: chord from point i to i+1 (closing chord last)."""
    kappa_radpm: np.ndarray
    """Curvature of the spline at the knots."""
    qx: np.ndarray
    """∂κ/∂M^x with the first derivatives frozen: −y'/|p'|³."""
    qy: np.ndarray
    """∂κ/∂M^y with the first derivatives frozen: x'/|p'|³."""
    p_m: np.ndarray | None = None
    """The points (N, 2)."""
    m_1pm: np.ndarray | None = None
    """Second derivatives M at the knots (N, 2), 1/m."""
    d1: np.ndarray | None = None
    """First derivatives p' at the knots (N, 2), unit-free (≈ unit tangents)."""
    kappa_mid_radpm: np.ndarray | None = None
    """Curvature of the spline at the middle of each segment (i to i+1)."""


# ---------------------------------------------------------------------- geometry
def closed_spline(points_xy: np.ndarray) -> tuple[CubicSpline, np.ndarray]:
    """Periodic cubic spline through closed points (N, 2) with chord-length knots; and the knots."""
    chords = np.linalg.norm(np.roll(points_xy, -1, axis=0) - points_xy, axis=1)
    if np.any(chords <= 1e-9):
        raise InputError("two consecutive line points coincide: the spline has no tangent there")
    knots = np.concatenate([[0.0], np.cumsum(chords)])
    closed = np.vstack([points_xy, points_xy[:1]])
    return CubicSpline(knots, closed, bc_type="periodic"), knots


def linearize(points_xy: np.ndarray) -> Linearization:
    """Curvature and its frozen-tangent derivatives at the knots of the closed spline."""
    spline, knots = closed_spline(points_xy)
    t = knots[:-1]
    d1, d2 = spline(t, 1), spline(t, 2)
    speed3 = np.hypot(d1[:, 0], d1[:, 1]) ** 3
    qx, qy = -d1[:, 1] / speed3, d1[:, 0] / speed3
    kappa = qx * d2[:, 0] + qy * d2[:, 1]
    p = np.asarray(points_xy, float)
    h = np.diff(knots)
    d1m, d2m = _midpoint_derivatives(p, d2, h)
    kappa_mid = (d1m[:, 0] * d2m[:, 1] - d1m[:, 1] * d2m[:, 0]) / np.hypot(d1m[:, 0], d1m[:, 1]) ** 3
    return Linearization(h_m=h, kappa_radpm=kappa, qx=qx, qy=qy, p_m=p, m_1pm=d2, d1=d1,
                         kappa_mid_radpm=kappa_mid)


def _midpoint_derivatives(p, m, h):
    """p' and p'' of the cubic spline halfway along each segment, from the points and M."""
    m_nxt = np.roll(m, -1, axis=0)
    d1 = (np.roll(p, -1, axis=0) - p) / h[:, None] - h[:, None] * (m_nxt - m) / 24.0
    return d1, 0.5 * (m + m_nxt)


def simpson_weights(h_m: np.ndarray, weighted: bool) -> tuple[np.ndarray, np.ndarray]:
    """Weights of κ² at the knots and at the segment midpoints in the objective.

    Simpson's rule on each segment: ∫κ²ds ≈ Σ h_i (κ_i² + 4κ_{i+½}² + κ_{i+1}²)/6 (``weighted``);
    unweighted, the same rule per unit segment length, so Σκ² of a line whose curvature does
    not vary along a segment is the plain Σ_i κ_i². Sampling the middle of each segment as well
    keeps the optimum from hiding curvature between the knots.
    """
    if weighted:
        return (h_m + np.roll(h_m, 1)) / 6.0, 4.0 * h_m / 6.0
    return np.full_like(h_m, 1.0 / 3.0), np.full_like(h_m, 2.0 / 3.0)


def line_cost(lin: Linearization, weighted: bool = False) -> float:
    """The objective of :func:`min_curvature`: Σκ² over knots and segment midpoints (Simpson)."""
    w_k, w_m = simpson_weights(lin.h_m, weighted)
    return float(np.sum(w_k * lin.kappa_radpm**2) + np.sum(w_m * lin.kappa_mid_radpm**2))


def line_curvature(track: Track, d_m) -> np.ndarray:
    """Curvature of the line d(s) on ``track``'s grid (closed chord-length spline), rad/m."""
    return linearize(_points(track, np.asarray(d_m, float))).kappa_radpm


def curvature_cost(kappa_radpm, h_m=None) -> float:
    """Σ κ_i², or Σ κ_i²·w_i with w_i the mean of the two segments at point i when h is given."""
    k2 = np.asarray(kappa_radpm) ** 2
    return float(np.sum(k2 if h_m is None else k2 * _weights(np.asarray(h_m))))


def spline_system(h_m: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """The cyclic tridiagonal matrices T, D of the closed cubic spline: T M = D y."""
    n = len(h_m)
    h_prev = np.roll(h_m, 1)
    idx = np.arange(n)
    rows = np.concatenate([idx, idx, idx])
    cols = np.concatenate([(idx - 1) % n, idx, (idx + 1) % n])
    t_data = np.concatenate([h_prev / 6.0, (h_prev + h_m) / 3.0, h_m / 6.0])
    d_data = np.concatenate([1.0 / h_prev, -1.0 / h_prev - 1.0 / h_m, 1.0 / h_m])
    return (sp.csc_matrix((t_data, (rows, cols)), shape=(n, n)),
            sp.csc_matrix((d_data, (rows, cols)), shape=(n, n)))


def offset_bounds(track: Track, width_m: float, margin_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """lb, ub of α: the vehicle's centre stays width/2 + margin inside both borders.

    Raises :class:`InputError` naming the track and the first s where lb > ub.
    """
    if not np.isfinite(width_m) or width_m < 0:
        raise InputError(f"track {track.name}: vehicle width must be ≥ 0 m (got {width_m})")
    if not np.isfinite(margin_m) or margin_m < 0:
        raise InputError(f"track {track.name}: margin_m must be ≥ 0 m (got {margin_m})")
    track.check_fits(width_m, margin_m)
    half = 0.5 * width_m + margin_m
    return -track.w_right_m + half, track.w_left_m - half


def frame_bounds(track: Track, lb, ub, min_spacing_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """lb, ub tightened so that 1 − α·κ_ref ≥ ρ: the line never reaches the reference line's
    centre of curvature, where neighbouring normals cross and d(s) cannot describe a line.

    The line's point spacing is (1 − α·κ_ref) times the reference's, so ρ is the smallest
    spacing ratio allowed. Raises :class:`InputError` naming the track and the first s where
    the tightened bounds leave no room.
    """
    rho = float(min_spacing_ratio)
    if not (0.0 <= rho < 1.0):
        raise InputError(f"track {track.name}: min_spacing_ratio must be in [0, 1) (got {rho})")
    k = track.kappa_radpm
    with np.errstate(divide="ignore"):
        reach = (1.0 - rho) / np.abs(k)  # distance to the centre of curvature, scaled
    ub = np.where(k > 0, np.minimum(ub, reach), ub)
    lb = np.where(k < 0, np.maximum(lb, -reach), lb)
    bad = np.flatnonzero(lb > ub)
    if len(bad):
        i = bad[0]
        raise InputError(
            f"track {track.name}: at s = {track.s_m[i]:.1f} m the reference line's curvature "
            f"radius ({1 / abs(k[i]):.2f} m) leaves no room between the limits for a line "
            f"(min_spacing_ratio {rho})")
    return lb, ub


def _points(track: Track, d_m: np.ndarray) -> np.ndarray:
    nrm = track.normal
    return np.column_stack([track.x_m, track.y_m]) + d_m[:, None] * nrm


def _weights(h_m: np.ndarray) -> np.ndarray:
    return 0.5 * (h_m + np.roll(h_m, 1))
