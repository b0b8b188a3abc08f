import pytest
import torch

from racebench.f1nn.checkpoint import save_checkpoint
from racebench.f1nn.crossval import Fold, fold_meta
from racebench.f1nn.train import train_model

from .helpers import expert_track, tiny_config


@pytest.fixture(scope="session", autouse=True)
def _one_thread():
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_tracks():
    return {"Alpha": expert_track("Alpha"), "Beta": expert_track("Beta", lobes=4, radius_m=120.0),
            "Gamma": expert_track("Gamma", lobes=5, amp=0.15, radius_m=180.0)}


@pytest.fixture(scope="session")
def tiny_checkpoints(tiny_tracks, tmp_path_factory):
    """A checkpoint dir like the shipped one: fold 0 holds Gamma out, 'all' saw everything."""
    root = tmp_path_factory.mktemp("ckpts")
    out = {}
    for variant in ("study", "residual", "direct"):
        cfg = tiny_config(variant=variant)
        for fold in (Fold(0, ("Alpha",), ("Beta",), ("Gamma",)), Fold("all", ("Alpha", "Gamma"), ("Beta",), ())):
            res = train_model([tiny_tracks[n].lap() for n in fold.train], [tiny_tracks[n].lap() for n in fold.val], cfg)
            name = f"{variant}-{'all' if fold.index == 'all' else 'fold0'}.pt"
            out[name] = save_checkpoint(root / name, res.model, fold_meta(fold, tiny_tracks, cfg, res, "test", {}))
    return root
