"""The track model: a closed reference line c(s) on a constant arc-length grid.

A :class:`Track` is built from raw closed centre-line points and border widths. The raw points
are fitted with a periodic smoothing spline, resampled at a constant arc-length step, and the
resampled points define a periodic cubic spline in s. That spline *is* the reference line: the
grid points, heading θ(s), curvature κ(s) = dθ/ds and the Frenet conversions are all exact
evaluations of it, so Cartesian → Frenet → Cartesian round trips are exact to solver precision.

Sign conventions: the normal n(s) = (−sin θ, cos θ) points left; a lateral offset d > 0 is to the
left; ``w_left_m`` and ``w_right_m`` are positive distances to the left and right borders.

Rejected as input (:class:`InputError`, naming the file or track and the row or s): a line that
crosses itself where the two passes are close along it (a kink, a loop), a track whose inner
border lies clearly beyond the reference line's centre of curvature, a border that crosses
itself or the other border between passes far apart along the line (overlapping corridors), and
inputs beyond the size limits of :mod:`racebench.limits`. A crossing of passes far
apart along the line is a grade-separated crossover (a figure-eight, Suzuka): accepted with a
:class:`CrossoverNotice` and listed in :attr:`Track.crossovers`; the Frenet conversions keep a
point on its own pass there (``s_guess_m``, ``path=True``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from racebench import limits
from racebench.errors import InputError, Notice

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline

DEFAULT_STEP_M = 2.0
MIN_RAW_POINTS = 8
MIN_GRID_POINTS = 100
"""A grid coarser than length / this (or than the tightest corner's radius) does not represent the
track: ``bench run`` refuses it (``planning.check_grid``), and its borders are not checked for
overlap (their chords cut across the corridor)."""
FOLD_RATIO = 1.2
"""A track is rejected where its inner half-width exceeds the (smoothed) radius of curvature of
its reference line by more than this factor (:func:`_check_width_vs_curvature`)."""


CROSSOVER_MIN_ANGLE_DEG = 20.0
"""A crossover's two passes must cross at least this steeply (else the ambiguous zone is long)."""


class CrossoverNotice(Notice):
    """A track's reference line crosses itself at a grade-separated crossover (a figure-eight)."""


@dataclass(frozen=True)
class Crossover:
    """Where the reference line passes over (or under) itself: a grade-separated crossing.

    The passes are far apart along the line (:func:`_crossovers`); within ``radius_m`` of the
    crossing point a point can be nearer the other pass than its own, so Frenet conversions
    there follow s (a guess, or continuity along a path) rather than plain nearness.
    """

    s_a_m: float
    """s of the first pass at the crossing."""
    s_b_m: float
    """s of the second pass (> s_a_m)."""
    x_m: float
    y_m: float
    angle_deg: float
    """Between the two passes' directions, in (0, 90]."""
    radius_m: float
    """Around (x, y), the region where both passes' corridors overlap."""

    def describe(self) -> str:
        return (f"crossover at ({self.x_m:.1f}, {self.y_m:.1f}) m: s = {self.s_a_m:.1f} m passes "
                f"s = {self.s_b_m:.1f} m at {self.angle_deg:.0f}°")

    def notice(self, where: str) -> str:
        """The one line a user is told about it (``where``: the track's source or name)."""
        return f"{where}: {self.describe()} (a grade-separated crossover: accepted)"


@dataclass(frozen=True, eq=False)
class Track:
    """A closed track on a constant arc-length grid (all arrays have length N, no repeat)."""

    name: str
    s_m: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    kappa_radpm: np.ndarray
    w_left_m: np.ndarray
    w_right_m: np.ndarray
    length_m: float
    step_m: float
    vehicle: str = "f1"
    source: str = ""
    lines: dict[str, np.ndarray] = field(default_factory=dict)
    """Named lateral offsets d(s) on this grid that come with the track (``gt``, ``tum-raceline``)."""
    meta: dict = field(default_factory=dict)
    crossovers: tuple[Crossover, ...] = ()
    """Grade-separated crossings of the reference line with itself (a figure-eight), by s."""

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_points(
        cls,
        x_m,
        y_m,
        w_right_m,
        w_left_m,
        *,
        name: str,
        step_m: float = DEFAULT_STEP_M,
        smoothing_m: float | None = None,
        vehicle: str = "f1",
        source: str = "",
    ) -> "Track":
        """Fit, smooth and resample raw closed centre-line points (last point not repeated).

        ``smoothing_m`` is the shortest wavelength [m] the smoothing keeps (default: twice the
        median raw point spacing, ~10 m for the TUM database): it removes digitization noise
        from map data while a circle keeps its radius to well under a millimetre.
        """
        from scipy.interpolate import CubicSpline

        where = source or name
        x, y, wr, wl = (np.asarray(a, dtype=float).ravel() for a in (x_m, y_m, w_right_m, w_left_m))
        _validate_raw(x, y, wr, wl, where)
        if not np.isfinite(step_m) or step_m <= 0:
            raise InputError(f"{where}: step_m must be > 0 (got {step_m})")
        # Drop consecutive duplicates: a spline cannot pass through one point twice.
        seg = np.hypot(np.diff(x, append=x[0]), np.diff(y, append=y[0]))
        keep = seg > 1e-6
        x, y, wr, wl = x[keep], y[keep], wr[keep], wl[keep]
        seg = seg[keep]
        if len(x) < MIN_RAW_POINTS:
            raise InputError(f"{where}: needs at least {MIN_RAW_POINTS} distinct points (got {len(x)})")
        closing = seg[-1]
        if closing > 5.0 * np.median(seg[:-1]) and closing > 1e-3:
            raise InputError(
                f"{where}: reference line is not closed: the gap from the last point back to the "
                f"first is {closing:.1f} m, {closing / np.median(seg[:-1]):.0f}× the median spacing"
            )
        if seg.sum() > limits.MAX_TRACK_LENGTH_M:
            raise InputError(f"{where}: the reference line is {seg.sum():,.0f} m long, beyond the limit of "
                             f"{limits.MAX_TRACK_LENGTH_M:,.0f} m (racebench.limits.MAX_TRACK_LENGTH_M; coordinates are in m)")
        _check_self_intersection(x, y, where, min_separation_m=_min_separation(wr, wl))

        # Periodic interpolating spline through the raw points (chord-length parameter u),
        # sampled densely, then smoothed by a periodic penalized least-squares fit (the discrete
        # smoothing spline, Whittaker 1923 / Eilers 2003): (I + λ·DᵀD) z = y with D the cyclic
        # third difference. ``smoothing_m`` is the wavelength below which wiggles are damped.
        spacing = float(np.median(seg))
        u_raw = np.concatenate([[0.0], np.cumsum(seg)])
        raw = CubicSpline(u_raw, np.column_stack([np.append(x, x[0]), np.append(y, y[0])]), bc_type="periodic")
        h = min(1.0, spacing / 4)
        n_dense = int(np.ceil(u_raw[-1] / h))
        u_dense = np.arange(n_dense) * (u_raw[-1] / n_dense)
        wavelength = 2.0 * spacing if smoothing_m is None else smoothing_m
        dense = _periodic_smooth(raw(u_dense), wavelength / (u_raw[-1] / n_dense))
        # Arc length of the smoothed curve, then the constant-step grid.
        u_ext = np.append(u_dense, u_raw[-1])
        fine = CubicSpline(u_ext, np.vstack([dense, dense[:1]]), bc_type="periodic")
        u_quad = np.linspace(0.0, u_raw[-1], 8 * n_dense + 1)
        speed = np.linalg.norm(fine(u_quad, 1), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u_quad))])
        length = float(arc[-1])
        n = _grid_points(length, step_m, where)
        s_grid = np.arange(n) * (length / n)
        u_grid = np.interp(s_grid, arc, u_quad)
        gx, gy = fine(u_grid).T
        w_r = np.interp(u_grid, u_raw, np.append(wr, wr[0]))
        w_l = np.interp(u_grid, u_raw, np.append(wl, wl[0]))
        track = cls.from_grid(
            np.asarray(gx), np.asarray(gy), w_r, w_l, length_m=length, name=name,
            vehicle=vehicle, source=source,
        )
        for c in track.crossovers:
            warnings.warn(c.notice(where), CrossoverNotice, stacklevel=2)
        return track

    @classmethod
    def from_grid(cls, x_m, y_m, w_right_m, w_left_m, *, length_m: float, name: str,
                  vehicle: str = "f1", source: str = "", lines=None, meta=None,
                  check_borders: bool = True) -> "Track":
        """A track whose points already lie on a constant arc-length grid of ``length_m``.

        ``check_borders=False`` leaves out the overlap check of the borders (:func:`_check_borders_apart`),
        for a track resampled from one already checked.
        """
        x, y = np.asarray(x_m, float), np.asarray(y_m, float)
        n = len(x)
        s = np.arange(n) * (length_m / n)
        spl = _periodic_spline(s, x, y, length_m)
        heading, kappa = _heading_curvature(spl, s)
        w_l, w_r = np.asarray(w_left_m, float), np.asarray(w_right_m, float)
        _check_width_vs_curvature(s, kappa, w_l, w_r, float(length_m), source or name)
        crossovers = _crossovers(x, y, s, float(length_m), w_l, w_r, source or name)
        step = float(length_m) / n
        if check_borders and step <= min(float(length_m) / MIN_GRID_POINTS, 1.0 / max(float(np.abs(kappa).max()), 1e-9)):
            _check_borders_apart(x, y, s, heading, float(length_m), w_l, w_r, crossovers, source or name)
        return cls(
            name=name, s_m=s, x_m=x, y_m=y, heading_rad=heading, kappa_radpm=kappa,
            w_left_m=w_l, w_right_m=w_r,
            length_m=float(length_m), step_m=float(length_m / n), vehicle=vehicle, source=source,
            lines=dict(lines or {}), meta=dict(meta or {}), crossovers=crossovers,
        )

    def resampled(self, step_m: float) -> "Track":
        """The same reference line on another arc-length grid (lines are interpolated)."""
        n = _grid_points(self.length_m, step_m, self.source or self.name)
        s = np.arange(n) * (self.length_m / n)
        x, y = self.position(s)
        lines = {k: self.interp(v, s) for k, v in self.lines.items()}
        return Track.from_grid(
            x, y, self.interp(self.w_right_m, s), self.interp(self.w_left_m, s),
            length_m=self.length_m, name=self.name, vehicle=self.vehicle, source=self.source,
            lines=lines, meta=self.meta, check_borders=False,
        )

    # ------------------------------------------------------------------ geometry
    @property
    def n_points(self) -> int:
        return len(self.s_m)

    @property
    def normal(self) -> np.ndarray:
        """Unit left normals, shape (N, 2)."""
        return np.column_stack([-np.sin(self.heading_rad), np.cos(self.heading_rad)])

    @property
    def _spline(self) -> CubicSpline:
        spl = self.__dict__.get("_spl")
        if spl is None:
            spl = _periodic_spline(self.s_m, self.x_m, self.y_m, self.length_m)
            object.__setattr__(self, "_spl", spl)
        return spl

    def wrap(self, s_m) -> np.ndarray:
        """Arc length wrapped into [0, length)."""
        return np.mod(np.asarray(s_m, float), self.length_m)

    def interp(self, values, s_m) -> np.ndarray:
        """Periodic linear interpolation of grid values at arbitrary s."""
        s_ext = np.append(self.s_m, self.length_m)
        v_ext = np.append(values, values[0])
        return np.interp(self.wrap(s_m), s_ext, v_ext)

    def position(self, s_m) -> tuple[np.ndarray, np.ndarray]:
        """Reference-line points c(s)."""
        p = self._spline(self.wrap(s_m))
        return p[..., 0], p[..., 1]

    def tangent(self, s_m) -> np.ndarray:
        """Unit tangents at s, shape (..., 2)."""
        t = self._spline(self.wrap(s_m), 1)
        return t / np.linalg.norm(t, axis=-1, keepdims=True)

    def to_cartesian(self, s_m, d_m) -> tuple[np.ndarray, np.ndarray]:
        """Frenet (s, d) → Cartesian (x, y): c(s) + d·n(s)."""
        s = self.wrap(s_m)
        p = self._spline(s)
        t = self.tangent(s)
        d = np.asarray(d_m, float)
        return p[..., 0] - d * t[..., 1], p[..., 1] + d * t[..., 0]

    def to_frenet(self, x_m, y_m, s_guess_m=None, *, path: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Cartesian (x, y) → Frenet (s, d) by orthogonal projection onto c(s).

        The start comes from the nearest point of a dense sampling (KD-tree), or from
        ``s_guess_m``; Newton iterations on (p − c(s))·c'(s) = 0 then make it exact (they stay
        on the pass of the start). Near a :class:`Crossover` the nearest pass need not be the
        point's own: give ``s_guess_m``, or ``path=True`` when the points are consecutive
        along a curve (a line, a lap): a point in a crossover's zone then takes the pass that
        continues the s of the last point before the zone.
        """
        px, py = np.asarray(x_m, float), np.asarray(y_m, float)
        shape = np.broadcast(px, py).shape
        px, py = np.broadcast_to(px, shape).ravel(), np.broadcast_to(py, shape).ravel()
        if s_guess_m is None:
            s = self._nearest_s(px, py)
            if path and self.crossovers:
                s = self._follow_passes(px, py, s)
        else:
            s = np.broadcast_to(np.asarray(s_guess_m, float), shape).ravel().copy()
        spl = self._spline
        for _ in range(8):
            c, c1, c2 = spl(s), spl(s, 1), spl(s, 2)
            r = np.column_stack([px, py]) - c
            f = np.einsum("ij,ij->i", r, c1)
            df = -np.einsum("ij,ij->i", c1, c1) + np.einsum("ij,ij->i", r, c2)
            step = np.where(np.abs(df) > 1e-12, f / df, 0.0)
            step = np.clip(step, -self.step_m, self.step_m)
            s = self.wrap(s - step)
            if np.max(np.abs(step)) < 1e-10:
                break
        t = self.tangent(s)
        c = spl(s)
        d = (py - c[:, 1]) * t[:, 0] - (px - c[:, 0]) * t[:, 1]
        return s.reshape(shape), d.reshape(shape)

    def offsets_of_line(self, x_m, y_m, sample_m: float = 0.5) -> np.ndarray:
        """d on the grid of a closed curve given by points: where it crosses each normal.

        This is the exact inverse of ``to_cartesian(s_m, d)`` and stays well defined where
        orthogonal projection is not: a line that passes near the centre of curvature of a
        tight hairpin projects onto a tiny s interval, but still crosses every normal once.
        The curve is joined by a periodic cubic spline and split into ``sample_m`` chords.
        """
        from scipy.interpolate import CubicSpline
        from scipy.spatial import cKDTree

        x, y = np.asarray(x_m, float), np.asarray(y_m, float)
        seg = np.hypot(np.diff(x, append=x[0]), np.diff(y, append=y[0]))
        keep = seg > 1e-6
        x, y, seg = x[keep], y[keep], seg[keep]
        u = np.concatenate([[0.0], np.cumsum(seg)])
        curve = CubicSpline(u, np.column_stack([np.append(x, x[0]), np.append(y, y[0])]), bc_type="periodic")
        a = curve(np.linspace(0.0, u[-1], max(int(np.ceil(u[-1] / sample_m)), 8), endpoint=False))
        b = np.roll(a, -1, axis=0)
        c = np.column_stack([self.x_m, self.y_m])
        nrm = self.normal
        reach = float(np.max(np.maximum(self.w_left_m, self.w_right_m))) * 2 + 2 * sample_m
        pairs = cKDTree(0.5 * (a + b)).query_ball_point(c, r=reach)
        gi = np.repeat(np.arange(len(c)), [len(p) for p in pairs])
        sj = np.fromiter((j for p in pairs for j in p), dtype=int, count=len(gi))
        if self.crossovers:  # a chord of the other pass near a crossover crosses this normal too
            mid = 0.5 * (a + b)
            s_chord, _ = self.to_frenet(mid[:, 0], mid[:, 1], path=True)
            gap = np.abs(s_chord[sj] - self.s_m[gi])
            own = np.minimum(gap, self.length_m - gap) < reach
            gi, sj = gi[own], sj[own]
        # c_i + t n_i = a_j + v (b_j - a_j): solve the 2×2 system for (t, v) per pair
        e = b[sj] - a[sj]
        r = a[sj] - c[gi]
        nx, ny = nrm[gi, 0], nrm[gi, 1]
        det = -nx * e[:, 1] + ny * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (-r[:, 0] * e[:, 1] + r[:, 1] * e[:, 0]) / det
            v = (nx * r[:, 1] - ny * r[:, 0]) / det
        hit = np.isfinite(t) & (v >= 0) & (v < 1)
        d = np.full(len(c), np.nan)
        order = np.lexsort((np.abs(t[hit]), gi[hit]))
        first = np.unique(gi[hit][order], return_index=True)
        d[first[0]] = t[hit][order][first[1]]
        missing = np.isnan(d)
        if missing.any():  # the curve misses some normals: fall back to orthogonal projection
            s_p, d_p = self.to_frenet(a[:, 0], a[:, 1], path=True)
            srt = np.argsort(s_p)
            s_p, d_p = s_p[srt], d_p[srt]
            s_ext = np.concatenate([s_p[-1:] - self.length_m, s_p, s_p[:1] + self.length_m])
            d[missing] = np.interp(self.s_m[missing], s_ext, np.concatenate([d_p[-1:], d_p, d_p[:1]]))
        return d

    def _follow_passes(self, px, py, s) -> np.ndarray:
        """s of consecutive points with those in a crossover's zone re-chosen by continuity."""
        s = s.copy()
        for c in self.crossovers:
            zone = np.hypot(px - c.x_m, py - c.y_m) < c.radius_m
            if not zone.any() or zone.all():
                continue
            idx = np.arange(len(s))
            # the last point outside the zone before each one; before the first such point, the
            # first one after (a path that starts inside the zone)
            last = np.maximum.accumulate(np.where(~zone, idx, -1))
            last = np.where(last < 0, np.flatnonzero(~zone)[0], last)
            amb = np.flatnonzero(zone)
            s[amb] = self._nearest_s(px[amb], py[amb], s_near_m=s[last[amb]], window_m=2.5 * c.radius_m)
        return s

    def _nearest_s(self, px, py, s_near_m=None, window_m=None) -> np.ndarray:
        """s of the nearest point of a dense sampling of c(s); only within s_near ± window when
        given (the same pass as s_near)."""
        from scipy.spatial import cKDTree

        if s_near_m is not None:
            h = 0.25 * self.step_m
            offsets = np.arange(-window_m, window_m + h, h)
            cand = self.wrap(np.asarray(s_near_m, float)[:, None] + offsets[None, :])
            pos = self._spline(cand)
            dist = (pos[..., 0] - np.asarray(px)[:, None]) ** 2 + (pos[..., 1] - np.asarray(py)[:, None]) ** 2
            return cand[np.arange(len(cand)), np.argmin(dist, axis=1)]
        tree = self.__dict__.get("_tree")
        if tree is None:
            s_dense = np.linspace(0.0, self.length_m, 4 * self.n_points, endpoint=False)
            p = self._spline(s_dense)
            tree = (cKDTree(p), s_dense)
            object.__setattr__(self, "_tree", tree)
        _, idx = tree[0].query(np.column_stack([px, py]))
        return tree[1][idx]

    def borders(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right border points, each shape (N, 2)."""
        nrm = self.normal
        c = np.column_stack([self.x_m, self.y_m])
        return c + self.w_left_m[:, None] * nrm, c - self.w_right_m[:, None] * nrm

    def check_fits(self, width_m: float, margin_m: float = 0.0) -> None:
        """Raise :class:`InputError` naming the first s where the track is too narrow."""
        room = self.w_left_m + self.w_right_m - width_m - 2 * margin_m
        bad = np.flatnonzero(room < 0)
        if len(bad):
            i = bad[0]
            raise InputError(
                f"track {self.name}: too narrow for a vehicle {width_m:.2f} m wide (+{margin_m:.2f} m "
                f"margin each side) at s = {self.s_m[i]:.1f} m (width {self.w_left_m[i] + self.w_right_m[i]:.2f} m)"
            )

    def __repr__(self) -> str:
        return f"Track({self.name!r}, {self.length_m:.1f} m, {self.n_points} points @ {self.step_m:.2f} m)"


# ---------------------------------------------------------------------- helpers
def _periodic_smooth(points: np.ndarray, wavelength_samples: float) -> np.ndarray:
    """Periodic Whittaker smoother with third differences; cut-off at ``wavelength_samples``."""
    from scipy import sparse
    from scipy.sparse.linalg import spsolve

    n = len(points)
    if wavelength_samples <= 1.0:
        return points
    lam = (wavelength_samples / (2 * np.pi)) ** 6
    eye = sparse.identity(n, format="csr")
    shift = sparse.csr_matrix((np.ones(n), (np.arange(n), (np.arange(n) + 1) % n)), shape=(n, n))
    diff = shift - eye
    d3 = diff @ diff @ diff
    system = (eye + lam * (d3.T @ d3)).tocsc()
    return np.column_stack([spsolve(system, points[:, k]) for k in range(points.shape[1])])


def _periodic_spline(s, x, y, length) -> CubicSpline:
    from scipy.interpolate import CubicSpline

    s_ext = np.append(s, length)
    pts = np.column_stack([np.append(x, x[0]), np.append(y, y[0])])
    return CubicSpline(s_ext, pts, bc_type="periodic")


def _heading_curvature(spl: CubicSpline, s) -> tuple[np.ndarray, np.ndarray]:
    d1, d2 = spl(s, 1), spl(s, 2)
    heading = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    return heading, kappa


def _grid_points(length_m: float, step_m: float, where: str) -> int:
    """Points of the grid of ``step_m`` on a line ``length_m`` long, within :data:`limits.MAX_GRID_POINTS`."""
    n = max(int(round(min(length_m / step_m, 1e18))), MIN_RAW_POINTS)
    if n > limits.MAX_GRID_POINTS:
        raise InputError(f"{where}: a {step_m:g} m step gives {n:,} grid points on {length_m:.0f} m, beyond the "
                         f"limit of {limits.MAX_GRID_POINTS:,} (racebench.limits.MAX_GRID_POINTS); use a step of at "
                         f"least {length_m / limits.MAX_GRID_POINTS:.3g} m")
    return n


def _validate_raw(x, y, wr, wl, where: str) -> None:
    """Refuse what no track can be: mismatched or too few or too many points, non-finite numbers,
    coordinates beyond :data:`limits.MAX_COORD_M`, widths ≤ 0 or beyond :data:`limits.MAX_HALF_WIDTH_M`."""
    if not (len(x) == len(y) == len(wr) == len(wl)):
        raise InputError(f"{where}: x, y and widths have different lengths")
    if len(x) < MIN_RAW_POINTS:
        raise InputError(f"{where}: needs at least {MIN_RAW_POINTS} points (got {len(x)})")
    limits.check_count(len(x), limits.MAX_TRACK_POINTS, f"{where}: points", "MAX_TRACK_POINTS")
    for label, arr in (("x_m", x), ("y_m", y), ("w_tr_right_m", wr), ("w_tr_left_m", wl)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if len(bad):
            raise InputError(f"{where}: row {bad[0] + 1}: {label} is not a finite number ({arr[bad[0]]})")
    for label, arr, limit, name in (("x_m", x, limits.MAX_COORD_M, "MAX_COORD_M"),
                                    ("y_m", y, limits.MAX_COORD_M, "MAX_COORD_M"),
                                    ("w_tr_right_m", wr, limits.MAX_HALF_WIDTH_M, "MAX_HALF_WIDTH_M"),
                                    ("w_tr_left_m", wl, limits.MAX_HALF_WIDTH_M, "MAX_HALF_WIDTH_M")):
        bad = np.flatnonzero(np.abs(arr) > limit)
        if len(bad):
            raise InputError(f"{where}: row {bad[0] + 1}: {label} = {arr[bad[0]]:g} is beyond ±{limit:g} m "
                             f"(racebench.limits.{name})")
    for label, arr in (("w_tr_right_m", wr), ("w_tr_left_m", wl)):
        bad = np.flatnonzero(arr <= 0)
        if len(bad):
            raise InputError(f"{where}: row {bad[0] + 1}: {label} must be > 0 (got {arr[bad[0]]})")


def _check_width_vs_curvature(s, kappa, w_left, w_right, length: float, where: str) -> None:
    """Reject a track whose inner border lies clearly beyond the reference line's centre of
    curvature: there the normals cross inside the track, the border folds over itself and a
    point has no unique Frenet coordinates.

    Compared: the curvature averaged over s ± w (w the wider half-width, at least one step),
    κ̄ = Δθ/Δs, and the inner half-width w_in; rejected where w_in·|κ̄| > :data:`FOLD_RATIO`.
    Real data has short curvature peaks in hairpins and coarse grids overshoot there: on the
    21 TUM tracks w·|κ| reaches 1.07 at single grid points (Shanghai; Sochi 1.02, Austin 1.003
    at the 2 m step) and w_in·|κ̄| 1.15 (Shanghai at a 16 m step; ≤ 0.93 at 0.5–4 m). A 3 m
    ring with ±6 m has w_in·|κ̄| = 2.
    """
    n = len(s)
    step = length / n
    turn = np.concatenate([[0.0], np.cumsum(kappa * step)])  # ∫κ ds at the midpoints between knots
    s_mid = np.concatenate([[-0.5 * step], s + 0.5 * step])
    total = turn[-1] - turn[0]
    s_ext = np.concatenate([s_mid[:-1] - length, s_mid, s_mid[1:] + length])
    t_ext = np.concatenate([turn[:-1] - total, turn, turn[1:] + total])
    half = np.minimum(np.maximum(np.maximum(w_left, w_right), step), 0.25 * length)
    k_mean = (np.interp(s + half, s_ext, t_ext) - np.interp(s - half, s_ext, t_ext)) / (2 * half)
    inner = np.where(k_mean > 0, w_left, w_right)
    bad = np.flatnonzero(inner * np.abs(k_mean) > FOLD_RATIO)
    if len(bad):
        i = bad[0]
        side = "left" if k_mean[i] > 0 else "right"
        raise InputError(
            f"{where}: at s = {s[i]:.1f} m the {side} border ({inner[i]:.2f} m from the reference "
            f"line) lies beyond the centre of curvature (radius {1 / abs(k_mean[i]):.2f} m over "
            f"±{half[i]:.1f} m): the track folds over itself there")


def _min_separation(w_right, w_left) -> float:
    """Two passes that cross must be at least this far apart along the line to be a crossover:
    a loop shorter than 2π times the track's full width overlaps itself all the way round."""
    return float(2 * np.pi * np.max(np.asarray(w_right) + np.asarray(w_left)))


def _segment_crossings(p: np.ndarray):
    """Crossing non-adjacent segments of the closed polyline p (N, 2): indices i < j of the
    segments (p_i → p_{i+1}) and the crossing's fractions t, v along each."""
    from scipy.spatial import cKDTree

    q = np.roll(p, -1, axis=0)
    n = len(p)
    seg = q - p
    reach = float(np.max(np.hypot(seg[:, 0], seg[:, 1])))
    pairs = cKDTree(0.5 * (p + q)).query_pairs(reach * (1 + 1e-9) + 1e-9, output_type="ndarray")
    if len(pairs) == 0:
        return (np.zeros(0, int),) * 2 + (np.zeros(0),) * 2
    i, j = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    keep = (j - i > 1) & (j - i < n - 1)
    i, j = i[keep], j[keep]
    a, b, c, d = p[i], q[i], p[j], q[j]
    o1, o2, o3, o4 = _orient(a, b, c), _orient(a, b, d), _orient(c, d, a), _orient(c, d, b)
    p12, p34 = o1 * o2, o3 * o4
    cross = ((p12 < 0) & (p34 <= 0)) | ((p12 <= 0) & (p34 < 0))  # touching counts, collinear not
    i, j, a, c = i[cross], j[cross], a[cross], c[cross]
    e, f = seg[i], seg[j]
    det = e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]
    r = c - a
    t = (r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]) / det
    v = (r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]) / det
    order = np.lexsort((j, i))
    return i[order], j[order], np.clip(t[order], 0, 1), np.clip(v[order], 0, 1)


