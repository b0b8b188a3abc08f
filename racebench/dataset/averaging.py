"""From registered laps to one expert line: Frenet projection, per-lap splines, robust mean.

Each lap's points (metres, track frame) are projected to (s, d) with ``track.to_frenet``; points
whose nearest reference point jumps to another part of the circuit (where two sections run
close together) are found from the lap's progression and projected again from a guess. d(s) of
each lap is a cubic smoothing spline (``scipy.interpolate.make_smoothing_spline``, smoothing by
generalized cross-validation) along the unwrapped arc length, evaluated on the track grid; gaps
in the data longer than ``max_gap_m`` stay NaN. Laps far from the others are dropped, then every
grid point averages the laps within 3 MAD of the median there; the spread is their standard
deviation. Parts where the laps leave the reference layout (a
changed chicane) are flagged; a corridor-constrained smoothing (:mod:`smoothing`) bridges them,
damps sampling wiggles shorter than ~40 m and keeps the line inside the borders.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import warnings

import numpy as np
from scipy.interpolate import make_smoothing_spline
from scipy.ndimage import maximum_filter1d, median_filter

from racebench.dataset.smoothing import CUTOFF_M, DISPLACEMENT_CUTOFF_M, smooth_in_corridor
from racebench.errors import InputError
from racebench.track import Track

MAX_GAP_M = 120.0
OFF_LAYOUT_M = 5.0
"""A mean line this far beyond a border is not on the reference layout (m)."""
BRIDGE_PAD_M = 20.0


@dataclass
class LapLine:
    """One lap on the track grid."""

    lap: int
    s_m: np.ndarray
    """Arc length of each registered point (wrapped)."""
    d_m: np.ndarray
    """Lateral offset of each registered point."""
    d_grid_m: np.ndarray
    """d(s) on ``track.s_m`` (NaN where the lap has no data)."""
    reprojected: int = 0


@dataclass
class Average:
    """The robust mean over laps, before and after clipping to the corridor."""

    d_m: np.ndarray
    """The expert line: smoothed, inside the corridor."""
    d_raw_m: np.ndarray
    """The robust mean before smoothing and clipping (NaN where no lap has data)."""
    spread_m: np.ndarray
    n_laps: np.ndarray
    """Laps used at each grid point."""
    share_outside: float
    """Share of grid points of the unclipped mean outside the borders."""
    rejected: dict[int, str] = field(default_factory=dict)
    measured: np.ndarray | None = None
    """True where the line is measured; False where it is bridged (layout change, no data)."""

    @property
    def mean_spread_m(self) -> float:
        """Lap-to-lap spread averaged over the measured part of the lap."""
        return float(np.nanmean(self.spread_m))

    @property
    def share_bridged(self) -> float:
        return 0.0 if self.measured is None else float(1.0 - self.measured.mean())

    def bridged_sections(self, s_m: np.ndarray) -> list[tuple[float, float]]:
        """(s start, s end) of each bridged run of grid points."""
        if self.measured is None or self.measured.all():
            return []
        off = ~self.measured
        edges = np.flatnonzero(np.diff(np.r_[0, off.astype(int), 0]))
        runs = [(s_m[a], s_m[b - 1]) for a, b in zip(edges[::2], edges[1::2])]
        if len(runs) > 1 and off[0] and off[-1]:  # a run across s = 0
            runs = [(runs[-1][0], runs[0][1])] + runs[1:-1]
        return [(float(a), float(b)) for a, b in runs]


def project_lap(track: Track, xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(s, d, unwrapped progression, number of re-projected points) of a lap's points in time order."""
    s, d = track.to_frenet(xy_m[:, 0], xy_m[:, 1])
    L = track.length_m
    u = _unwrap(s, L)
    lam = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy_m, axis=0).T))]
    drift = u - lam * (u[-1] - u[0]) / max(lam[-1], 1e-9)
    bad = np.abs(drift - median_filter(drift, size=9, mode="nearest")) > 25.0
    n_bad = int(bad.sum())
    if n_bad and n_bad < len(s) // 2:
        guess = np.interp(lam[bad], lam[~bad], u[~bad])
        s_b, d_b = track.to_frenet(xy_m[bad, 0], xy_m[bad, 1], s_guess_m=np.mod(guess, L))
        s[bad], d[bad] = s_b, d_b
        u = _unwrap(s, L)
    return s, d, u, n_bad


def _unwrap(s: np.ndarray, length: float) -> np.ndarray:
    return np.unwrap(s * (2 * np.pi / length)) * (length / (2 * np.pi))


