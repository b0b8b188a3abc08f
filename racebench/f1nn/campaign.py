"""A whole training campaign: every cross-validation fold plus the all-tracks model.

Writes to ``out_dir``: ``<variant>-fold<k>.pt`` and ``<variant>-all.pt`` (checkpoints),
``<variant>-losses.csv`` / ``.png`` (train and validation loss per epoch and fold),
``<variant>-heldout.csv`` (per held-out track: RMSE/MAE of cl, mc and f1nn against the expert
line) and ``<variant>-summary.json``.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from racebench.f1nn.checkpoint import load_checkpoint, save_checkpoint
from racebench.f1nn.crossval import Fold, all_tracks_fold, fold_meta, make_folds, score, train_fold
from racebench.f1nn.data import ExpertTrack, dataset_hash
from racebench.f1nn.train import TrainConfig

LABELS = ("cl", "mc", "f1nn")


@dataclass
class CampaignResult:
    checkpoints: list[Path] = field(default_factory=list)
    held_out: dict[str, dict[str, float]] = field(default_factory=dict)
    """track → {fold, <label>_rmse_m, <label>_mae_m}."""
    files: list[Path] = field(default_factory=list)
    seconds: float = 0.0

    def table(self) -> dict[str, tuple[float, float, float, float]]:
        """label → (mean RMSE, std RMSE, mean MAE, std MAE) over the held-out tracks [m]."""
        out = {}
        for lab in LABELS:
            r = np.array([row[f"{lab}_rmse_m"] for row in self.held_out.values()])
            m = np.array([row[f"{lab}_mae_m"] for row in self.held_out.values()])
            out[lab] = (float(r.mean()), float(r.std()), float(m.mean()), float(m.std()))
        return out


def run_campaign(tracks: dict[str, ExpertTrack], cfg: TrainConfig, out_dir: Path | str, *,
                 directory: Path | str | None = None, folds: list[int] | None = None, all_tracks: bool = True,
                 on_epoch: Callable[[str, dict], None] | None = None) -> CampaignResult:
    """Train the folds (all, or the listed indices) and the all-tracks model; score held-out tracks."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = sorted(tracks)
    digest = dataset_hash(names, directory)
    plan: list[Fold] = [f for f in make_folds(names, seed=cfg.seed) if folds is None or f.index in folds]
    if all_tracks:
        plan.append(all_tracks_fold(names, seed=cfg.seed))
    res = CampaignResult()
    t0 = time.perf_counter()
    curves = []
    for fold in plan:
        tr = train_fold(fold, tracks, cfg, (lambda row, f=fold: on_epoch(str(f.index), row)) if on_epoch else None)
        curves += [{"fold": fold.index, **row} for row in tr.history]
        path = out / f"{cfg.variant}-{'all' if fold.index == 'all' else f'fold{fold.index}'}.pt"
        meta = fold_meta(fold, tracks, cfg, tr, digest, {})
        save_checkpoint(path, tr.model, meta)
        ckpt = load_checkpoint(path)
        metrics = {}
        for name in fold.held_out:
            s = score(ckpt, tracks[name])
            metrics[name] = s
            res.held_out.setdefault(name, {"fold": fold.index, **s})
        meta["metrics"] = {"held_out": metrics, "val_loss": tr.history[tr.best_epoch - 1]["val_loss"],
                           "train_loss": tr.history[tr.best_epoch - 1]["train_loss"]}
        save_checkpoint(path, tr.model, meta)
        res.checkpoints.append(path)
    res.seconds = time.perf_counter() - t0
    res.files += write_curves(curves, out / f"{cfg.variant}-losses", cfg.variant)
    res.files.append(write_heldout(res.held_out, out / f"{cfg.variant}-heldout.csv"))
    summary = out / f"{cfg.variant}-summary.json"
    summary.write_text(json.dumps({"config": cfg.to_dict(), "dataset_hash": digest, "seconds": res.seconds,
                                   "table": res.table() if res.held_out else {}, "held_out": res.held_out},
                                  indent=1) + "\n")
    res.files.append(summary)
    return res


def write_heldout(rows: dict[str, dict], path: Path) -> Path:
    cols = ["track", "fold"] + [f"{lab}_{m}_m" for lab in LABELS for m in ("rmse", "mae")]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for name in sorted(rows):
            w.writerow([name, rows[name]["fold"]] + [f"{rows[name][c]:.4f}" for c in cols[2:]])
    return path


def write_curves(curves: list[dict], stem: Path, variant: str) -> list[Path]:
    """Loss curves as CSV (fold, epoch, train_loss, val_loss) and PNG (one line per fold)."""
    csv_path = stem.with_suffix(".csv")
    with csv_path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, ["fold", "epoch", "train_loss", "val_loss"])
        w.writeheader()
        for row in curves:
            w.writerow({k: (f"{v:.5f}" if isinstance(v, float) else v) for k, v in row.items()})
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    folds = sorted({str(r["fold"]) for r in curves})
    for i, fold in enumerate(folds):
        rows = [r for r in curves if str(r["fold"]) == fold]
        ep = [r["epoch"] for r in rows]
        color = f"C{i}"
        ax.plot(ep, [r["train_loss"] for r in rows], color=color, label=f"fold {fold} train")
        ax.plot(ep, [r["val_loss"] for r in rows], color=color, ls="--", label=f"fold {fold} val")
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss  0.5(1−cos) + 0.5·mean‖p−g‖₂  [m]")
    ax.set_title(f"F1-NN {variant}: training (solid) and validation (dashed) loss")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    png = stem.with_suffix(".png")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return [csv_path, png]