def _along(u_a, u_b, total) -> np.ndarray:
    gap = np.abs(np.asarray(u_b) - np.asarray(u_a))
    return np.minimum(gap, total - gap)


def _check_self_intersection(x, y, where: str, min_separation_m: float = np.inf) -> None:
    """Reject a closed polyline that crosses itself where the two passes are close along the
    line (a kink, a loop from bad data); crossings ``min_separation_m`` or more apart along the
    line are crossovers, left to :func:`_crossovers` on the track grid."""
    from scipy.spatial import cKDTree

    p = np.column_stack([x, y])
    n = len(p)
    seg = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    u = np.concatenate([[0.0], np.cumsum(seg)])
    total = u[-1]
    for i, j in sorted(cKDTree(p).query_pairs(1e-6)):
        if 1 < j - i < n - 1 and _along(u[i], u[j], total) < min_separation_m:
            raise InputError(f"{where}: reference line intersects itself: rows {i + 1} and {j + 1} are the same point")
    i, j, t, v = _segment_crossings(p)
    close = _along(u[i] + t * seg[i], u[j] + v * seg[j], total) < min_separation_m
    if close.any():
        a_i, b_j = i[close][0], j[close][0]
        raise InputError(
            f"{where}: reference line intersects itself: the segment after row {a_i + 1} "
            f"crosses the segment after row {b_j + 1}"
        )


