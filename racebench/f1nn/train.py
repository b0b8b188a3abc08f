"""Training one F1-NN: fixed seed, deterministic on CPU, best epoch by validation loss.

Windows are cut from every training lap every ``stride`` samples (a new random phase each epoch);
mirrored copies of the laps are added if asked for. The history's line channel gets
noise during training (a random offset per window plus white noise, ``history_noise_m``), and in
a share ``history_dropout`` of the windows its oldest part is zeroed: the network learns to
recover from its own errors and to start from the centre-line history of inference, instead of
only continuing a perfect history. The validation loss is the same loss on the validation laps' windows (teacher forcing,
stride T), evaluated after each epoch; the weights of the best epoch are kept.

The ``direct`` variant (:mod:`racebench.f1nn.lapnet`) trains on crops of whole laps instead of
windows, with the squared error of d; its validation loss is taken over whole validation laps
(:func:`_train_direct`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import torch

from racebench.f1nn.config import AUGMENTATIONS, TrainConfig
from racebench.f1nn.features import LENGTH_SCALE_M, LapArrays, training_windows
from racebench.f1nn.lapnet import LapNet, LapNetConfig, lap_features, lap_loss, member_forward
from racebench.f1nn.model import F1NN, ModelConfig, f1nn_loss

@dataclass
class TrainResult:
    model: F1NN
    history: list[dict[str, float]] = field(default_factory=list)
    """Per epoch: epoch, train_loss, val_loss."""
    best_epoch: int = 0


def augmented(laps: list[LapArrays], augment: tuple[str, ...]) -> list[LapArrays]:
    """``laps`` plus their mirrored copies if asked for."""
    bad = [a for a in augment if a not in AUGMENTATIONS]
    if bad:
        raise ValueError(f"unknown augmentation {bad[0]!r} (known: {', '.join(AUGMENTATIONS)})")
    out = list(laps)
    if "mirror" in augment:
        out += [lap.mirrored() for lap in laps]
    return out


def build_model(cfg: TrainConfig) -> F1NN | LapNet:
    if cfg.variant == "direct":
        return LapNet(lapnet_config(cfg))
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
        return (_train_direct if cfg.variant == "direct" else _train)(train, val, cfg, on_epoch)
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


def lapnet_config(cfg: TrainConfig) -> LapNetConfig:
    return LapNetConfig(channels=cfg.channels, dilations=cfg.dilations, kappa_smooth=cfg.kappa_smooth,
                        members=cfg.members, symmetric=cfg.symmetric, corridor=cfg.corridor)


def _lap_data(laps: list[LapArrays], net: LapNetConfig) -> list[tuple[np.ndarray, np.ndarray]]:
    """(features (C, N), scaled expert line (N,)) per lap."""
    return [(lap_features(lap.kappa_radpm, lap.w_left_m, lap.w_right_m, net.kappa_smooth),
             (lap.d_expert_m / LENGTH_SCALE_M).astype(np.float32)) for lap in laps]


def _train_direct(train, val, cfg: TrainConfig, on_epoch) -> TrainResult:
    """The direct network: each member from its own seed; an epoch cuts every training lap into
    crops of ``cfg.crop`` samples at a random phase; the validation loss is the loss on the whole
    validation laps; each member keeps its best epoch or its last (``cfg.keep``; the history is the
    members' mean)."""
    net = lapnet_config(cfg)
    data, val_data = _lap_data(augmented(train, cfg.augment), net), _lap_data(val, net)
    model = LapNet(net)
    result = TrainResult(model)
    rows = []
    for k, member in enumerate(model.members):
        torch.manual_seed(cfg.seed + k)
        member.load_state_dict(type(member)(net).state_dict())  # this member's own seeded initial weights
        hist, best_epoch = _train_member(member, data, val_data, cfg, np.random.default_rng(cfg.seed + k), net.reach)
        rows.append(hist)
        result.best_epoch = max(result.best_epoch, best_epoch)
    for e in range(cfg.epochs):
        row = {"epoch": e + 1, **{key: float(np.mean([h[e][key] for h in rows])) for key in ("train_loss", "val_loss")}}
        result.history.append(row)
        if on_epoch:
            on_epoch(row)
    model.eval()
    return result


def _train_member(member, data, val_data, cfg: TrainConfig, rng, reach: int) -> tuple[list[dict], int]:
    opt = torch.optim.AdamW(member.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    crops_per_epoch = sum(max(1, len(y) // cfg.crop) for _, y in data)
    steps_per_epoch = -(-crops_per_epoch // cfg.crop_batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=cfg.epochs * steps_per_epoch + 1)
    offsets = np.arange(-reach, cfg.crop + reach)
    history, best = [], (np.inf, None, 0)
    for epoch in range(1, cfg.epochs + 1):
        crops = [(i, start) for i, (_, y) in enumerate(data)
                 for start in rng.integers(len(y)) + np.arange(max(1, len(y) // cfg.crop)) * cfg.crop]
        order = rng.permutation(len(crops))
        member.train()
        total = 0.0
        for b in range(0, len(order), cfg.crop_batch):
            pick = [crops[j] for j in order[b: b + cfg.crop_batch]]
            x = torch.from_numpy(np.stack([data[i][0][:, (s + offsets) % data[i][0].shape[1]] for i, s in pick]))
            y = torch.from_numpy(np.stack([data[i][1][(s + offsets[reach:-reach]) % len(data[i][1])] for i, s in pick]))
            opt.zero_grad(set_to_none=True)
            loss = lap_loss(member_forward(member, x, cfg.symmetric), y, cfg.loss)
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(pick)
        row = {"epoch": epoch, "train_loss": total / len(crops),
               "val_loss": _lap_val_loss(member, val_data, reach, cfg.symmetric, cfg.loss) if val_data else float("nan")}
        history.append(row)
        score = row["val_loss"] if val_data else row["train_loss"]
        if cfg.keep == "best" and score < best[0]:
            best = (score, copy.deepcopy(member.state_dict()), epoch)
    if cfg.keep == "last":
        return history, cfg.epochs
    member.load_state_dict(best[1])
    return history, best[2]


@torch.no_grad()
def _lap_val_loss(member, val_data, reach: int, symmetric: bool = False, loss: str = "mse") -> float:
    """The loss over whole validation laps (padded periodically), sample-weighted."""
    member.eval()
    total = count = 0
    for x, y in val_data:
        idx = np.arange(-reach, len(y) + reach) % len(y)
        total += float(lap_loss(member_forward(member, torch.from_numpy(np.ascontiguousarray(x[:, idx]))[None], symmetric),
                                torch.from_numpy(y)[None], loss)) * len(y)
        count += len(y)
    return total / count
