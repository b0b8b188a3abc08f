"""Network inputs: per-sample features along the reference line, and the windows cut from them.

Every track is described on a constant arc-length grid of :data:`SAMPLE_STEP_M` = 2.0 m (the
dataset's step) in the *F1 domain*: lengths are multiplied by the domain scale σ
(:func:`domain_scale`), curvature divided by it. σ = 1 for every track whose median corridor
width lies within the range of the training tracks; a narrower (1:10 RoboRacer) or wider track is
scaled so that its median width lands on the nearest end of that range. A 1.8 m wide RoboRacer
track therefore becomes a ~10 m wide F1-size track sampled every 2.0/σ ≈ 0.35 m of its own
length, and the predicted offsets are divided by σ on the way back.

Per sample (all dimensionless, fixed scales stored in every checkpoint):

========== ======================================== ===========================
channel    meaning                                  scale
========== ======================================== ===========================
κ          reference-line curvature                 × KAPPA_SCALE_M (50 m)
b_left     distance to the left border              / LENGTH_SCALE_M (10 m)
b_right    distance to the right border             / LENGTH_SCALE_M
d_mc       minimum-curvature line (residual only)   / LENGTH_SCALE_M
line       d (study) or d − d_mc (residual)         / LENGTH_SCALE_M
========== ======================================== ===========================

The history window holds the geometry channels and the line, the future window the geometry
channels only; the target is the line on the first T samples of the future window.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

SAMPLE_STEP_M = 2.0
"""Feature step in the F1 domain [m] (the expert dataset's grid)."""
KAPPA_SCALE_M = 50.0
"""κ [rad/m] × this = the κ channel."""
LENGTH_SCALE_M = 10.0
"""Offsets and border distances [m] / this = their channels."""
VARIANTS = ("study", "residual", "direct")
"""study: the study's autoregressive network; residual: the same on top of the mc line;
direct: the whole lap in one convolutional pass (:mod:`racebench.f1nn.lapnet`), no mc line."""
DEFAULT_VARIANT = "direct"
"""Closest to the expert lines held out (RMSE and MAE) and needs no mc line (docs/f1nn.md, Table I)."""


@dataclass(frozen=True)
class Windows:
    """Window lengths in samples (2.0 m each): history H, future F, target T ≤ F."""

    history: int
    future: int
    target: int

    def __post_init__(self):
        if not (self.history >= 1 and self.future >= 1 and 1 <= self.target <= self.future):
            raise ValueError(f"bad windows {self}: need history ≥ 1, future ≥ 1, 1 ≤ target ≤ future")


@dataclass(frozen=True)
class LapArrays:
    """One closed lap in the F1 domain on the 2.0 m feature grid (all arrays length N)."""

    name: str
    kappa_radpm: np.ndarray
    w_left_m: np.ndarray
    w_right_m: np.ndarray
    d_mc_m: np.ndarray | None = None
    """The minimum-curvature line (residual variant)."""
    d_expert_m: np.ndarray | None = None
    """The expert line (training targets); None at inference."""

    @property
    def n(self) -> int:
        return len(self.kappa_radpm)

    def geometry(self, variant: str) -> np.ndarray:
        """Geometry channels (N, C_g), scaled: κ, b_left, b_right (+ d_mc for ``residual``)."""
        cols = [self.kappa_radpm * KAPPA_SCALE_M, self.w_left_m / LENGTH_SCALE_M, self.w_right_m / LENGTH_SCALE_M]
        if variant == "residual":
            if self.d_mc_m is None:
                raise ValueError(f"{self.name}: the residual variant needs the mc line")
            cols.append(self.d_mc_m / LENGTH_SCALE_M)
        return np.column_stack(cols).astype(np.float32)

    def target_line(self, variant: str) -> np.ndarray:
        """The scaled line the network predicts: d (study) or d − d_mc (residual)."""
        if self.d_expert_m is None:
            raise ValueError(f"{self.name}: no expert line")
        d = self.d_expert_m - (self.d_mc_m if variant == "residual" else 0.0)
        return (d / LENGTH_SCALE_M).astype(np.float32)

    def mirrored(self) -> "LapArrays":
        """The mirror image: κ → −κ, borders swapped, d → −d."""
        neg = (lambda a: None if a is None else -a)
        return replace(self, name=self.name + "~mirror", kappa_radpm=-self.kappa_radpm,
                       w_left_m=self.w_right_m, w_right_m=self.w_left_m,
                       d_mc_m=neg(self.d_mc_m), d_expert_m=neg(self.d_expert_m))


def periodic_gaussian(values: np.ndarray, sigma_samples: float) -> np.ndarray:
    """Gaussian filter of a periodic signal (FFT), σ in samples; σ ≤ 0 returns it unchanged."""
    if sigma_samples <= 0:
        return values
    f = np.fft.rfftfreq(len(values))
    return np.fft.irfft(np.fft.rfft(values) * np.exp(-2 * (np.pi * f * sigma_samples) ** 2), n=len(values))


def median_width_m(w_left_m: np.ndarray, w_right_m: np.ndarray) -> float:
    """Median corridor width [m]."""
    return float(np.median(np.asarray(w_left_m) + np.asarray(w_right_m)))


def domain_scale(width_m: float, width_range_m: tuple[float, float]) -> float:
    """σ: F1-domain length per track length. 1 inside the training width range, else the
    factor that brings the median width ``width_m`` to the nearest end of that range."""
    lo, hi = width_range_m
    return float(np.clip(width_m, lo, hi) / width_m)


def window_index(starts: np.ndarray, n: int, w: Windows) -> tuple[np.ndarray, np.ndarray]:
    """Periodic sample indices (B, H) of the history and (B, F) of the future windows that
    start at ``starts`` (the first future sample)."""
    starts = np.asarray(starts)[:, None]
    hist = (starts + np.arange(-w.history, 0)[None, :]) % n
    fut = (starts + np.arange(w.future)[None, :]) % n
    return hist, fut


def training_windows(laps: list[LapArrays], variant: str, w: Windows, stride: int = 1,
                     offset: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All windows of ``laps`` every ``stride`` samples from ``offset``: history (B, H, C_g+1),
    future (B, F, C_g), target (B, T), float32, with the expert line in the history."""
    hs, fs, ts = [], [], []
    for lap in laps:
        geo, line = lap.geometry(variant), lap.target_line(variant)
        starts = np.arange(offset % stride, lap.n, stride)
        ih, jf = window_index(starts, lap.n, w)
        hs.append(np.concatenate([geo[ih], line[ih][..., None]], axis=2))
        fs.append(geo[jf])
        ts.append(line[jf[:, : w.target]])
    return np.concatenate(hs), np.concatenate(fs), np.concatenate(ts)
