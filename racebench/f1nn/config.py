"""What decides a training run (:class:`TrainConfig`, stored in each checkpoint) and the augmentations.

Plain data without torch, so that ``bench train``'s options (defaults, choices) are defined
without importing the network: :mod:`racebench.f1nn.train` does the training.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from racebench.f1nn.features import Windows

AUGMENTATIONS = ("mirror", "reverse")
"""Copies of the training laps that may be added (:meth:`LapArrays.mirrored`, :meth:`LapArrays.reversed`)."""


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

    @property
    def windows(self) -> Windows:
        return Windows(self.history, self.future, self.target)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["augment"] = list(self.augment)
        return d