def _crossovers(x, y, s, length: float, w_left, w_right, where: str) -> tuple[Crossover, ...]:
    """The grade-separated crossings of the grid's reference line; a crossing of two passes
    close along the line, or at a grazing angle, is an :class:`InputError` naming both s."""
    p = np.column_stack([x, y])
    n = len(p)
    step = length / n
    i, j, t, v = _segment_crossings(p)
    if len(i) == 0:
        return ()
    s_a, s_b = s[i] + t * step, s[j] + v * step
    seg = np.roll(p, -1, axis=0) - p
    e, f = seg[i], seg[j]
    cos = np.abs(np.einsum("ij,ij->i", e, f)) / (np.hypot(*e.T) * np.hypot(*f.T))
    angle = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
    half = np.maximum(np.maximum(w_left[i], w_right[i]), np.maximum(w_left[j], w_right[j]))
    radius = half / np.sin(np.radians(np.maximum(angle, 1e-3)) / 2) + step
    apart = _along(s_a, s_b, length)
    min_sep = np.maximum(_min_separation(w_right, w_left), 8 * radius)  # zones never meet
    for k in range(len(i)):
        if apart[k] < min_sep[k]:
            raise InputError(
                f"{where}: reference line intersects itself at s = {s_a[k]:.1f} m and s = {s_b[k]:.1f} m, "
                f"only {apart[k]:.1f} m apart along the line (a crossover needs {min_sep[k]:.0f} m)")
        if angle[k] < CROSSOVER_MIN_ANGLE_DEG:
            raise InputError(
                f"{where}: reference line crosses itself at s = {s_a[k]:.1f} m and s = {s_b[k]:.1f} m "
                f"at only {angle[k]:.0f}° (a crossover needs {CROSSOVER_MIN_ANGLE_DEG:.0f}°)")
    return tuple(Crossover(s_a_m=float(s_a[k]), s_b_m=float(s_b[k]),
                           x_m=float(p[i[k], 0] + t[k] * e[k, 0]), y_m=float(p[i[k], 1] + t[k] * e[k, 1]),
                           angle_deg=float(angle[k]), radius_m=float(radius[k])) for k in range(len(i)))


