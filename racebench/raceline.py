"""A raceline: a track plus a lateral offset d(s) on its grid, with derived geometry and speed."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from racebench.track import Track

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline


@dataclass(frozen=True, eq=False)
class Raceline:
    """d(s) on ``track.s_m`` (left positive) and, once a solver has run, v(s), a(s), lap time."""

    track: Track
    d_m: np.ndarray
    v_mps: np.ndarray | None = None
    ax_mps2: np.ndarray | None = None
    lap_time_s: float | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    """Further per-grid-point arrays a solver wants to keep (controls, slip angle, ...)."""
    info: dict[str, str | float] = field(default_factory=dict)
    """What made the line (a checkpoint, a variant, ...): recorded in the run's row as ``seed_*``."""

    def __post_init__(self):
        d = np.asarray(self.d_m, float)
        if d.shape != self.track.s_m.shape:
            raise ValueError(f"d_m has shape {d.shape}, the track grid {self.track.s_m.shape}")
        object.__setattr__(self, "d_m", d)

    @property
    def s_m(self) -> np.ndarray:
        return self.track.s_m

    @cached_property
    def xy(self) -> np.ndarray:
        x, y = self.track.to_cartesian(self.track.s_m, self.d_m)
        return np.column_stack([x, y])

    @property
    def x_m(self) -> np.ndarray:
        return self.xy[:, 0]

    @property
    def y_m(self) -> np.ndarray:
        return self.xy[:, 1]

    @cached_property
    def _spline(self) -> CubicSpline:
        from scipy.interpolate import CubicSpline

        t = self.track
        pts = np.vstack([self.xy, self.xy[:1]])
        return CubicSpline(np.append(t.s_m, t.length_m), pts, bc_type="periodic")

    @cached_property
    def heading_rad(self) -> np.ndarray:
        d1 = self._spline(self.track.s_m, 1)
        return np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))

    @cached_property
    def kappa_radpm(self) -> np.ndarray:
        """Curvature of the line itself (not of the reference line)."""
        d1, d2 = self._spline(self.track.s_m, 1), self._spline(self.track.s_m, 2)
        return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3

    @cached_property
    def ds_m(self) -> np.ndarray:
        """Length of the line between grid point i and i+1 (closing segment last)."""
        nxt = np.roll(self.xy, -1, axis=0)
        return np.linalg.norm(nxt - self.xy, axis=1)

    @cached_property
    def s_line_m(self) -> np.ndarray:
        """Arc length along the line itself, starting at 0."""
        return np.concatenate([[0.0], np.cumsum(self.ds_m[:-1])])

    @property
    def length_m(self) -> float:
        return float(self.ds_m.sum())

    def with_speed(self, v_mps, ax_mps2=None, lap_time_s=None, **extra) -> "Raceline":
        """A copy with a speed profile; the lap time is integrated from v(s) if not given."""
        v = np.asarray(v_mps, float)
        if lap_time_s is None:
            lap_time_s = lap_time_from_speed(self.ds_m, v)
        return replace(self, v_mps=v, ax_mps2=None if ax_mps2 is None else np.asarray(ax_mps2, float),
                       lap_time_s=float(lap_time_s), extra={**self.extra, **extra})

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything on the grid, by column name (the results' line-file columns)."""
        out = {
            "s_m": self.track.s_m, "x_m": self.x_m, "y_m": self.y_m, "d_m": self.d_m,
            "psi_rad": self.heading_rad, "kappa_radpm": self.kappa_radpm,
        }
        if self.v_mps is not None:
            out["vx_mps"] = self.v_mps
        if self.ax_mps2 is not None:
            out["ax_mps2"] = self.ax_mps2
        out.update(self.extra)
        return out


def lap_time_from_speed(ds_m: np.ndarray, v_mps: np.ndarray) -> float:
    """Σ ds_i / mean(v_i, v_{i+1}) around the closed lap; inf where the car stands still (a lap
    the runner records as failed, with the reason)."""
    v_next = np.roll(v_mps, -1)
    with np.errstate(divide="ignore"):
        return float(np.sum(2.0 * ds_m / (v_mps + v_next)))
