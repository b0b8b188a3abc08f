"""The ``direct`` F1-NN: the whole lap's line in one pass of a dilated convolution stack.

No autoregression and no mc line: d(s) at every sample is a function of the geometry within
±R samples (R = Σ dilations, kernel 3). Each layer adds ``relu(conv(h))`` to its input (a
residual stack without normalization), so the same weights run on a training crop of L + 2R
samples (L outputs, "valid" convolutions) and on a whole lap padded periodically by R samples
on either side (N outputs, one per sample; the lap closes by construction).

Inputs (:func:`lap_features`, on the 2.0 m grid of :mod:`racebench.f1nn.features`): κ × 50 m,
b_left / 10 m, b_right / 10 m and κ smoothed by periodic Gaussians of σ = ``kappa_smooth``
samples (× 50 m × √σ, so that every channel has a similar spread): the corner as a whole at
several scales besides its local shape. The output is d / 10 m.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from racebench.f1nn.features import KAPPA_SCALE_M, LENGTH_SCALE_M, periodic_gaussian


@dataclass(frozen=True)
class LapNetConfig:
    """Sizes of the direct network and the smoothing scales of its κ channels [2 m samples]."""

    channels: int = 32
    dilations: tuple[int, ...] = (1, 2, 4, 8, 16, 32, 64)
    kappa_smooth: tuple[float, ...] = ()
    members: int = 1
    """Independently trained networks (seeds) whose lines are averaged."""
    symmetric: bool = False
    """Mirror-equivariant by construction: d = (f(x) − f(mirror x)) / 2, so that a mirrored track
    gets exactly the mirrored line (:func:`mirror_features`)."""
    corridor: bool = False
    """Corridor-aware output: d = corridor centre + tanh(y) × (half width − :data:`CORRIDOR_MARGIN_M`),
    never outside the corridor (the levers' ``out=corr``, docs/f1nn.md); else d = y."""

    def __post_init__(self):
        object.__setattr__(self, "dilations", tuple(int(d) for d in self.dilations))
        object.__setattr__(self, "kappa_smooth", tuple(float(s) for s in self.kappa_smooth))
        if self.channels < 1 or self.members < 1 or not self.dilations or min(self.dilations) < 1 \
                or any(s <= 0 for s in self.kappa_smooth):
            raise ValueError(f"bad direct-network sizes {self}")

    @property
    def in_channels(self) -> int:
        return 3 + len(self.kappa_smooth)

    @property
    def reach(self) -> int:
        """R: samples each side that one output depends on."""
        return sum(self.dilations)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["dilations"], d["kappa_smooth"] = list(self.dilations), list(self.kappa_smooth)
        return d


def lap_features(kappa_radpm: np.ndarray, w_left_m: np.ndarray, w_right_m: np.ndarray,
                 kappa_smooth: tuple[float, ...]) -> np.ndarray:
    """Scaled input channels (C, N) of a closed lap on the feature grid."""
    k = np.asarray(kappa_radpm, float)
    cols = [k * KAPPA_SCALE_M, np.asarray(w_left_m) / LENGTH_SCALE_M, np.asarray(w_right_m) / LENGTH_SCALE_M]
    cols += [periodic_gaussian(k, s) * KAPPA_SCALE_M * np.sqrt(s) for s in kappa_smooth]
    return np.stack(cols).astype(np.float32)


def mirror_features(x: torch.Tensor) -> torch.Tensor:
    """The features (B, C, L) of the mirror image: κ channels negated, the borders swapped."""
    return torch.cat([-x[:, :1], x[:, 2:3], x[:, 1:2], -x[:, 3:]], dim=1)


CORRIDOR_MARGIN_M = 1.25
"""Half the F1 car's width: how far inside the borders the corridor-aware output ends [m, F1 domain]."""


class ConvStack(nn.Module):
    """(B, C_in, L + 2R) → (B, L): 1×1 in, residual dilated convolutions, 1×1 out (and, with
    ``cfg.corridor``, mapped into the corridor of the L output samples)."""

    def __init__(self, cfg: LapNetConfig):
        super().__init__()
        self.corridor, self.reach = cfg.corridor, cfg.reach
        self.inp = nn.Conv1d(cfg.in_channels, cfg.channels, 1)
        self.convs = nn.ModuleList(nn.Conv1d(cfg.channels, cfg.channels, 3, dilation=d) for d in cfg.dilations)
        self.out = nn.Conv1d(cfg.channels, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.inp(x)
        for conv in self.convs:
            d = conv.dilation[0]
            h = h[:, :, d:-d] + F.relu(dilated_conv(conv, h))
        y = self.out(h)[:, 0]
        if not self.corridor:
            return y
        r = self.reach
        w_left_m, w_right_m = x[:, 1, r: x.shape[2] - r] * LENGTH_SCALE_M, x[:, 2, r: x.shape[2] - r] * LENGTH_SCALE_M
        centre_m, half_m = (w_left_m - w_right_m) / 2, (w_left_m + w_right_m) / 2 - CORRIDOR_MARGIN_M
        return (centre_m + torch.tanh(y) * half_m) / LENGTH_SCALE_M


def dilated_conv(conv: nn.Conv1d, h: torch.Tensor) -> torch.Tensor:
    """``conv(h)`` (kernel 3, no padding) as three matmuls over shifted slices: the same numbers
    up to rounding, several times faster on a CPU than torch's path for dilated convolutions
    (``slow_conv_dilated2d``), in training and in the one pass over a lap."""
    d, w = conv.dilation[0], conv.weight
    n = h.shape[2] - 2 * d
    y = w[:, :, 0] @ h[:, :, :n] + w[:, :, 1] @ h[:, :, d: d + n] + w[:, :, 2] @ h[:, :, 2 * d:]
    return y + conv.bias[:, None]


class LapNet(nn.Module):
    """``members`` conv stacks; :meth:`forward` averages them, :meth:`lap` runs a whole lap."""

    def __init__(self, cfg: LapNetConfig):
        super().__init__()
        self.cfg = cfg
        self.members = nn.ModuleList(ConvStack(cfg) for _ in range(cfg.members))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.stack([member_forward(m, x, self.cfg.symmetric) for m in self.members]).mean(0)

    @torch.inference_mode()
    def lap(self, features: np.ndarray) -> np.ndarray:
        """Scaled line (N,) of a closed lap from its features (C, N), padded periodically."""
        r, n = self.cfg.reach, features.shape[1]
        idx = np.arange(-r, n + r) % n
        return self(torch.from_numpy(np.ascontiguousarray(features[:, idx]))[None])[0].numpy().astype(float)


def member_forward(member: ConvStack, x: torch.Tensor, symmetric: bool) -> torch.Tensor:
    """One member's line; mirror-symmetrized if ``symmetric``."""
    if not symmetric:
        return member(x)
    return 0.5 * (member(x) - member(mirror_features(x)))


def lap_loss(pred: torch.Tensor, target: torch.Tensor, kind: str = "mse") -> torch.Tensor:
    """The direct variant's loss on the scaled offsets: ``mse`` (mean squared error) or ``l1`` (mean
    absolute error; see docs/f1nn.md for the curvature-aware loss that was measured and not kept)."""
    return F.l1_loss(pred, target) if kind == "l1" else F.mse_loss(pred, target)