def _check_borders_apart(x, y, s, heading, length: float, w_left, w_right, crossovers, where: str) -> None:
    """Reject a track where a border crosses itself or the other border between two passes far
    apart along the line: their corridors overlap (two straights closer than their widths), so a
    point there belongs to both and the solver may cut from one pass to the other.

    Both borders are closed polylines on the grid; crossings of their segments are found at once
    (KD-tree on the segment midpoints, orientation tests). Crossings of segments less than
    :func:`_min_separation` apart along s are a border folding in a tight corner, which
    :func:`_check_width_vs_curvature` judges; crossings inside a :class:`Crossover`'s zone are
    the bridge of a figure-eight (grade-separated), accepted.
    """
    from scipy.spatial import cKDTree

    n = len(s)
    c = np.column_stack([x, y])
    nrm = np.column_stack([-np.sin(heading), np.cos(heading)])
    start = np.vstack([c + w_left[:, None] * nrm, c - w_right[:, None] * nrm])  # left 0..n-1, right n..2n-1
    idx = np.arange(2 * n)
    nxt = np.where(idx < n, (idx + 1) % n, n + (idx - n + 1) % n)
    end = start[nxt]
    seg = end - start
    reach = float(np.max(np.hypot(seg[:, 0], seg[:, 1])))
    mid = 0.5 * (start + end)
    pairs = cKDTree(mid).query_pairs(reach * (1 + 1e-9) + 1e-9, output_type="ndarray")
    if len(pairs) == 0:
        return
    i, j = pairs[:, 0], pairs[:, 1]
    s_i, s_j = s[i % n] + 0.5 * length / n, s[j % n] + 0.5 * length / n
    apart = _along(s_i, s_j, length)
    far = apart >= _min_separation(w_right, w_left)
    for cx in crossovers:  # the two passes of a bridge: their corridors cross by design
        zone = 1.5 * cx.radius_m
        far &= ~((np.hypot(*(mid[i] - (cx.x_m, cx.y_m)).T) < zone) & (np.hypot(*(mid[j] - (cx.x_m, cx.y_m)).T) < zone))
    i, j, apart = i[far], j[far], apart[far]
    a, b, p, q = start[i], end[i], start[j], end[j]
    o1, o2, o3, o4 = _orient(a, b, p), _orient(a, b, q), _orient(p, q, a), _orient(p, q, b)
    cross = ((o1 * o2) <= 0) & ((o3 * o4) <= 0) & ~((o1 == 0) & (o2 == 0))
    if cross.any():
        k = np.flatnonzero(cross)[np.argmin(np.minimum(i[cross] % n, j[cross] % n))]
        first, second = sorted([(s[i[k] % n], "left" if i[k] < n else "right"),
                                (s[j[k] % n], "left" if j[k] < n else "right")])
        raise InputError(
            f"{where}: the {first[1]} border at s = {first[0]:.1f} m crosses the {second[1]} border at "
            f"s = {second[0]:.1f} m ({apart[k]:.0f} m apart along the line): the corridors of two passes "
            f"overlap there (narrow the widths)")


