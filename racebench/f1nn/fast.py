"""The network's decode step for inference, rearranged for speed (same numbers).

Autoregressive inference calls :meth:`F1NN.decode` once per step on a batch of a few windows,
where torch's per-operator overhead and layout changes dominate. :class:`FastDecoder` takes the
trained (eval-mode) weights once, folds every batch normalization into the convolution before it,
keeps activations time-major (B, L, C) so a convolution is one im2col copy and one matmul,
and skips the transposes. ``tests/f1nn`` checks it against :meth:`F1NN.decode`.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F

from racebench.f1nn.model import F1NN, ResidualBlock


def _fold(conv, bn=None) -> tuple[torch.Tensor, torch.Tensor, int, int]:
    """(W (k, C_in, C_out), b (C_out,), dilation, padding) of conv followed by bn (eval)."""
    w = conv.weight.detach()  # (C_out, C_in, k)
    b = conv.bias.detach() if conv.bias is not None else torch.zeros(w.shape[0])
    if bn is not None:
        g = bn.weight.detach() / torch.sqrt(bn.running_var + bn.eps)
        w = w * g[:, None, None]
        b = (b - bn.running_mean) * g + bn.bias.detach()
    return w.permute(2, 1, 0).contiguous(), b.contiguous(), conv.dilation[0], conv.padding[0]


def _conv(x: torch.Tensor, p) -> torch.Tensor:
    """Time-major convolution: x (B, L, C_in) → (B, L, C_out)."""
    w, b, d, pad = p
    if w.shape[0] == 1:
        return torch.addmm(b, x.reshape(-1, x.shape[-1]), w[0]).reshape(*x.shape[:2], -1)
    k, c_in, c_out = w.shape
    cols = F.pad(x, (0, 0, pad, pad)).unfold(1, (k - 1) * d + 1, 1)[..., ::d]  # (B, L, C_in, k)
    bsz, n = cols.shape[:2]
    wk = w.permute(1, 0, 2).reshape(c_in * k, c_out)
    return torch.addmm(b, cols.reshape(bsz * n, c_in * k), wk).reshape(bsz, n, c_out)


class FastDecoder:
    """``decode`` of a trained :class:`F1NN` with history (B, H, C_h) and the future
    encoding time-major (B, F, C) → (B, T)."""

    def __init__(self, model: F1NN):
        self.cfg = model.cfg
        self.blocks = [self._block(b) for b in model.enc_history.blocks]
        self.fusion = _fold(model.fusion[0], model.fusion[1])
        self.position = model.position.detach()[0].T.contiguous()  # (L, C)
        self.attention = model.attention
        self.norm = model.norm
        self.target = _fold(model.target_proj)
        self.head = model.head
        self._pool: torch.Tensor | None = None

    def pool_matrix(self, n: int) -> torch.Tensor:
        """(tokens, n): row t averages samples t·pool … (t+1)·pool − 1 (fewer in a last, short one)."""
        if self._pool is None or self._pool.shape[1] != n:
            pool = self.cfg.pool
            idx = torch.arange(n) // pool
            m = torch.zeros(int(idx[-1]) + 1, n)
            m[idx, torch.arange(n)] = 1.0
            self._pool = m / m.sum(1, keepdim=True)
        return self._pool

    @staticmethod
    def _block(block: ResidualBlock):
        skip = None if isinstance(block.skip, torch.nn.Identity) else _fold(block.skip)
        return _fold(block.conv1, block.bn1), _fold(block.conv2, block.bn2), skip

    @torch.inference_mode()
    def __call__(self, history: torch.Tensor, fut_tm: torch.Tensor) -> torch.Tensor:
        x = history
        for c1, c2, skip in self.blocks:
            y = _conv(torch.relu(_conv(x, c1)), c2)
            x = torch.relu(y + (x if skip is None else _conv(x, skip)))
        z = torch.relu(_conv(torch.cat([x, fut_tm], dim=1) + self.position, self.fusion))
        zt = self.pool_matrix(z.shape[1]) @ z  # (tokens, L) @ (B, L, C): average pooling
        a, _ = self.attention(zt, zt, zt, need_weights=False)
        pooled = self.norm(zt + a).flatten(1)
        tgt = _conv(fut_tm[:, : self.cfg.target], self.target).transpose(1, 2).flatten(1)
        return self.head(torch.cat([pooled, tgt], dim=1))

    @torch.inference_mode()
    def encode_future(self, model: F1NN, future: torch.Tensor) -> torch.Tensor:
        """The future windows' encoding, time-major (B, F, C), batched through torch."""
        return model.encode_future(future).transpose(1, 2).contiguous()
