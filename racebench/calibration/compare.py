"""Comparing a model speed trace with a real one: lap time, top speed and apex speeds.

Apexes are the real trace's local speed minima with a prominence of at least 15 km/h; each is
matched with the model's minimum within ±60 m of it (the two laps are scaled to the same
length). "Slow" apexes are below 150 km/h, "medium" 150–250 km/h.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Apex:
    distance_m: float
    real_kmh: float
    model_kmh: float

    @property
    def error(self) -> float:
        return self.model_kmh / self.real_kmh - 1.0

    @property
    def kind(self) -> str:
        return "slow" if self.real_kmh < 150 else ("medium" if self.real_kmh < 250 else "fast")


@dataclass(frozen=True)
class TraceComparison:
    real_lap_s: float
    model_lap_s: float
    real_top_kmh: float
    model_top_kmh: float
    apexes: list[Apex]

    @property
    def lap_error(self) -> float:
        return self.model_lap_s / self.real_lap_s - 1.0

    @property
    def top_error(self) -> float:
        return self.model_top_kmh / self.real_top_kmh - 1.0


def speed_at_real_samples(s_line_m: np.ndarray, v_mps: np.ndarray, length_m: float,
                          distance_m: np.ndarray) -> np.ndarray:
    """A model's speed v(s) on its own closed line of ``length_m``, at the real samples'
    ``distance_m`` (the real lap scaled to the line's length)."""
    s = np.asarray(distance_m, float) * (length_m / float(distance_m[-1]))
    return np.interp(s, np.append(s_line_m, length_m), np.append(v_mps, v_mps[0]))


def compare_traces(distance_m: np.ndarray, real_mps: np.ndarray, model_mps: np.ndarray, real_lap_s: float,
                   model_lap_s: float, window_m: float = 60.0) -> TraceComparison:
    """``model_mps`` sampled at the real ``distance_m`` (see :func:`speed_at_real_samples`)."""
    from scipy.signal import find_peaks

    d = np.asarray(distance_m, float)
    real_kmh, model_kmh = 3.6 * np.asarray(real_mps), 3.6 * np.asarray(model_mps)
    idx, _ = find_peaks(-real_kmh, prominence=15.0, distance=5)
    apexes = []
    for i in idx:
        near = np.abs(d - d[i]) <= window_m
        apexes.append(Apex(float(d[i]), float(real_kmh[i]), float(model_kmh[near].min())))
    return TraceComparison(real_lap_s, model_lap_s, float(real_kmh.max()), float(model_kmh.max()), apexes)
