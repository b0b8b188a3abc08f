import json

import numpy as np
from click.testing import CliRunner

from racebench.dataset.files import write_dataset
from racebench.f1nn.checkpoint import load_checkpoint
from racebench.plugins.commands.f1nn import train

from .helpers import expert_track


def _write(et, root):
    t = et.track
    x, y = t.to_cartesian(t.s_m, et.d_expert_m)
    n = t.n_points
    cols = {"s_m": t.s_m, "x_m": t.x_m, "y_m": t.y_m, "kappa_radpm": t.kappa_radpm, "w_left_m": t.w_left_m,
            "w_right_m": t.w_right_m, "d_m": et.d_expert_m, "d_spread_m": np.zeros(n), "n_laps": np.ones(n),
            "measured": np.ones(n), "x_race_m": x, "y_race_m": y}
    laps = {"lap": np.zeros(1), "x_m": x[:1], "y_m": y[:1], "s_m": t.s_m[:1], "d_m": et.d_expert_m[:1]}
    write_dataset(et.name, cols, {"track_length_m": t.length_m}, laps, root)


def test_bench_train_tiny(tmp_path):
    data = tmp_path / "dataset"
    for i, lobes in enumerate((3, 4, 5, 6, 3, 4)):
        _write(expert_track(f"Syn{i}", lobes=lobes, radius_m=100.0 + 15 * i, n=300), data)
    out = tmp_path / "out"
    res = CliRunner().invoke(train, ["--variant", "study", "--history", "8", "--future", "8", "--target", "4",
                                     "--epochs", "1", "--stride", "16", "--fold", "0", "--no-all-tracks",
                                     "--dataset", str(data), "--out", str(out)])
    assert res.exit_code == 0, res.output
    ckpt = load_checkpoint(out / "study-fold0.pt")
    assert len(ckpt.meta["held_out"]) == 3 and not set(ckpt.meta["held_out"]) & set(ckpt.seen)
    assert ckpt.meta["windows"] == {"history": 8, "future": 8, "target": 4}
    assert len(ckpt.meta["dataset_hash"]) == 16 and ckpt.meta["train"]["epochs"] == 1
    assert (out / "study-losses.png").is_file() and (out / "study-losses.csv").read_text().startswith("fold,epoch")
    summary = json.loads((out / "study-summary.json").read_text())
    assert set(summary["table"]) == {"cl", "mc", "f1nn"}
    assert "f1nn" in res.output and "held-out" in res.output
    assert "done 1/1: study fold 0: train " in res.output  # no terminal: a line per trained model


def test_bench_train_needs_enough_tracks(tmp_path):
    data = tmp_path / "dataset"
    _write(expert_track("Only", n=300), data)
    res = CliRunner().invoke(train, ["--dataset", str(data), "--out", str(tmp_path / "o")])
    assert res.exit_code != 0 and "≥ 6" in str(res.exception)


def _bad(args, words, data=None):
    res = CliRunner().invoke(train, [*args, *(["--dataset", str(data)] if data else [])])
    assert res.exit_code != 0 and words in str(res.exception), (args, res.output, res.exception)


def test_bench_train_checks_its_arguments_before_training(tmp_path):
    _bad(["--history", "1000000"], "--history [samples]: 1,000,000 exceeds the limit of 500")
    _bad(["--future", "600"], "--future [samples]: 600 exceeds the limit of 500")
    _bad(["--noise", "nan"], "--noise nan: must be a finite number")
    _bad(["--noise", "1e300"], "--noise 1e+300: must be a finite number of metres ≤ 100")
    data = tmp_path / "dataset"
    for i, lobes in enumerate((3, 4, 5, 6, 3, 4)):
        _write(expert_track(f"Syn{i}", lobes=lobes, radius_m=100.0 + 15 * i, n=300), data)
    _bad(["--fold", "99"], "--fold 99: the 6 dataset tracks make folds 0 to 1", data)
    _bad(["--fold", "0", "--fold", "-1"], "--fold -1: the 6 dataset tracks make folds 0 to 1", data)
    _bad(["--stride", "1000000", "--out", str(tmp_path / "out")], "--stride 1000000: longer than the shortest "
         "dataset lap", data)
    assert not (tmp_path / "out").exists()  # no checkpoint of an empty training set
