"""Registration: the similarity transform that puts telemetry onto a track's reference line.

``p_track = σ·R(θ)·p_source + t``. Two losses, both over all points of all laps:

- ``centerline``: mean distance from each point to the reference line c(s) (robust soft-L1),
  found coarse-to-fine: a grid over θ (each grid angle polished by a few trimmed ICP steps),
  then ``scipy.optimize.least_squares`` over (θ, t, log σ). Distances come from a KD-tree over a
  dense sampling of c(s). An expert line is not the centre line, so this loss pulls it inward.
- ``corridor``: only the part of each point's offset beyond the border counts (points inside
  the drivable corridor cost nothing), started from the centerline solution and held there by a
  tiny regularization so directions the corridor does not constrain stay put.

:func:`evaluate` reports, for any transform, the mean distance to c(s), the border residual
(mean distance outside the corridor) and the share of points outside.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from racebench.dataset.choices import SCALE_MODES
from racebench.errors import InputError
from racebench.track import Track

SAMPLE_STEP_M = 0.5
TRIM_M = 5.0
"""Points farther than this outside the corridor are left out of the fit (layout changes, pit lane)."""


@dataclass(frozen=True)
class Transform:
    """``p_track = scale·R(theta)·p_source + (tx, ty)``; ``scale`` is metres per source unit."""

    theta_rad: float
    tx_m: float
    ty_m: float
    scale: float

    def apply(self, xy: np.ndarray) -> np.ndarray:
        c, s = np.cos(self.theta_rad), np.sin(self.theta_rad)
        rot = np.array([[c, -s], [s, c]])
        return self.scale * (np.asarray(xy, float) @ rot.T) + [self.tx_m, self.ty_m]

    def as_dict(self) -> dict:
        return {**asdict(self), "theta_deg": float(np.rad2deg(self.theta_rad))}


@dataclass
class Registration:
    """A transform and how well it fits (all in metres)."""

    transform: Transform
    loss: str
    residual_m: float
    """Mean distance of the registered points to the reference line."""
    border_residual_m: float
    """Mean distance of the registered points outside the corridor (0 for a point inside)."""
    share_outside: float
    lap_residual_m: dict[int, float]
    """Mean distance to the reference line, per lap."""
    share_trimmed: float = 0.0
    """Share of points more than ``TRIM_M`` outside the corridor (left out of the fit)."""

    def summary(self) -> dict:
        return {"loss": self.loss, "transform": self.transform.as_dict(), "residual_m": self.residual_m,
                "border_residual_m": self.border_residual_m, "share_outside": self.share_outside,
                "share_trimmed": self.share_trimmed,
                "lap_residual_m": {str(k): v for k, v in self.lap_residual_m.items()}}


class ReferenceLine:
    """A dense sampling of a track's reference line with normals, widths and a KD-tree."""

    def __init__(self, track: Track, step_m: float = SAMPLE_STEP_M):
        n = max(int(np.ceil(track.length_m / step_m)), 64)
        self.s = np.arange(n) * (track.length_m / n)
        x, y = track.position(self.s)
        self.points = np.column_stack([x, y])
        t = track.tangent(self.s)
        self.normal = np.column_stack([-t[:, 1], t[:, 0]])
        self.w_left = track.interp(track.w_left_m, self.s)
        self.w_right = track.interp(track.w_right_m, self.s)
        self.tree = cKDTree(self.points)
        seg = np.diff(np.vstack([self.points, self.points[:1]]), axis=0)
        self.centroid = (0.5 * (self.points + np.roll(self.points, -1, axis=0)) *
                         np.hypot(*seg.T)[:, None]).sum(0) / np.hypot(*seg.T).sum()
        self.length_m = track.length_m

    def nearest(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance to the line and index of the nearest sample for each point."""
        dist, idx = self.tree.query(pts)
        return dist, idx

    def outside(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance beyond the border, 0 inside; signed offset d) for each point."""
        _, idx = self.tree.query(pts)
        d = np.einsum("ij,ij->i", pts - self.points[idx], self.normal[idx])
        w = np.where(d >= 0, self.w_left[idx], self.w_right[idx])
        return np.maximum(np.abs(d) - w, 0.0), d


def evaluate(ref: ReferenceLine, laps: dict[int, np.ndarray], transform: Transform, loss: str,
             trim_m: float = np.inf) -> Registration:
    """Residuals of a transform over laps (source-unit points, one array per lap)."""
    per_lap, all_dist, all_out = {}, [], []
    for lap, pts in laps.items():
        p = transform.apply(pts)
        dist, _ = ref.nearest(p)
        out, _ = ref.outside(p)
        per_lap[lap] = float(dist.mean())
        all_dist.append(dist)
        all_out.append(out)
    dist, out = np.concatenate(all_dist), np.concatenate(all_out)
    return Registration(transform=transform, loss=loss, residual_m=float(dist.mean()),
                        border_residual_m=float(out.mean()), share_outside=float((out > 0).mean()),
                        lap_residual_m=per_lap, share_trimmed=float((out > trim_m).mean()))


def register(ref: ReferenceLine, laps: dict[int, np.ndarray], *, units_m: float | None,
             scale: str = "free", theta_step_deg: float = 5.0, trim_m: float = TRIM_M) -> Registration:
    """Centerline-loss registration, coarse (grid over θ) to fine (least squares).

    Points more than ``trim_m`` outside the corridor after a fit (parts of the circuit whose
    layout differs from the reference, pit lane) are left out of the next fit.
    """
    if scale not in SCALE_MODES:
        raise InputError(f"scale must be one of {', '.join(SCALE_MODES)} (got '{scale}')")
    if scale == "fixed" and not units_m:
        raise InputError("scale=fixed needs the source's units (metres per unit); use scale=free")
    pts = np.vstack(list(laps.values()))
    center = _path_centroid(laps)
    sigma0 = units_m or _length_ratio(ref, laps)
    theta0, shift0 = _coarse(ref, pts, center, sigma0, theta_step_deg)
    x0 = np.array([theta0, shift0[0], shift0[1], 0.0])

    def resid(v, p):
        return ref.nearest(_unpack(v, sigma0, center).apply(p))[0]

    v = _trimmed_fit(ref, pts, x0, sigma0, center, scale == "free", trim_m,
                     lambda v, p: resid(v, p), dict(loss="soft_l1", f_scale=5.0))
    return evaluate(ref, laps, _unpack(v, sigma0, center), "centerline", trim_m)


def register_corridor(ref: ReferenceLine, laps: dict[int, np.ndarray], start: Transform, *,
                      scale: str = "free", trim_m: float = TRIM_M) -> Registration:
    """Corridor-loss refinement from ``start``: only points outside the borders are penalized.

    A tiny pull towards ``start`` keeps directions the corridor does not constrain in place;
    points beyond ``trim_m`` outside are left out as in :func:`register`.
    """
    pts = np.vstack(list(laps.values()))
    center = _path_centroid(laps)
    shift0 = start.apply(center[None, :])[0]
    x0 = np.array([start.theta_rad, shift0[0], shift0[1], 0.0])
    reg_w = np.sqrt(REG_W * len(pts))

    def resid(v, p):
        out, _ = ref.outside(_unpack(v, start.scale, center).apply(p))
        return np.r_[out, reg_w * (v - x0) / X_SCALE]

    v = _trimmed_fit(ref, pts, x0, start.scale, center, scale == "free", trim_m, resid,
                     dict(loss="soft_l1", f_scale=0.5))
    return evaluate(ref, laps, _unpack(v, start.scale, center), "corridor", trim_m)


REG_W = 1e-6
X_SCALE = np.array([1e-3, 1.0, 1.0, 1e-3])
"""Typical sizes of (θ [rad], shift x [m], shift y [m], log σ) for the least-squares solver."""


def _unpack(v, sigma0: float, center: np.ndarray) -> Transform:
    return _transform(v[0], v[1:3], sigma0 * np.exp(v[3]), center)


def _trimmed_fit(ref, pts, x0, sigma0, center, free, trim_m, resid, ls_kwargs) -> np.ndarray:
    """least_squares over (θ, shift, log σ) (log σ held at 0 unless ``free``), refit after
    dropping points more than ``trim_m`` outside the corridor (twice at most)."""
    keep = np.ones(len(pts), bool)
    v = x0.copy()
    for _ in range(3):
        p = pts[keep]
        if free:
            sol = least_squares(lambda u: resid(u, p), v, x_scale=X_SCALE, method="trf", **ls_kwargs)
            v = sol.x
        else:
            sol = least_squares(lambda u: resid(np.r_[u, 0.0], p), v[:3], x_scale=X_SCALE[:3],
                                method="trf", **ls_kwargs)
            v = np.r_[sol.x, 0.0]
        out, _ = ref.outside(_unpack(v, sigma0, center).apply(pts))
        new_keep = out <= trim_m
        if new_keep.mean() < 0.5 or np.array_equal(new_keep, keep):
            break
        keep = new_keep
    return v


def _transform(theta: float, shift: np.ndarray, sigma: float, center: np.ndarray) -> Transform:
    """The transform that rotates/scales about ``center`` (source units) and puts it at ``shift``."""
    c, s = np.cos(theta), np.sin(theta)
    rc = sigma * np.array([c * center[0] - s * center[1], s * center[0] + c * center[1]])
    return Transform(theta_rad=float(np.mod(theta + np.pi, 2 * np.pi) - np.pi),
                     tx_m=float(shift[0] - rc[0]), ty_m=float(shift[1] - rc[1]), scale=float(sigma))


def _path_centroid(laps: dict[int, np.ndarray]) -> np.ndarray:
    """Arc-length-weighted centroid of the laps' paths (independent of the sampling rate)."""
    total, acc = 0.0, np.zeros(2)
    for pts in laps.values():
        seg = np.hypot(*np.diff(pts, axis=0).T)
        mid = 0.5 * (pts[1:] + pts[:-1])
        acc += (mid * seg[:, None]).sum(0)
        total += seg.sum()
    return acc / total


def _length_ratio(ref: ReferenceLine, laps: dict[int, np.ndarray]) -> float:
    """Scale guess when the units are unknown: track length over the median lap path length."""
    lengths = [np.hypot(*np.diff(p, axis=0).T).sum() for p in laps.values()]
    return ref.length_m / float(np.median(lengths))


def _coarse(ref: ReferenceLine, pts: np.ndarray, center: np.ndarray, sigma: float,
            theta_step_deg: float, icp_steps: int = 6, n_sub: int = 1500) -> tuple[float, np.ndarray]:
    """Best (θ, position of ``center``) over a θ grid, each polished by trimmed ICP steps."""
    sub = pts[np.linspace(0, len(pts) - 1, min(n_sub, len(pts))).astype(int)]
    q0 = sigma * (sub - center)
    best = (np.inf, 0.0, ref.centroid)
    for theta in np.deg2rad(np.arange(0.0, 360.0, theta_step_deg)):
        shift = ref.centroid.copy()
        th = theta
        for _ in range(icp_steps):
            c, s = np.cos(th), np.sin(th)
            p = q0 @ np.array([[c, -s], [s, c]]).T + shift
            dist, idx = ref.nearest(p)
            keep = dist <= np.quantile(dist, 0.8)
            a, b = q0[keep], ref.points[idx[keep]]
            am, bm = a.mean(0), b.mean(0)
            a0, b0 = a - am, b - bm
            th = np.arctan2((a0[:, 0] * b0[:, 1] - a0[:, 1] * b0[:, 0]).sum(), (a0 * b0).sum())
            c, s = np.cos(th), np.sin(th)
            shift = bm - np.array([[c, -s], [s, c]]) @ am
        c, s = np.cos(th), np.sin(th)
        dist, _ = ref.nearest(q0 @ np.array([[c, -s], [s, c]]).T + shift)
        score = float(np.mean(np.minimum(dist, 50.0)))
        if score < best[0]:
            best = (score, th, shift)
    return best[1], best[2]
