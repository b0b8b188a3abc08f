import numpy as np
import pytest

from racebench.f1nn.api import predict_line
from racebench.f1nn.checkpoint import load_checkpoint
from racebench.f1nn.inference import autoregress, clip_to_corridor, predict_track

from .helpers import expert_track, wavy_track


@pytest.mark.parametrize("variant", ["study", "residual", "direct"])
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


def test_lowpass_halves_a_wave_at_the_cutoff_and_keeps_long_ones():
    from racebench.f1nn.inference import periodic_lowpass

    s = np.arange(2000) * 2.0  # 4 km at 2 m
    for wavelength, kept in ((40.0, 0.5), (400.0, 1.0), (8.0, 0.0)):
        wave = np.sin(2 * np.pi * s / wavelength)
        ratio = np.abs(periodic_lowpass(wave, 2.0, 40.0)).max()
        assert ratio == pytest.approx(kept, abs=0.02 if kept != 0.5 else 0.06), wavelength


def test_path_lowpass_solves_its_least_squares_problem():
    """The FFT solution equals the dense solve of min |x − d|² + λ_s|D₂x|² + pull·λ_c|D₂x + κ|²,
    and without pull it is the plain low-pass."""
    from racebench.f1nn.inference import path_lowpass, periodic_lowpass

    rng = np.random.default_rng(0)
    n, h, cutoff, corner, pull = 64, 2.0, 20.0, 60.0, 0.3
    d, kappa = rng.normal(size=n), 0.02 * rng.normal(size=n)
    eye = np.eye(n)
    d2 = (np.roll(eye, 1, axis=1) - 2 * eye + np.roll(eye, -1, axis=1)) / h**2  # periodic second difference
    lam_s, lam_c = (cutoff / (2 * np.pi)) ** 4, pull * (corner / (2 * np.pi)) ** 4
    dense = np.linalg.solve(eye + (lam_s + lam_c) * d2.T @ d2, d - lam_c * d2.T @ kappa)
    assert np.allclose(path_lowpass(d, kappa, h, cutoff, corner, pull), dense, atol=1e-10)
    assert np.allclose(path_lowpass(d, kappa, h, cutoff, corner, 0.0), periodic_lowpass(d, h, cutoff), atol=1e-12)


def test_path_lowpass_inside_bounds_is_the_bounded_minimum():
    """With bounds the answer is feasible and satisfies the QP's optimality (KKT) conditions: the
    gradient is zero where no bound is active and points outwards where one is; with bounds it
    never reaches it is the unbounded answer, bit for bit."""
    import scipy.sparse as sp

    from racebench.f1nn.inference import path_lowpass

    rng = np.random.default_rng(1)
    n, h, cutoff, corner, pull = 400, 2.0, 40.0, 200.0, 2.0
    s = np.arange(n) * h
    kappa = 0.01 * np.sin(2 * np.pi * s / 400.0) + 0.002 * rng.normal(size=n)
    d = 3.0 * np.sin(2 * np.pi * s / 800.0) + 0.3 * rng.normal(size=n)
    lower, upper = np.full(n, -4.0), np.full(n, 4.0)
    x = path_lowpass(d, kappa, h, cutoff, corner, pull, (lower, upper))
    free = path_lowpass(d, kappa, h, cutoff, corner, pull)
    assert np.abs(free).max() > 5.0  # the unbounded pull leaves the corridor: the bounds matter
    assert np.all(x >= lower) and np.all(x <= upper)
    i = np.arange(n)
    d2 = sp.csr_matrix((np.repeat([1.0, -2.0, 1.0], n) / h**2, (np.tile(i, 3), np.r_[(i - 1) % n, i, (i + 1) % n])))
    lam_s, lam_c = (cutoff / (2 * np.pi)) ** 4, pull * (corner / (2 * np.pi)) ** 4
    grad = x - d + (lam_s + lam_c) * (d2.T @ (d2 @ x)) + lam_c * (d2.T @ kappa)
    tol = 1e-6 * np.abs(d2.T @ kappa).max() * lam_c  # the pull term's scale: ~1e4
    at_lower, at_upper = x <= lower + 1e-6, x >= upper - 1e-6
    assert at_lower.any() and at_upper.any()
    assert np.abs(grad[~at_lower & ~at_upper]).max() < tol
    assert np.all(grad[at_lower] > -tol) and np.all(grad[at_upper] < tol)
    wide = (np.full(n, -1e3), np.full(n, 1e3))
    assert np.array_equal(path_lowpass(d, kappa, h, cutoff, corner, pull, wide), free)


def test_into_corridor_bends_away_from_a_limit_instead_of_notching():
    from racebench.f1nn.inference import clip_to_corridor, into_corridor
    from racebench.track import Track

    theta = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    w = np.full(400, 6.0)
    track = Track.from_points(300 * np.cos(theta), 300 * np.sin(theta), w, w, name="ring", step_m=2.0)
    d = 3.0 * np.exp(-((track.s_m - 900.0) / 30.0) ** 2) + 2.0  # pokes 0.5 m beyond the 4.5 m limit
    clipped, pulled = clip_to_corridor(track, d, 3.0), into_corridor(track, d, 3.0, 40.0)
    assert np.all(pulled <= track.w_left_m - 1.5 + 1e-9) and np.all(pulled >= -track.w_right_m + 1.5 - 1e-9)
    rough = lambda x: np.abs(np.diff(x, 2)).max()  # noqa: E731
    assert rough(pulled) < 0.5 * rough(clipped)
    assert np.abs(pulled - d).max() < 0.6  # pulled back by about the excess, not more


def test_direct_pass_is_periodic_and_matches_a_crop(tiny_checkpoints, tiny_tracks):
    """One pass over the periodically padded lap: rotating the lap rotates the line, and a crop
    of L + 2R samples gives the same L outputs as the whole lap (what training sees)."""
    from racebench.f1nn.lapnet import lap_features

    ckpt = load_checkpoint(tiny_checkpoints / "direct-fold0.pt")
    net = ckpt.model
    lap = tiny_tracks["Gamma"].lap()
    x = lap_features(lap.kappa_radpm, lap.w_left_m, lap.w_right_m, net.cfg.kappa_smooth)
    line = net.lap(x)
    assert line.shape == (lap.n,) and np.all(np.isfinite(line))
    assert np.allclose(net.lap(np.roll(x, 37, axis=1)), np.roll(line, 37), atol=1e-5)
    r = net.cfg.reach
    import torch

    with torch.no_grad():
        crop = net(torch.from_numpy(np.ascontiguousarray(x[:, 100 - r: 150 + r]))[None])[0].numpy()
    assert np.allclose(crop, line[100:150], atol=1e-5)
    pred = predict_track(ckpt, tiny_tracks["Gamma"].track, 2.5)
    assert pred.steps == 1
