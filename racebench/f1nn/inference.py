"""Autoregressive lap prediction: the line d(s) of a whole track from one checkpoint.

1. The track is resampled to the 2.0 m feature grid of the F1 domain (:mod:`features`).
2. The first history window is the centre line (study: d = 0; residual: the mc line, i.e. a
   zero residual). Each step predicts the T offsets after the history, then the windows shift
   forward by T and the prediction becomes history. Future windows depend on geometry only, so
   their encoder runs once, batched, for all steps.
3. Prediction goes on past the finish for H + T samples: the lap's first samples are predicted a
   second time, now from a predicted (not a centre-line) history. Over the first (H + T)/2
   samples the second pass is used, then blended linearly into the first pass: no jump at the
   start/finish, and the lap closes.
4. A periodic Gaussian filter (σ = ``smooth_samples``) removes the small steps between
   segments; back in track units the line is interpolated onto the track's grid, the mc line is
   added (residual) and the result is clipped to the corridor for a vehicle ``width_m`` wide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from racebench.f1nn.checkpoint import Checkpoint
from racebench.f1nn.features import (LENGTH_SCALE_M, SAMPLE_STEP_M, LapArrays, Windows, domain_scale,
                                     median_width_m, window_index)
from racebench.mincurv import frame_bounds
from racebench.track import Track

SMOOTH_SAMPLES = 1.5
"""σ of the seam-smoothing Gaussian, in 2.0 m samples of the F1 domain."""


@dataclass(frozen=True)
class Prediction:
    """The predicted line on the track's grid and how it was made."""

    d_m: np.ndarray
    scale: float
    """Domain scale σ used (1 for F1-size tracks)."""
    n_samples: int
    """Feature-grid samples of the lap."""
    steps: int
    """Autoregressive network evaluations."""


def predict_track(ckpt: Checkpoint, track: Track, width_m: float, d_mc_m: np.ndarray | None = None,
                  smooth_samples: float = SMOOTH_SAMPLES) -> Prediction:
    """The line d(s) [m] on ``track.s_m``; ``d_mc_m`` (on the track grid) for the residual variant."""
    if ckpt.variant == "residual" and d_mc_m is None:
        raise ValueError("the residual variant needs the mc line d_mc_m")
    sigma = domain_scale(median_width_m(track.w_left_m, track.w_right_m), tuple(ckpt.meta["width_range_m"]))
    n = max(int(round(track.length_m * sigma / SAMPLE_STEP_M)), 8)
    s_f = np.arange(n) * (track.length_m / n)  # feature grid, track metres
    lap = LapArrays(
        track.name, track.interp(track.kappa_radpm, s_f) / sigma,
        track.interp(track.w_left_m, s_f) * sigma, track.interp(track.w_right_m, s_f) * sigma,
        None if d_mc_m is None else track.interp(d_mc_m, s_f) * sigma)
    line, steps = autoregress(ckpt.model, lap.geometry(ckpt.variant), ckpt.windows)
    line = periodic_gaussian(line, smooth_samples)
    d = periodic_interp(s_f, line * LENGTH_SCALE_M / sigma, track.length_m, track.s_m)
    if ckpt.variant == "residual":
        d = d + d_mc_m
    return Prediction(clip_to_corridor(track, d, width_m), sigma, n, steps)


@torch.inference_mode()
def autoregress(model, geo: np.ndarray, w: Windows) -> tuple[np.ndarray, int]:
    """Scaled line (N,) for scaled geometry (N, C_g), starting from a zero-line history."""
    n = len(geo)
    extra = min(w.history + w.target, n)
    steps = -(-(n + extra) // w.target)
    starts = np.arange(steps) * w.target
    ih, jf = window_index(starts % n, n, w)
    g = torch.from_numpy(np.ascontiguousarray(geo, dtype=np.float32))
    fut_enc = model.encode_future(g[torch.from_numpy(jf)])
    hist_geo = g[torch.from_numpy(ih)]
    buf = torch.zeros(w.history + steps * w.target)
    hist = torch.empty(1, w.history, geo.shape[1] + 1)
    for k in range(steps):
        a = k * w.target
        hist[0, :, :-1] = hist_geo[k]
        hist[0, :, -1] = buf[a: a + w.history]
        buf[w.history + a: w.history + a + w.target] = model.decode(hist, fut_enc[k: k + 1])[0]
    pred = buf[w.history:].numpy()
    line = pred[:n].copy()
    second = pred[n: n + extra]
    ramp = np.clip((extra - np.arange(extra)) / max(extra / 2, 1), 0.0, 1.0)  # 1 … 1 → 0
    line[:extra] = ramp * second + (1 - ramp) * line[:extra]
    return line, steps


def periodic_gaussian(values: np.ndarray, sigma_samples: float) -> np.ndarray:
    """Gaussian filter of a periodic signal (FFT), σ in samples; σ ≤ 0 returns it unchanged."""
    if sigma_samples <= 0:
        return values
    f = np.fft.rfftfreq(len(values))
    return np.fft.irfft(np.fft.rfft(values) * np.exp(-2 * (np.pi * f * sigma_samples) ** 2), n=len(values))


def periodic_interp(s_src: np.ndarray, v_src: np.ndarray, length: float, s_dst: np.ndarray) -> np.ndarray:
    """Linear interpolation of a periodic signal given on ``s_src`` ⊂ [0, length)."""
    return np.interp(np.mod(s_dst, length), np.append(s_src, length), np.append(v_src, v_src[0]))


def clip_to_corridor(track: Track, d_m: np.ndarray, width_m: float, min_spacing_ratio: float = 0.5) -> np.ndarray:
    """d kept width/2 inside both borders (and off the reference line's centres of curvature,
    as for the mc line); where the corridor is narrower than the vehicle, its middle."""
    lb, ub = -track.w_right_m + width_m / 2, track.w_left_m - width_m / 2
    try:
        lb, ub = frame_bounds(track, lb, ub, min_spacing_ratio)
    except ValueError:  # InputError: no room left somewhere; the plain bounds then
        pass
    mid = 0.5 * (lb + ub)
    return np.where(lb > ub, mid, np.clip(d_m, lb, np.maximum(lb, ub)))
