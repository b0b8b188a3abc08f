"""Leave-track-out cross-validation: folds that hold out 3 tracks each, every track at least once.

The track names are shuffled with the seed and cut into folds of ``held_out`` tracks; the last
fold is topped up from the start of the order (13 tracks → 5 folds, two tracks held out twice).
Within a fold, ``n_val`` of the remaining tracks validate (loss curve, best epoch) and the rest
train. A track is scored by the first fold that holds it out: the same checkpoint the ``f1nn``
initializer picks for it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from racebench.f1nn.checkpoint import Checkpoint
from racebench.f1nn.data import F1_WIDTH_M, ExpertTrack
from racebench.f1nn.features import median_width_m
from racebench.f1nn.inference import predict_track
from racebench.f1nn.train import TrainConfig, TrainResult, train_model


@dataclass(frozen=True)
class Fold:
    index: int | str
    """0, 1, … or ``"all"``."""
    train: tuple[str, ...]
    val: tuple[str, ...]
    held_out: tuple[str, ...]

    @property
    def seen(self) -> tuple[str, ...]:
        return tuple(sorted(self.train + self.val))


def make_folds(names: list[str], held_out: int = 3, n_val: int = 2, seed: int = 0) -> list[Fold]:
    """Deterministic leave-``held_out``-tracks-out folds over ``names``."""
    order = [names[i] for i in np.random.default_rng(seed).permutation(len(names))]
    n_folds = -(-len(order) // held_out)
    folds = []
    for k in range(n_folds):
        test = [order[(k * held_out + j) % len(order)] for j in range(held_out)]
        rest = [t for t in order[(k + 1) * held_out:] + order[: (k + 1) * held_out] if t not in test]
        folds.append(Fold(k, tuple(sorted(rest[n_val:])), tuple(sorted(rest[:n_val])), tuple(sorted(test))))
    return folds


def all_tracks_fold(names: list[str], n_val: int = 2, seed: int = 0) -> Fold:
    """Every track seen: ``n_val`` of them validate (best epoch), the rest train."""
    order = [names[i] for i in np.random.default_rng(seed + 1).permutation(len(names))]
    return Fold("all", tuple(sorted(order[n_val:])), tuple(sorted(order[:n_val])), ())


def train_fold(fold: Fold, tracks: dict[str, ExpertTrack], cfg: TrainConfig, on_epoch=None) -> TrainResult:
    return train_model([tracks[n].lap() for n in fold.train], [tracks[n].lap() for n in fold.val], cfg, on_epoch)


def fold_meta(fold: Fold, tracks: dict[str, ExpertTrack], cfg: TrainConfig, result: TrainResult,
              dataset_hash: str, metrics: dict) -> dict:
    """The metadata of a fold's checkpoint (see :mod:`racebench.f1nn.checkpoint`)."""
    widths = [median_width_m(tracks[n].track.w_left_m, tracks[n].track.w_right_m) for n in fold.train]
    windows = {} if cfg.variant == "direct" else \
        {"windows": {"history": cfg.history, "future": cfg.future, "target": cfg.target}}
    return {
        "variant": cfg.variant, **windows, "train": cfg.to_dict(), "fold": fold.index,
        "trained_on": list(fold.train), "validated_on": list(fold.val),
        "seen": list(fold.seen), "held_out": list(fold.held_out), "dataset_hash": dataset_hash,
        "width_range_m": [float(min(widths)), float(max(widths))],
        "fingerprints": {n: tracks[n].fingerprint() for n in tracks},
        "metrics": metrics, "output_gain": 1.0, "best_epoch": result.best_epoch, "loss_history": result.history,
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def fit_gain(ckpt: Checkpoint, tracks: list[ExpertTrack], width_m: float = F1_WIDTH_M,
             bounds: tuple[float, float] = (0.0, 1.5)) -> float:
    """Least-squares gain g of the network's line on ``tracks`` (validation): minimizes
    Σ (base + g·line − expert)² with base = mc (residual) or 0 (study); clipped to ``bounds``."""
    num = den = 0.0
    for et in tracks:
        base = et.d_mc_m if ckpt.variant == "residual" else 0.0
        line = predict_track(ckpt, et.track, width_m, et.d_mc_m, gain=1.0).d_m - base
        num += float(np.sum(line * (et.d_expert_m - base)))
        den += float(np.sum(line * line))
    return float(np.clip(num / den, *bounds)) if den > 0 else 1.0


def score(ckpt: Checkpoint, et: ExpertTrack, width_m: float = F1_WIDTH_M) -> dict[str, float]:
    """RMSE and MAE [m] of the predicted line against the expert line, and of cl and mc."""
    d = predict_track(ckpt, et.track, width_m, et.d_mc_m).d_m
    return {**line_errors(d, et.d_expert_m, "f1nn"), **line_errors(np.zeros_like(d), et.d_expert_m, "cl"),
            **line_errors(et.d_mc_m, et.d_expert_m, "mc")}


def line_errors(d_m: np.ndarray, expert_m: np.ndarray, label: str) -> dict[str, float]:
    err = np.asarray(d_m) - np.asarray(expert_m)
    return {f"{label}_rmse_m": float(np.sqrt(np.mean(err ** 2))), f"{label}_mae_m": float(np.mean(np.abs(err)))}
