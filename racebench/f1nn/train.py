"""Training one F1-NN: fixed seed, deterministic on CPU, best epoch by validation loss.

Windows are cut from every training lap every ``stride`` samples (a new random phase each epoch);
augmented copies of the laps (mirror, reverse) are added. The history's line channel gets
noise during training (a random offset per window plus white noise, ``history_noise_m``), and in
a share ``history_dropout`` of the windows its oldest part is zeroed: the network learns to
recover from its own errors and to start from the centre-line history of inference, instead of
only continuing a perfect history. The validation loss is the same loss on the validation laps' windows (teacher forcing,
stride T), evaluated after each epoch; the weights of the best epoch are kept.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import torch

from racebench.f1nn.config import AUGMENTATIONS, TrainConfig
from racebench.f1nn.features import LENGTH_SCALE_M, LapArrays, training_windows
from racebench.f1nn.model import F1NN, ModelConfig, f1nn_loss

@dataclass
class TrainResult:
    model: F1NN
    history: list[dict[str, float]] = field(default_factory=list)
    """Per epoch: epoch, train_loss, val_loss."""
    best_epoch: int = 0


def augmented(laps: list[LapArrays], augment: tuple[str, ...]) -> list[LapArrays]:
    """``laps`` plus their mirrored and/or reversed copies (and both, when both are asked)."""
    bad = [a for a in augment if a not in AUGMENTATIONS]
    if bad:
        raise ValueError(f"unknown augmentation {bad[0]!r} (known: {', '.join(AUGMENTATIONS)})")
    out = list(laps)
    if "mirror" in augment:
        out += [lap.mirrored() for lap in laps]
    if "reverse" in augment:
        out += [lap.reversed() for lap in out]
    return out


def build_model(cfg: TrainConfig) -> F1NN:
    geo = 3 + (cfg.variant == "residual")
    return F1NN(ModelConfig(history_channels=geo + 1, future_channels=geo, history=cfg.history,
                            future=cfg.future, target=cfg.target, channels=cfg.channels, hidden=cfg.hidden))


def train_model(train: list[LapArrays], val: list[LapArrays], cfg: TrainConfig,
                on_epoch: Callable[[dict], None] | None = None) -> TrainResult:
    """Train on ``train`` (augmented per ``cfg``), select the epoch on ``val`` (if any)."""
    torch.manual_seed(cfg.seed)
    torch.use_deterministic_algorithms(True)
    threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        return _train(train, val, cfg, on_epoch)
    finally:
        torch.set_num_threads(threads)


def _train(train, val, cfg: TrainConfig, on_epoch) -> TrainResult:
    rng = np.random.default_rng(cfg.seed)
    w = cfg.windows
    laps = augmented(train, cfg.augment)
    model = build_model(cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps_per_epoch = _n_windows(laps, cfg.stride) // cfg.batch + 1
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=cfg.epochs * steps_per_epoch + 1)
    val_data = [torch.from_numpy(a) for a in training_windows(val, cfg.variant, w, stride=w.target)] if val else None
    result = TrainResult(model)
    best = (np.inf, None)
    noise = cfg.history_noise_m / LENGTH_SCALE_M
    for epoch in range(1, cfg.epochs + 1):
        hist, fut, tgt = training_windows(laps, cfg.variant, w, stride=cfg.stride, offset=int(rng.integers(cfg.stride)))
        order = rng.permutation(len(hist))
        if cfg.history_dropout > 0:
            cut = rng.integers(1, w.history + 1, len(hist)) * (rng.random(len(hist)) < cfg.history_dropout)
            hist[np.arange(w.history)[None, :] < cut[:, None], -1] = 0.0
        if noise > 0:
            hist[:, :, -1] += (noise * rng.standard_normal((len(hist), 1))
                               + 0.5 * noise * rng.standard_normal((len(hist), w.history))).astype(np.float32)
        hist, fut, tgt = (torch.from_numpy(a[order]) for a in (hist, fut, tgt))
        model.train()
        total, count = 0.0, 0
        for i in range(0, len(hist) - cfg.batch // 2, cfg.batch):  # drop a tiny last batch (BN)
            sl = slice(i, i + cfg.batch)
            opt.zero_grad(set_to_none=True)
            loss = f1nn_loss(model(hist[sl], fut[sl]) * LENGTH_SCALE_M, tgt[sl] * LENGTH_SCALE_M)
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(tgt[sl])
            count += len(tgt[sl])
        row = {"epoch": epoch, "train_loss": total / max(count, 1),
               "val_loss": evaluate_loss(model, val_data) if val_data else float("nan")}
        result.history.append(row)
        score = row["val_loss"] if val_data else row["train_loss"]
        if score < best[0]:
            best = (score, copy.deepcopy(model.state_dict()))
            result.best_epoch = epoch
        if on_epoch:
            on_epoch(row)
    model.load_state_dict(best[1])
    model.eval()
    return result


@torch.no_grad()
def evaluate_loss(model: F1NN, data, batch: int = 512) -> float:
    """The loss on teacher-forced windows (history, future, target), eval mode."""
    model.eval()
    hist, fut, tgt = data
    total = 0.0
    for i in range(0, len(hist), batch):
        sl = slice(i, i + batch)
        total += float(f1nn_loss(model(hist[sl], fut[sl]) * LENGTH_SCALE_M, tgt[sl] * LENGTH_SCALE_M)) * len(tgt[sl])
    return total / len(hist)


def _n_windows(laps: list[LapArrays], stride: int) -> int:
    return sum(-(-lap.n // stride) for lap in laps)
