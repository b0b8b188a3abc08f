"""One call for a whole line: pick the checkpoint (leave-track-out rule), predict, clip."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from racebench.f1nn.features import DEFAULT_VARIANT
from racebench.f1nn.inference import predict_track
from racebench.f1nn.select import AUTO, choose
from racebench.mincurv import min_curvature
from racebench.track import Track



@dataclass(frozen=True)
class F1nnLine:
    """A predicted line d(s) [m] on the track grid and where it came from."""

    d_m: np.ndarray
    checkpoint: str
    """``<file stem>@<sha256 prefix>``."""
    variant: str
    fold: str
    """The cross-validation fold (``0`` …) or ``all``."""
    scale: float
    """Domain scale σ (1 for F1-size tracks)."""
    mc_time_s: float
    """Time spent on the mc line (residual variant; 0 otherwise)."""


def predict_line(track: Track, width_m: float, variant: str = DEFAULT_VARIANT, checkpoint: str = AUTO,
                 directory: Path | None = None) -> F1nnLine:
    """The F1-NN line of ``track`` for a vehicle ``width_m`` wide (InputError for a checkpoint
    that is unusable or saw the track)."""
    ckpt = choose(track, variant, checkpoint, directory)
    t0 = time.perf_counter()
    d_mc = min_curvature(track, width_m).d_m if ckpt.variant == "residual" else None
    t_mc = time.perf_counter() - t0
    pred = predict_track(ckpt, track, width_m, d_mc)
    return F1nnLine(pred.d_m, ckpt.id, ckpt.variant, ckpt.fold, pred.scale, t_mc)
