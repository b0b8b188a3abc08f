"""The F1-NN network and its loss.

Each window is encoded by a dilated temporal convolutional network (TCN) of two residual 1-D
convolution blocks with batch normalization; the encoded history and future are joined along
time, fused by a convolution, average-pooled into tokens of ``pool`` steps and mixed by
multi-head temporal attention (every token of history and future attends to every other);
flattened, concatenated with the representation of
the target window (the first T steps of the encoded future), a two-layer MLP maps them to the T
offsets of the target window (scaled, see :mod:`racebench.f1nn.features`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn import functional as F


@dataclass(frozen=True)
class ModelConfig:
    """Network sizes; channels and windows in samples."""

    history_channels: int
    future_channels: int
    history: int
    future: int
    target: int
    channels: int = 24
    kernel: int = 3
    heads: int = 4
    pool: int = 5
    """The fused sequence is average-pooled by this factor into attention tokens."""
    target_channels: int = 4
    hidden: int = 128

    def to_dict(self) -> dict:
        return asdict(self)


class Conv1d(nn.Conv1d):
    """``nn.Conv1d`` (same weights) that runs as im2col + one matmul when no gradient is needed:
    for the batch of 1–16 windows of autoregressive inference that is several times faster than
    torch's CPU path for dilated convolutions (``slow_conv_dilated2d``). Training uses torch's."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.is_grad_enabled() or x.shape[0] > 32:
            return super().forward(x)
        (k,), (d,), (p,) = self.kernel_size, self.dilation, self.padding
        if k == 1:
            y = x.transpose(1, 2) @ self.weight[:, :, 0].T
        else:
            cols = F.pad(x, (p, p)).unfold(2, (k - 1) * d + 1, 1)[..., ::d]  # (B, C, L, k)
            b, c, n, _ = cols.shape
            y = cols.permute(0, 2, 1, 3).reshape(b, n, c * k) @ self.weight.reshape(self.out_channels, -1).T
        return (y + self.bias).transpose(1, 2)


class ResidualBlock(nn.Module):
    """conv(dilation d) → BN → ReLU → conv(dilation 2d) → BN, plus a (1×1) skip, → ReLU."""

    def __init__(self, c_in: int, c_out: int, kernel: int, dilation: int):
        super().__init__()
        pad1, pad2 = dilation * (kernel - 1) // 2, 2 * dilation * (kernel - 1) // 2
        self.conv1 = Conv1d(c_in, c_out, kernel, padding=pad1, dilation=dilation)
        self.bn1 = nn.BatchNorm1d(c_out)
        self.conv2 = Conv1d(c_out, c_out, kernel, padding=pad2, dilation=2 * dilation)
        self.bn2 = nn.BatchNorm1d(c_out)
        self.skip = Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + self.skip(x))


class TCN(nn.Module):
    """Two residual blocks, dilations 1, 2 and 4, 8: a receptive field of 31 samples (k = 3)."""

    def __init__(self, c_in: int, channels: int, kernel: int):
        super().__init__()
        self.blocks = nn.Sequential(ResidualBlock(c_in, channels, kernel, 1),
                                    ResidualBlock(channels, channels, kernel, 4))

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C_in, L) → (B, C, L)
        return self.blocks(x)


class F1NN(nn.Module):
    """history (B, H, C_h), future (B, F, C_f) → target offsets (B, T), scaled."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        c = cfg.channels
        self.enc_history = TCN(cfg.history_channels, c, cfg.kernel)
        self.enc_future = TCN(cfg.future_channels, c, cfg.kernel)
        self.position = nn.Parameter(torch.zeros(1, c, cfg.history + cfg.future))
        self.fusion = nn.Sequential(Conv1d(c, c, cfg.kernel, padding=cfg.kernel // 2), nn.BatchNorm1d(c), nn.ReLU())
        self.attention = nn.MultiheadAttention(c, cfg.heads, batch_first=True)
        self.norm = nn.LayerNorm(c)
        self.target_proj = Conv1d(c, cfg.target_channels, 1)
        self.tokens = -(-(cfg.history + cfg.future) // cfg.pool)
        n_in = c * self.tokens + cfg.target_channels * cfg.target
        self.head = nn.Sequential(nn.Linear(n_in, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, cfg.target))

    def encode_future(self, future: torch.Tensor) -> torch.Tensor:
        """(B, F, C_f) → (B, C, F): depends on geometry only, so inference runs it batched."""
        return self.enc_future(future.transpose(1, 2))

    def decode(self, history: torch.Tensor, fut_enc: torch.Tensor) -> torch.Tensor:
        """Encoded future (B, C, F) and raw history (B, H, C_h) → (B, T)."""
        h = self.enc_history(history.transpose(1, 2))
        z = self.fusion(torch.cat([h, fut_enc], dim=2) + self.position)
        zt = F.avg_pool1d(z, self.cfg.pool, ceil_mode=True).transpose(1, 2)  # (B, tokens, C)
        a, _ = self.attention(zt, zt, zt, need_weights=False)
        pooled = self.norm(zt + a).flatten(1)
        tgt = self.target_proj(fut_enc[:, :, : self.cfg.target]).flatten(1)
        return self.head(torch.cat([pooled, tgt], dim=1))

    def forward(self, history: torch.Tensor, future: torch.Tensor) -> torch.Tensor:
        return self.decode(history, self.encode_future(future))


def f1nn_loss(pred_m: torch.Tensor, target_m: torch.Tensor) -> torch.Tensor:
    """The study's loss: 0.5·(1 − cos(p_flat, g_flat)) + 0.5·mean_b ‖p_b − g_b‖₂ (offsets in m).

    p_flat, g_flat: the batch's predictions and targets flattened to one vector each; the norm
    is taken over each window's T offsets and averaged over the batch.
    """
    cos = F.cosine_similarity(pred_m.flatten(), target_m.flatten(), dim=0, eps=1e-8)
    l2 = torch.linalg.vector_norm(pred_m - target_m, dim=1).mean()
    return 0.5 * (1.0 - cos) + 0.5 * l2


def n_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
