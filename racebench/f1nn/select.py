"""Which checkpoint predicts a track: the leave-track-out rule.

A *dataset track* is one of the tracks the shipped all-tracks checkpoint saw, recognized by name
(``tum:Monza`` or ``Monza``) or, under any other name (a copied CSV), by its fingerprint
(length within 0.2 %, median width and total turning Σ|κ|·ds within 2 %). For a dataset track ``auto`` picks the first
cross-validation fold that held it out; any other track gets the all-tracks checkpoint. An
explicit checkpoint that saw the track is refused with an :class:`InputError`: a track is never
scored by a model that trained or validated on it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench.errors import InputError
from racebench.f1nn.checkpoint import Checkpoint, load_checkpoint
from racebench.f1nn.features import median_width_m
from racebench.track import Track

CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"
AUTO = "auto"


def shipped(variant: str, directory: Path | None = None) -> tuple[Path, list[Path]]:
    """The all-tracks checkpoint and the fold checkpoints of ``variant`` (``<variant>-all.pt``,
    ``<variant>-fold<k>.pt``)."""
    root = directory or CHECKPOINT_DIR
    return root / f"{variant}-all.pt", sorted(root.glob(f"{variant}-fold*.pt"))


def dataset_name(track: Track, ckpt: Checkpoint) -> str | None:
    """The dataset track ``track`` is, per ``ckpt``'s fingerprints, or None."""
    prints = ckpt.meta["fingerprints"]
    base = track.name.split(":", 1)[1] if track.name.startswith("tum:") else track.name
    if base in prints:
        return base
    length, width, turning = fingerprint(track)
    for name, (l_ref, w_ref, t_ref) in prints.items():
        if abs(length - l_ref) <= 0.002 * l_ref and abs(width - w_ref) <= 0.02 * w_ref \
                and abs(turning - t_ref) <= 0.02 * t_ref:
            return name
    return None


def choose(track: Track, variant: str, checkpoint: str = AUTO, directory: Path | None = None) -> Checkpoint:
    """The checkpoint for ``track``: ``auto`` or a file that did not see it (else InputError)."""
    if checkpoint != AUTO:
        ckpt = load_checkpoint(checkpoint, variant)
        name = dataset_name(track, ckpt)
        if name is not None and name in ckpt.seen:
            raise InputError(
                f"{ckpt.path}: trained on {name}; scoring {track.name} with it would break the "
                f"leave-track-out rule (use checkpoint=auto or a fold that held {name} out)")
        return ckpt
    all_path, fold_paths = shipped(variant, directory)
    full = load_checkpoint(all_path, variant)
    name = dataset_name(track, full)
    if name is None:
        return full
    for path in fold_paths:
        ckpt = load_checkpoint(path, variant)
        if name in ckpt.meta["held_out"] and name not in ckpt.seen:
            return ckpt
    raise InputError(f"{all_path.parent}: no '{variant}' fold checkpoint holds out {name}; "
                     f"retrain with 'bench train --install'")


def fingerprint(track: Track) -> list[float]:
    """[length_m, median width_m, total turning Σ|κ|·ds rad]: recognizes a track by its shape."""
    turning = float(np.sum(np.abs(track.kappa_radpm)) * track.step_m)
    return [round(track.length_m, 2), round(median_width_m(track.w_left_m, track.w_right_m), 3), round(turning, 3)]