def fit_lap(track: Track, lap: int, xy_m: np.ndarray, max_gap_m: float = MAX_GAP_M) -> LapLine:
    """d(s) of one registered lap on the track grid (cubic smoothing spline along s).

    The lap is a closed loop, so its points are wrapped onto one period starting at its first
    point and continued periodically; grid points in gaps of more than ``max_gap_m`` get NaN.
    """
    s, d, u, n_bad = project_lap(track, xy_m)
    if u[-1] < u[0]:  # driven against the direction of the reference line
        raise InputError(f"lap {lap}: runs against the direction of the track's reference line")
    L = track.length_m
    u0 = u[0]
    um = u0 + np.mod(u - u0, L)
    order = np.argsort(um, kind="stable")
    uu, dd = um[order], d[order]
    keep = np.r_[True, np.diff(uu) > 1e-3]
    uu, dd = uu[keep], dd[keep]
    if uu[0] + L - uu[-1] <= max_gap_m:  # the lap closes: continue it periodically
        k = min(20, len(uu) // 4)
        uu, dd = np.r_[uu[-k:] - L, uu, uu[:k] + L], np.r_[dd[-k:], dd, dd[:k]]
    spline = make_smoothing_spline(uu, dd)
    sg = u0 + np.mod(track.s_m - u0, L)
    use = (sg >= uu[0]) & (sg <= uu[-1]) & _gap_ok(uu, sg, max_gap_m)
    grid = np.full(track.n_points, np.nan)
    grid[use] = spline(sg[use])
    return LapLine(lap=lap, s_m=s, d_m=d, d_grid_m=grid, reprojected=n_bad)


def _gap_ok(u_sorted: np.ndarray, query: np.ndarray, max_gap_m: float) -> np.ndarray:
    """True where the data points around ``query`` are at most ``max_gap_m`` apart."""
    idx = np.clip(np.searchsorted(u_sorted, query), 1, len(u_sorted) - 1)
    return (u_sorted[idx] - u_sorted[idx - 1]) <= max_gap_m


def robust_average(track: Track, lines: list[LapLine], margin_m: float = 0.0,
                   off_layout_m: float = OFF_LAYOUT_M, cutoff_m: float = CUTOFF_M,
                   displacement_cutoff_m: float = DISPLACEMENT_CUTOFF_M) -> Average:
    """Lap outliers out, per-point 3-MAD trimmed mean, then smoothed inside the corridor.

    Where the mean lies more than ``off_layout_m`` beyond a border, the cars drove where the
    reference has no track (a layout change): those parts (widened by ``BRIDGE_PAD_M``) and
    parts no lap covers are flagged in ``measured`` and bridged by the smoothing
    (:func:`racebench.dataset.smoothing.smooth_in_corridor`, waves shorter than ``cutoff_m``
    damped), which also keeps the line inside the corridor.
    """
    if not lines:
        raise InputError(f"track {track.name}: no laps to average")
    D = np.vstack([ln.d_grid_m for ln in lines])
    rejected: dict[int, str] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns where no lap has data
        if len(lines) >= 3:
            med = np.nanmedian(D, axis=0)
            rms = np.sqrt(np.nanmean((D - med) ** 2, axis=1))
            typical = float(np.median(rms))
            limit = max(3.0 * typical, 1.0)
            bad = rms > limit
            for ln, r, b in zip(lines, rms, bad):
                if b:
                    rejected[ln.lap] = (f"d(s) is {r:.2f} m RMS from the median of the laps "
                                        f"(limit {limit:.2f} m, typical {typical:.2f} m)")
            D = D[~bad]
        med = np.nanmedian(D, axis=0)
        mad = 1.4826 * np.nanmedian(np.abs(D - med), axis=0)
        ok = np.abs(D - med) <= np.maximum(3.0 * mad, 0.5)
        Dk = np.where(ok, D, np.nan)
        n = np.sum(np.isfinite(Dk), axis=0)
        mean = np.nanmean(Dk, axis=0)
        spread = np.where(n >= 2, np.nanstd(Dk, axis=0, ddof=1), np.nan)
    beyond = np.maximum(mean - track.w_left_m, -track.w_right_m - mean)
    pad = max(int(round(BRIDGE_PAD_M / track.step_m)), 1)
    off = maximum_filter1d((beyond > off_layout_m).astype(np.int8), size=2 * pad + 1, mode="wrap") > 0
    measured = np.isfinite(mean) & ~off
    if measured.sum() < 0.5 * track.n_points:
        raise InputError(f"track {track.name}: the laps fit the reference on only "
                         f"{measured.mean():.0%} of the lap (layout too different or no data)")
    raw = mean.copy()
    spread[~measured] = np.nan
    smooth = smooth_in_corridor(track, mean, measured.astype(float), cutoff_m=cutoff_m,
                                displacement_cutoff_m=displacement_cutoff_m, margin_m=margin_m)
    outside = ((raw < -track.w_right_m) | (raw > track.w_left_m)) & measured
    return Average(d_m=smooth, d_raw_m=raw, spread_m=spread, n_laps=n,
                   share_outside=float(outside.sum() / measured.sum()), rejected=rejected,
                   measured=measured)
