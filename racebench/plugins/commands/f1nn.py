"""``bench train``: F1-NN training (a ``racebench_commands`` plugin over :mod:`racebench.f1nn`).

The options come from light modules (:mod:`racebench.f1nn.config`, :mod:`racebench.f1nn.features`);
torch and the training code are imported when the command runs, so ``bench --help`` stays fast.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import click
from rich.console import Console
from rich.table import Table

from racebench import hookimpl, limits
from racebench.data import cache_dir
from racebench.errors import InputError
from racebench.f1nn.config import AUGMENTATIONS, KEEPS, LOSSES, VARIANT_DEFAULTS, TrainConfig, train_config
from racebench.f1nn.features import VARIANTS
from racebench.harness.progress import Steps

DEFAULTS = TrainConfig()


def _augment(value: str | None) -> tuple[str, ...] | None:
    if value is None:
        return None
    parts = tuple(p for p in value.replace("+", ",").split(",") if p and p != "none")
    bad = [p for p in parts if p not in AUGMENTATIONS]
    if bad:
        raise click.BadParameter(f"unknown augmentation '{bad[0]}' (known: none, {', '.join(AUGMENTATIONS)})")
    return parts


def _check_windows(history: int, future: int, target: int, noise_m: float) -> None:
    """Window lengths within :data:`limits.MAX_F1NN_WINDOW`, T ≤ F, a finite noise (before any data is read)."""
    for option, value in (("--history", history), ("--future", future), ("--target", target)):
        limits.check_count(value, limits.MAX_F1NN_WINDOW, f"{option} [samples]", "MAX_F1NN_WINDOW")
    if target > future:
        raise InputError(f"--target {target} must be ≤ --future {future}")
    if not math.isfinite(noise_m) or noise_m > limits.MAX_F1NN_NOISE_M:
        raise InputError(f"--noise {noise_m}: must be a finite number of metres ≤ {limits.MAX_F1NN_NOISE_M:g} "
                         f"(racebench.limits.MAX_F1NN_NOISE_M)")


def _check_folds(folds: tuple[int, ...], n_folds: int, n_tracks: int) -> None:
    """Each ``--fold`` one of the dataset's folds (never silently the all-tracks model)."""
    bad = [f for f in folds if not 0 <= f < n_folds]
    if bad:
        raise InputError(f"--fold {bad[0]}: the {n_tracks} dataset tracks make folds 0 to {n_folds - 1}")


def _check_stride(stride: int, tracks: dict) -> None:
    """A stride no longer than the shortest lap, so that every lap gives training windows."""
    name, samples = min(((n, t.track.n_points) for n, t in tracks.items()), key=lambda p: p[1])
    if stride > samples:
        raise InputError(f"--stride {stride}: longer than the shortest dataset lap ({name}, {samples} samples): "
                         f"its laps would give no training windows")


@click.command("train")
@click.option("--variant", type=click.Choice(VARIANTS + ("all",)), default="all", show_default=True,
              help="the model variant to train (docs/f1nn.md); all: each of them")
@click.option("--history", type=click.IntRange(1), default=DEFAULTS.history, show_default=True,
              help=f"history window [2 m samples] (at most {limits.MAX_F1NN_WINDOW}, as --future and --target)")
@click.option("--future", type=click.IntRange(1), default=DEFAULTS.future, show_default=True, help="future window [samples]")
@click.option("--target", type=click.IntRange(1), default=DEFAULTS.target, show_default=True, help="target window T ≤ future [samples]")
@click.option("--epochs", type=click.IntRange(1), default=None,
              help=f"passes over the training laps (default: {DEFAULTS.epochs}; "
                   f"direct: {VARIANT_DEFAULTS['direct']['epochs']})")
@click.option("--stride", type=click.IntRange(1), default=DEFAULTS.stride, show_default=True, help="training windows every N samples")
@click.option("--augment", default=None,
              help="none or mirror (default: none; direct: mirror); a lap driven the other way round "
                   "is no augmentation (its expert line is not the reversed line)")
@click.option("--noise", "history_noise_m", type=click.FloatRange(0), default=DEFAULTS.history_noise_m, show_default=True, help="history line noise [m]")
@click.option("--seed", type=int, default=DEFAULTS.seed, show_default=True,
              help="random seed of the initial weights and the shuffling")
