"""F1-NN checkpoint files: weights plus the metadata needed to use them correctly.

A checkpoint is a ``torch.save`` dict ``{"format", "version", "meta", "state_dict"}`` with the
weights in float16 (half the size; the predictions move by < 1 mm). ``meta`` holds the variant,
window sizes, model and training hyperparameters, the tracks trained and validated on (``seen``),
the tracks held out, the fold, the dataset hash, the feature scales, the training width range
(domain scaling), track fingerprints and the metrics. :func:`load_checkpoint` checks all of it and
turns any problem into one :class:`InputError` line naming the file.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import torch

from racebench.errors import InputError
from racebench.f1nn.features import KAPPA_SCALE_M, LENGTH_SCALE_M, SAMPLE_STEP_M, VARIANTS, Windows
from racebench.f1nn.lapnet import LapNet, LapNetConfig
from racebench.f1nn.model import F1NN, ModelConfig

FORMAT = "racebench-f1nn"
VERSION = 1
REQUIRED_META = ("variant", "model", "train", "seen", "held_out", "fold", "dataset_hash",
                 "scales", "width_range_m", "fingerprints", "metrics")


def scales() -> dict[str, float]:
    """This version's feature scales; a checkpoint with others is refused."""
    return {"sample_step_m": SAMPLE_STEP_M, "kappa_scale_m": KAPPA_SCALE_M, "length_scale_m": LENGTH_SCALE_M}


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """A loaded, checked checkpoint: the network (eval mode, float32) and its metadata."""

    path: Path
    model: F1NN | LapNet
    meta: dict
    digest: str
    """First 8 hex digits of the file's sha256."""

    @property
    def variant(self) -> str:
        return self.meta["variant"]

    @property
    def windows(self) -> Windows:
        return Windows(**self.meta["windows"])

    @property
    def id(self) -> str:
        """``<file stem>@<sha256 prefix>``: what a run records."""
        return f"{self.path.stem}@{self.digest}"

    @property
    def fold(self) -> str:
        return str(self.meta["fold"])

    @property
    def seen(self) -> list[str]:
        return list(self.meta["seen"])


def save_checkpoint(path: Path | str, model: F1NN | LapNet, meta: dict) -> Path:
    """Write ``model`` with ``meta`` (scales filled in); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {**meta, "scales": scales(), "model": model.cfg.to_dict()}
    state = {k: (v.half() if v.is_floating_point() else v) for k, v in model.state_dict().items()}
    tmp = path.with_suffix(".partial")
    torch.save({"format": FORMAT, "version": VERSION, "meta": meta, "state_dict": state}, tmp)
    tmp.replace(path)
    return path


def load_checkpoint(path: Path | str, variant: str | None = None) -> Checkpoint:
    """The checked checkpoint at ``path``; ``variant`` if given must match. Cached per file state."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such F1-NN checkpoint file")
    st = path.stat()
    ckpt = _load(str(path.resolve()), st.st_mtime_ns, st.st_size)
    if variant is not None and ckpt.variant != variant:
        raise InputError(f"{path}: a '{ckpt.variant}' checkpoint, but variant '{variant}' was asked for")
    return ckpt


@lru_cache(maxsize=32)
def _load(path_s: str, _mtime: int, _size: int) -> Checkpoint:
    path = Path(path_s)
    raw = path.read_bytes()
    try:
        import io

        blob = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as exc:
        raise InputError(f"{path}: not a readable F1-NN checkpoint (corrupt or truncated: "
                         f"{type(exc).__name__})") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise InputError(f"{path}: not an F1-NN checkpoint (format {blob.get('format') if isinstance(blob, dict) else type(blob).__name__!r}, expected {FORMAT!r})")
    if blob.get("version") != VERSION:
        raise InputError(f"{path}: checkpoint version {blob.get('version')!r}, this racebench reads {VERSION}")
    meta, state = blob.get("meta"), blob.get("state_dict")
    if not isinstance(meta, dict) or not isinstance(state, dict):
        raise InputError(f"{path}: checkpoint lacks its metadata or weights")
    missing = [k for k in REQUIRED_META if k not in meta]
    if missing:
        raise InputError(f"{path}: checkpoint metadata lacks {', '.join(missing)}")
    if meta["variant"] not in VARIANTS:
        raise InputError(f"{path}: unknown variant {meta['variant']!r} in the metadata (known: {', '.join(VARIANTS)})")
    if meta["scales"] != scales():
        raise InputError(f"{path}: feature scales {meta['scales']} differ from this version's {scales()}")
    model = _model(path, meta)
    try:
        model.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in state.items()})
    except (RuntimeError, AttributeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: weights do not match the metadata ({first})") from None
    model.eval()
    return Checkpoint(path=path, model=model, meta=meta, digest=hashlib.sha256(raw).hexdigest()[:8])


def _model(path: Path, meta: dict) -> F1NN | LapNet:
    """The (untrained) network that ``meta`` describes, checked against its variant and windows."""
    if meta["variant"] == "direct":
        try:
            return LapNet(LapNetConfig(**meta["model"]))
        except (TypeError, ValueError) as exc:
            raise InputError(f"{path}: bad direct-network metadata ({exc})") from None
    if "windows" not in meta:
        raise InputError(f"{path}: checkpoint metadata lacks windows")
    try:
        windows = Windows(**meta["windows"])
        cfg = ModelConfig(**meta["model"])
    except (TypeError, ValueError) as exc:
        raise InputError(f"{path}: bad windows or model metadata ({exc})") from None
    geo = 3 + (meta["variant"] == "residual")
    if (cfg.history, cfg.future, cfg.target) != (windows.history, windows.future, windows.target) \
            or (cfg.history_channels, cfg.future_channels) != (geo + 1, geo):
        raise InputError(f"{path}: metadata mismatch: windows {meta['windows']} / variant {meta['variant']} "
                         f"do not fit the model (H={cfg.history}, F={cfg.future}, T={cfg.target}, "
                         f"channels {cfg.history_channels}/{cfg.future_channels})")
    return F1NN(cfg)
