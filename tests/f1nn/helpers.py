"""Tiny synthetic F1-NN data: closed wavy tracks with a learnable 'expert' line."""

from __future__ import annotations

import numpy as np

from racebench.f1nn.data import ExpertTrack
from racebench.f1nn.train import TrainConfig
from racebench.mincurv import min_curvature
from racebench.track import Track

TINY = dict(history=8, future=8, target=4, channels=8, hidden=16, epochs=2, batch=32, stride=2, augment=("mirror",),
            crop=64, crop_batch=4, dilations=(1, 2, 4))


def wavy_track(name: str, radius_m: float = 150.0, lobes: int = 3, amp: float = 0.25, half_width_m: float = 6.0,
               n: int = 600) -> Track:
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = radius_m * (1 + amp * np.sin(lobes * phi))
    w = np.full(n, half_width_m) * (1 + 0.1 * np.cos(2 * phi))
    return Track.from_points(r * np.cos(phi), r * np.sin(phi), w, w, name=name, step_m=2.0)


def expert_track(name: str, **kw) -> ExpertTrack:
    """A track whose 'expert' goes to the inside of corners: d = 0.7·w·tanh(κ·40 m)."""
    t = wavy_track(name, **kw)
    k = np.convolve(np.r_[t.kappa_radpm[-10:], t.kappa_radpm, t.kappa_radpm[:10]], np.ones(21) / 21, "valid")
    w = np.where(k > 0, t.w_left_m, t.w_right_m)
    d = 0.7 * w * np.tanh(k * 40.0)
    return ExpertTrack(name, t, d, min_curvature(t, 2.5).d_m)


def tiny_config(**kw) -> TrainConfig:
    return TrainConfig(**{**TINY, **kw})
