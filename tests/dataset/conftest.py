"""Synthetic telemetry with known answers: a known line on a known track, pushed through a known
similarity transform into FastF1-like units, sampled like live timing (raw fixes ~3.7 Hz as
whole numbers of 1/10 m, interpolated points between them), with GPS noise."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from racebench.data import root_of
from racebench.plugins.tracks.builtin import BuiltinTracks

DATA = root_of("tracks/tum-racetrack-database") or Path("../shared/data")
"""The data root the CLI reads (racebench.data's lookup order)."""
THETA_DEG = 37.0
SCALE = 0.1
OFFSET_M = np.array([-3000.0, 8000.0])


def needs_data(relative: str):
    """Skip a test when the shared data set it reads is not installed."""
    return pytest.mark.skipif(not (DATA / relative).exists(), reason=f"needs {DATA / relative}")


@dataclass
class SyntheticLap:
    lap: int
    x: np.ndarray
    y: np.ndarray
    """Source units (1/10 m), raw fixes (whole numbers) interleaved with interpolated points."""
    raw: np.ndarray


def true_offset(track, s_m):
    """The known expert line d(s): it swings from border to border ten times a lap, like an
    expert using the whole width, its apexes 0.15 m inside the ±6 m corridor."""
    return 5.85 * np.sin(2 * np.pi * 5 * np.asarray(s_m) / track.length_m + 0.4)


def to_source(xy_m: np.ndarray) -> np.ndarray:
    """Track frame (m) → source frame: the inverse of p = σ·R(θ)·q + t."""
    th = np.deg2rad(THETA_DEG)
    rot_inv = np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    return ((xy_m - OFFSET_M) @ rot_inv.T) / SCALE


def synthetic_lap(track, lap: int, rng, *, noise_m: float = 0.3, hz: float = 3.7,
                  extra_d=None) -> SyntheticLap:
    """One lap from a random start, sampled at ~``hz`` with jitter, noise and interpolated points."""
    L = track.length_m
    s0 = rng.uniform(0, L)
    s = s0 + np.arange(0.0, L + 5.0, 0.5)
    d = true_offset(track, s) + (extra_d(np.mod(s, L)) if extra_d else 0.0)
    x, y = track.to_cartesian(np.mod(s, L), d)
    seg = np.hypot(np.diff(x), np.diff(y))
    v = 45.0 + 25.0 * np.sin(2 * np.pi * 3 * s[:-1] / L) ** 2  # 45-70 m/s
    t = np.r_[0.0, np.cumsum(seg / v)]
    n = int(t[-1] * hz)
    t_fix = np.sort(np.clip((np.arange(n) + rng.uniform(-0.1, 0.1, n)) / hz, 0.0, t[-1]))
    fx, fy = np.interp(t_fix, t, x), np.interp(t_fix, t, y)
    fix = np.column_stack([fx, fy]) + rng.normal(0.0, noise_m, (len(t_fix), 2))
    src = np.round(to_source(fix))  # raw fixes: whole numbers of 1/10 m
    # Car-data samples between the fixes: positions interpolated linearly (not whole numbers).
    t_car = 0.5 * (t_fix[1:] + t_fix[:-1]) + 0.013
    ix, iy = np.interp(t_car, t_fix, src[:, 0]), np.interp(t_car, t_fix, src[:, 1])
    order = np.argsort(np.r_[t_fix, t_car], kind="stable")
    xs = np.r_[src[:, 0], ix][order]
    ys = np.r_[src[:, 1], iy][order]
    raw = np.r_[np.ones(len(t_fix), bool), np.zeros(len(t_car), bool)][order]
    return SyntheticLap(lap=lap, x=xs, y=ys, raw=raw)


def excursion(track, start_m=1000.0, length_m=400.0, size_m=15.0):
    """An extra offset: the car leaves the track by ``size_m`` over ``length_m`` (an outlier lap)."""
    def extra(s):
        u = np.clip((s - start_m) / length_m, 0.0, 1.0)
        return size_m * np.sin(np.pi * u) ** 2
    return extra


@pytest.fixture(scope="session")
def sweepers():
    return BuiltinTracks().load("sweepers", 2.0)


@pytest.fixture(scope="session")
def chicane():
    return BuiltinTracks().load("chicane", 2.0)


def write_f1race_layout(root: Path, track_name: str, laps: list[SyntheticLap], *, units_m=None,
                        lap_times=None, extra_meta=None) -> Path:
    """Synthetic laps as files in the ``f1-race`` layout (``lap_<N>.json`` + ``meta.json``)."""
    folder = root / track_name
    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for i, lap in enumerate(laps):
        (folder / f"lap_{lap.lap}.json").write_text(json.dumps({"x": lap.x.tolist(), "y": lap.y.tolist()}))
        entries.append({"lap": lap.lap, "file": f"lap_{lap.lap}.json", "compound": "MEDIUM", "stint": 2,
                        "status": "1", "lap_time_s": (lap_times or {}).get(lap.lap, 80.0 + 0.05 * i)})
    meta = {"track": track_name, "season": 2030, "event": "Synthetic Grand Prix", "session": "Race",
            "driver": "SYN", "units_m": units_m, "laps": entries, **(extra_meta or {})}
    (folder / "meta.json").write_text(json.dumps(meta))
    return folder


class Synthetic:
    """The helpers above, handed to tests as the ``syn`` fixture (tests import nothing from here)."""

    THETA_DEG = THETA_DEG
    SCALE = SCALE
    OFFSET_M = OFFSET_M
    DATA = DATA
    true_offset = staticmethod(true_offset)
    to_source = staticmethod(to_source)
    synthetic_lap = staticmethod(synthetic_lap)
    excursion = staticmethod(excursion)
    write_f1race_layout = staticmethod(write_f1race_layout)

    @staticmethod
    def has_data(relative: str) -> bool:
        return (DATA / relative).exists()


@pytest.fixture(scope="session")
def syn():
    return Synthetic