@click.option("--fold", "folds", type=int, multiple=True, help="train only these folds (default: all)")
@click.option("--no-all-tracks", is_flag=True, help="skip the all-tracks model")
@click.option("--dataset", "dataset_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="dataset folder (default: $RACEBENCH_DATASET or <cache>/datasets/f1-expert)")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="output folder (default: <cache>/f1nn/train)")
@click.option("--corridor-output/--plain-output", default=None,
              help="direct: d = corridor centre + tanh(y) × (half width − 1.25 m), never outside, or d = the "
                   "network's output (default: corridor, as the shipped checkpoints; docs/f1nn.md)")
@click.option("--members", type=click.IntRange(1), default=None,
              help="direct: networks per model from seeds seed, seed + 1, …, their lines averaged (default: 3, as shipped)")
@click.option("--symmetric", is_flag=True, default=None,
              help="direct: a mirror-equivariant network, d = (f(x) − f(mirror x)) / 2 (twice the work per line)")
@click.option("--loss", type=click.Choice(LOSSES), default=None,
              help="direct: mean squared (mse, the default) or absolute (l1) error of d")
@click.option("--keep", type=click.Choice(KEEPS), default=None,
              help="direct: the weights of the epoch with the lowest validation loss (best) or of the "
                   "schedule's end (last; the default, as shipped)")
@click.option("--install", is_flag=True, help="copy the checkpoints into the package (racebench/f1nn/checkpoints)")
def train(variant, history, future, target, epochs, stride, augment, history_noise_m, seed, folds,
          no_all_tracks, dataset_dir, out_dir, corridor_output, symmetric, members, loss, keep, install):
    """Train F1-NN (leave-3-tracks-out folds + all tracks) and score every held-out track."""
    import torch

    from racebench.f1nn.campaign import run_campaign
    from racebench.f1nn.crossval import make_folds
    from racebench.f1nn.data import F1_WIDTH_M, dataset_names, load_expert_tracks
    from racebench.f1nn.select import CHECKPOINT_DIR

    console = Console()
    _check_windows(history, future, target, history_noise_m)
    names = dataset_names(dataset_dir)
    if len(names) < 6:
        raise InputError(f"{dataset_dir or 'the dataset folder'}: {len(names)} dataset tracks; "
                         f"leave-3-out training needs ≥ 6 (run 'bench dataset build')")
    _check_folds(folds, len(make_folds(names, seed=seed)), len(names))
    out = out_dir or cache_dir() / "f1nn" / "train"
    torch.set_num_threads(1)
    console.print(f"loading {len(names)} dataset tracks and their mc lines …")
    tracks = {t.name: t for t in load_expert_tracks(names, dataset_dir, F1_WIDTH_M)}
    _check_stride(stride, tracks)
    variants = VARIANTS if variant == "all" else (variant,)
    n_models = (len(folds) if folds else len(make_folds(names, seed=seed))) + (0 if no_all_tracks else 1)
    for v in variants:
        cfg = train_config(v, history=history, future=future, target=target, epochs=epochs, stride=stride,
                           augment=_augment(augment), history_noise_m=history_noise_m, seed=seed,
                           corridor=corridor_output, symmetric=symmetric, members=members, loss=loss, keep=keep)
        with Steps(console, n_models * cfg.epochs, v, every=cfg.epochs) as steps:  # in a log: a line per model

            def on_epoch(fold, row):
                what = f"{v} fold {fold}: train {row['train_loss']:.3f} val {row['val_loss']:.3f}"
                steps.now(what)
                steps.done(what)

            res = run_campaign(tracks, cfg, out, directory=dataset_dir, folds=list(folds) or None,
                               all_tracks=not no_all_tracks, on_epoch=on_epoch)
        if res.held_out:
            table = Table(title=f"F1-NN {v}: held-out tracks ({len(res.held_out)}), metres vs the expert line")
            for col in ("line", "RMSE", "MAE"):
                table.add_column(col)
            for lab, (r, rs, m, ms) in res.table().items():
                table.add_row(lab, f"{r:.2f} ± {rs:.2f}", f"{m:.2f} ± {ms:.2f}")
            console.print(table)
        console.print(f"{v}: {len(res.checkpoints)} checkpoints in {out} ({res.seconds:.0f} s)")
        if install:
            CHECKPOINT_DIR.mkdir(parents=True, exist_ok=True)
            for p in res.checkpoints:
                shutil.copy2(p, CHECKPOINT_DIR / p.name)
            console.print(f"installed into {CHECKPOINT_DIR}")


@hookimpl
def racebench_commands():
    return [train]
