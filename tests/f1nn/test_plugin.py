import subprocess
import sys

import numpy as np
import pytest

import racebench.f1nn.select as select
from racebench.errors import InputError
from racebench.f1nn.checkpoint import load_checkpoint
from racebench.options import resolve
from racebench.plugins.initializers.f1nn import F1nnInitializer

from .helpers import wavy_track


@pytest.mark.slow
def test_library_does_not_import_harness_or_plugins():
    code = ("import sys, racebench.f1nn, racebench.f1nn.campaign; "
            "bad = sorted(m for m in sys.modules if m.startswith(('racebench.harness', 'racebench.plugins'))); "
            "print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.slow
def test_plugin_generates_and_describes(monkeypatch, tiny_checkpoints, tiny_tracks, f1):
    monkeypatch.setattr(select, "CHECKPOINT_DIR", tiny_checkpoints)
    init = F1nnInitializer()
    assert {o.name for o in init.options} == {"variant", "checkpoint"}
    line = init.generate(tiny_tracks["Gamma"].track, f1, {"variant": "study", "checkpoint": "auto"})
    assert line.d_m.shape == tiny_tracks["Gamma"].track.s_m.shape
    info = line.info
    assert info["variant"] == "study" and info["fold"] == "0" and info["checkpoint"].startswith("study-fold0@")
    other = init.generate(wavy_track("elsewhere", radius_m=90.0), f1, resolve(init))  # the defaults
    assert other.info["fold"] == "all" and np.all(np.isfinite(other.d_m))
    with pytest.raises(InputError, match="trained on Gamma"):
        init.generate(tiny_tracks["Gamma"].track, f1, {"variant": "study", "checkpoint": str(tiny_checkpoints / "study-all.pt")})


SHIPPED = sorted(select.CHECKPOINT_DIR.glob("*.pt"))


@pytest.mark.skipif(not SHIPPED, reason="no checkpoints shipped in racebench/f1nn/checkpoints")
def test_shipped_checkpoints_are_small_consistent_and_hold_every_track_out():
    assert sum(p.stat().st_size for p in SHIPPED) < 5e6
    for variant in ("study", "residual", "direct"):
        full_path, folds = select.shipped(variant)
        if variant == "direct" and not folds:
            continue
        full = load_checkpoint(full_path, variant)
        names = set(full.seen)
        held = set()
        for path in folds:
            ck = load_checkpoint(path, variant)
            assert not set(ck.meta["held_out"]) & set(ck.seen)
            assert ck.meta["dataset_hash"] == full.meta["dataset_hash"]
            held |= set(ck.meta["held_out"])
        assert held == names and len(names) == 13


@pytest.mark.skipif(not SHIPPED, reason="no checkpoints shipped in racebench/f1nn/checkpoints")
def test_shipped_checkpoints_were_trained_with_bench_trains_defaults():
    """``bench train --install`` remakes what is shipped: each checkpoint's stored training
    settings are its variant's defaults (the direct ones: corridor-aware output, 100 epochs)."""
    from racebench.f1nn.config import train_config

    for path in SHIPPED:
        ck = load_checkpoint(path)
        stored, default = ck.meta["train"], train_config(ck.variant).to_dict()
        assert {k: v for k, v in stored.items() if v != default[k]} == {}, path.name
    assert load_checkpoint(select.CHECKPOINT_DIR / "direct-all.pt").meta["train"]["corridor"] is True


@pytest.mark.skipif(not SHIPPED, reason="no checkpoints shipped in racebench/f1nn/checkpoints")
def test_shipped_model_on_the_roboracer_track(roboracer):
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("roboracer-l", 0.1)
    init = F1nnInitializer()
    line = init.generate(track, roboracer, resolve(init))
    half = roboracer.optimization_width_m / 2
    assert np.all(line.d_m <= track.w_left_m - half + 1e-9) and np.all(line.d_m >= -track.w_right_m + half - 1e-9)
    # its lap is 170 m in the F1 domain, under PULL_MIN_CORNERS corner lengths: no pull, which
    # there bends the whole line against the corridor (QSS 12.07 s with it, 6.92 s without)
    from racebench.f1nn.inference import predict_track

    ckpt = load_checkpoint(select.shipped("direct")[0], "direct")
    no_pull = predict_track(ckpt, track, roboracer.optimization_width_m, pull=0.0).d_m
    assert np.array_equal(line.d_m, no_pull)


def test_commands_hook_contributes_bench_train():
    from racebench.plugins.commands.f1nn import racebench_commands, train

    assert racebench_commands() == [train] and train.name == "train"


@pytest.mark.skipif(not SHIPPED, reason="no checkpoints shipped in racebench/f1nn/checkpoints")
def test_bench_run_with_f1nn(tmp_path):
    import pandas as pd
    from click.testing import CliRunner

    from racebench.harness.cli import main

    res = CliRunner().invoke(main, ["run", "--init", "f1nn", "--solver", "qss", "--track", "builtin:hairpin",
                                    "--out", str(tmp_path), "--name", "r"])
    assert res.exit_code == 0, res.output
    row = pd.read_parquet(tmp_path / "r" / "results.parquet").iloc[0]
    assert (row.initializer, row.status) == ("f1nn", "ok") and row.lap_time_s > 0
    assert row.seed_fold == "all" and row.seed_checkpoint  # what made the seed, in the row


def _every_builtin_and_tum_track(tum_track):
    from racebench.plugins.tracks.builtin import BuiltinTracks
    from racebench.plugins.tracks.tum import TumTracks

    yield from (BuiltinTracks().load(n, 2.0) for n in BuiltinTracks().names())
    yield from (tum_track(n) for n in TumTracks().names())


@pytest.mark.filterwarnings("ignore::racebench.errors.Notice")  # the figure-eight's crossover
@pytest.mark.skipif(not select.shipped("direct")[1], reason="no direct checkpoints shipped")
def test_the_default_line_stays_inside_the_corridor_on_every_builtin_and_tum_track(tum_track):
    # the default variant (direct) with its shipped checkpoints, the defaults of the plugin
    from racebench.f1nn.inference import clip_to_corridor
    from racebench.vehicle import load_vehicle

    from ..conftest import VEHICLES

    init, checked = F1nnInitializer(), 0
    for track in _every_builtin_and_tum_track(tum_track):
        vehicle = load_vehicle(VEHICLES / f"{track.vehicle}.toml")
        line = init.generate(track, vehicle, resolve(init))
        assert line.info["variant"] == "direct"
        half = vehicle.optimization_width_m / 2
        assert np.all(line.d_m <= track.w_left_m - half + 1e-9), track.name
        assert np.all(line.d_m >= -track.w_right_m + half - 1e-9), track.name
        assert np.array_equal(clip_to_corridor(track, line.d_m, 2 * half), line.d_m), track.name  # frame bounds too
        checked += 1
    assert checked >= 26
