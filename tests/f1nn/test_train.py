import numpy as np
import torch

from racebench.f1nn.crossval import make_folds
from racebench.f1nn.features import LENGTH_SCALE_M, training_windows
from racebench.f1nn.model import f1nn_loss
from racebench.f1nn.train import build_model, train_model

from .helpers import tiny_config


def _loss(model, laps, cfg):
    h, f, t = (torch.from_numpy(a) for a in training_windows(laps, cfg.variant, cfg.windows, stride=4))
    model.eval()
    with torch.no_grad():
        return float(f1nn_loss(model(h, f) * LENGTH_SCALE_M, t * LENGTH_SCALE_M))


def test_training_lowers_the_loss(tiny_tracks):
    cfg = tiny_config(variant="study", epochs=3)
    laps = [tiny_tracks["Alpha"].lap()]
    torch.manual_seed(cfg.seed)
    before = _loss(build_model(cfg), laps, cfg)
    res = train_model(laps, [tiny_tracks["Beta"].lap()], cfg)
    after = _loss(res.model, laps, cfg)
    assert after < 0.8 * before
    assert [r["epoch"] for r in res.history] == [1, 2, 3]


def test_training_is_deterministic(tiny_tracks):
    cfg = tiny_config(variant="residual", epochs=1)
    laps = [tiny_tracks["Alpha"].lap()]
    a = train_model(laps, [], cfg).model.state_dict()
    b = train_model(laps, [], cfg).model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_folds_hold_out_every_track_at_least_once():
    names = [f"T{i}" for i in range(13)]
    folds = make_folds(names)
    assert len(folds) == 5 and all(len(f.held_out) == 3 for f in folds)
    assert set().union(*(f.held_out for f in folds)) == set(names)
    for f in folds:
        assert not set(f.held_out) & set(f.seen) and len(f.val) == 2
        assert set(f.held_out) | set(f.seen) == set(names)
    assert np.all([make_folds(names) == folds])


def test_direct_training_lowers_the_loss_and_is_deterministic(tiny_tracks):
    from racebench.f1nn.train import _lap_data, _lap_val_loss

    cfg = tiny_config(variant="direct", epochs=6, members=2, lr=1e-2)
    laps = [tiny_tracks["Alpha"].lap(), tiny_tracks["Gamma"].lap()]
    torch.manual_seed(cfg.seed)
    before = build_model(cfg)
    data = _lap_data(laps, before.cfg)
    res = train_model(laps, [tiny_tracks["Beta"].lap()], cfg)
    loss = lambda m: np.mean([_lap_val_loss(member, data, m.cfg.reach) for member in m.members])  # noqa: E731
    assert loss(res.model) < 0.5 * loss(before)
    assert [r["epoch"] for r in res.history] == list(range(1, 7)) and 1 <= res.best_epoch <= 6
    again = train_model(laps, [tiny_tracks["Beta"].lap()], cfg).model.state_dict()
    assert all(torch.equal(v, again[k]) for k, v in res.model.state_dict().items())
    a, b = res.model.members  # two members from two seeds
    assert not torch.equal(a.inp.weight, b.inp.weight)
