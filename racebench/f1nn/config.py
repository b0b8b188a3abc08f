"""What decides a training run (:class:`TrainConfig`, stored in each checkpoint) and the augmentations.

Plain data without torch, so that ``bench train``'s options (defaults, choices) are defined
without importing the network: :mod:`racebench.f1nn.train` does the training.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from racebench.f1nn.features import Windows

LOSSES = ("mse", "l1")
"""The direct variant's training losses (:attr:`TrainConfig.loss`)."""
KEEPS = ("best", "last")
"""Which epoch's weights a direct member keeps (:attr:`TrainConfig.keep`)."""

AUGMENTATIONS = ("mirror",)
"""Copies of the training laps that may be added: the mirror image (:meth:`LapArrays.mirrored`),
whose expert line is the mirrored line. A lap driven the other way round is *not* augmentation:
its expert line is not the reversed line (braking zones become exits), docs/f1nn.md."""


@dataclass(frozen=True)
class TrainConfig:
    """Everything that decides a training run (stored in each checkpoint)."""

    variant: str = "residual"
    history: int = 100
    future: int = 100
    target: int = 50
    channels: int = 16
    hidden: int = 128
    epochs: int = 10
    batch: int = 128
    lr: float = 2e-3
    weight_decay: float = 1e-4
    stride: int = 8
    augment: tuple[str, ...] = ()
    history_noise_m: float = 0.5
    history_dropout: float = 0.3
    """Share of windows whose oldest c ~ U{1..H} history line samples are zeroed, as in the first
    steps of inference, which start from a centre-line (zero) history."""
    seed: int = 0
    threads: int = 1
    crop: int = 512
    """direct: training crops of this many outputs (plus the network's reach each side) [samples]."""
    crop_batch: int = 16
    """direct: crops per optimizer step."""
    dilations: tuple[int, ...] = (1, 2, 4, 8, 16, 32, 64)
    """direct: one residual convolution (kernel 3) per dilation."""
    kappa_smooth: tuple[float, ...] = ()
    """direct: σ [samples] of the smoothed-κ input channels."""
    members: int = 1
    """direct: networks trained from seeds seed, seed + 1, …, their lines averaged."""
    symmetric: bool = False
    """direct: mirror-equivariant network, d = (f(x) − f(mirror x)) / 2."""
    corridor: bool = False
    """direct: corridor-aware output, d = corridor centre + tanh(y) × (half width − 1.25 m)."""
    loss: str = "mse"
    """direct: the training loss on d, ``mse`` or ``l1`` (mean absolute error)."""
    keep: str = "best"
    """direct: which weights a member keeps: ``best`` (the epoch with the lowest validation loss) or
    ``last`` (the end of the one-cycle schedule, where the learning rate has decayed to ~0)."""

    @property
    def windows(self) -> Windows:
        return Windows(self.history, self.future, self.target)

    def to_dict(self) -> dict:
        d = asdict(self)
        for key in ("augment", "dilations", "kappa_smooth"):
            d[key] = list(d[key])
        return d


VARIANT_DEFAULTS = {"direct": dict(channels=32, lr=3e-3, epochs=100, augment=("mirror",), corridor=True,
                                   members=3, keep="last")}
"""Where a variant's defaults differ from :class:`TrainConfig`'s (those of the autoregressive ones). The
direct ones are those of its shipped checkpoints: corridor-aware output, 100 epochs, the weights at
the schedule's end, three members; chosen on the validation tracks (docs/f1nn.md, "The shipped
checkpoints" and "Third round")."""


def train_config(variant: str, **options) -> TrainConfig:
    """The training configuration of ``variant``: its defaults, then ``options`` that are not None."""
    return TrainConfig(**{**VARIANT_DEFAULTS.get(variant, {}), **{k: v for k, v in options.items() if v is not None},
                          "variant": variant})
