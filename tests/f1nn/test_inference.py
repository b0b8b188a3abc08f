import numpy as np
import pytest

from racebench.f1nn.api import predict_line
from racebench.f1nn.checkpoint import load_checkpoint
from racebench.f1nn.inference import autoregress, clip_to_corridor, predict_track

from .helpers import expert_track, wavy_track


@pytest.mark.parametrize("variant", ["study", "residual"])
def test_prediction_closes_the_lap_and_stays_inside(tiny_checkpoints, variant):
    track = wavy_track("Other", radius_m=200.0, lobes=6, amp=0.1)
    line = predict_line(track, 2.5, variant, directory=tiny_checkpoints)
    d = line.d_m
    assert line.fold == "all" and line.variant == variant
    assert np.all(d <= track.w_left_m - 1.25 + 1e-9) and np.all(d >= -track.w_right_m + 1.25 - 1e-9)
    steps = np.abs(np.diff(d))
    assert abs(d[0] - d[-1]) <= 3 * np.percentile(steps, 99) + 1e-6  # no jump at the finish


def test_chains_agree_with_one_pass(tiny_checkpoints, tiny_tracks):
    ckpt = load_checkpoint(tiny_checkpoints / "study-fold0.pt")
    gamma = tiny_tracks["Gamma"].track
    one = predict_track(ckpt, gamma, 2.5, chains=1).d_m
    many = predict_track(ckpt, gamma, 2.5, chains=4)
    assert many.steps < predict_track(ckpt, gamma, 2.5, chains=1).steps
    assert np.sqrt(np.mean((one - many.d_m) ** 2)) < 0.5


def test_small_track_is_scaled_to_the_training_widths(tiny_checkpoints):
    small = wavy_track("tiny", radius_m=15.0, half_width_m=0.9, n=300)  # a 1:10 track
    ckpt = load_checkpoint(tiny_checkpoints / "study-all.pt")
    pred = predict_track(ckpt, small, 0.5)
    lo, hi = ckpt.meta["width_range_m"]
    assert pred.scale == pytest.approx(lo / np.median(small.w_left_m + small.w_right_m))
    assert np.all(np.abs(pred.d_m) <= 0.9 * 1.1 - 0.25 + 1e-9)


def test_clip_uses_the_vehicle_width():
    t = wavy_track("c")
    d = clip_to_corridor(t, np.full(t.n_points, 100.0), 2.0)
    assert np.all(d <= t.w_left_m - 1.0 + 1e-12)


def test_autoregress_output_length(tiny_checkpoints, tiny_tracks):
    ckpt = load_checkpoint(tiny_checkpoints / "residual-fold0.pt")
    geo = tiny_tracks["Gamma"].lap().geometry("residual")
    line, steps = autoregress(ckpt.model, geo, ckpt.windows)
    assert line.shape == (len(geo),) and np.all(np.isfinite(line)) and steps >= 1