def _orient(a, b, c) -> np.ndarray:
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def read_track_csv(path: Path | str, *, name: str | None = None, step_m: float = DEFAULT_STEP_M,
                   vehicle: str = "f1") -> Track:
    """Read the TUM racetrack-database format ``# x_m,y_m,w_tr_right_m,w_tr_left_m``."""
    path = Path(path)
    rows = read_numeric_csv(path, n_cols=4)
    return Track.from_points(
        rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], name=name or path.stem, step_m=step_m,
        vehicle=vehicle, source=str(path),
    )


def read_numeric_csv(path: Path | str, n_cols: int) -> np.ndarray:
    """Rows of a comma-separated numeric file (``#`` lines are comments), with row-exact errors."""
    path = Path(path)
    data = limits.read_capped(path, limits.MAX_TRACK_FILE_BYTES, "track file", "MAX_TRACK_FILE_BYTES")
    try:
        text = data.decode()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (a track is a UTF-8 CSV file)") from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = [p.strip() for p in line.split(",")]
        if len(parts) != n_cols:
            raise InputError(f"{path}: line {lineno}: expected {n_cols} comma-separated values, got {len(parts)}")
        try:
            rows.append([float(p) for p in parts])
        except ValueError:
            raise InputError(f"{path}: line {lineno}: not a number: {line!r}") from None
        if len(rows) > limits.MAX_TRACK_POINTS:
            limits.check_count(len(rows), limits.MAX_TRACK_POINTS, f"{path}: data rows", "MAX_TRACK_POINTS")
    if not rows:
        raise InputError(f"{path}: no data rows")
    return np.asarray(rows)
