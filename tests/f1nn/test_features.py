import numpy as np
import pytest

from racebench.f1nn.data import ExpertTrack
from racebench.f1nn.features import LapArrays
from racebench.f1nn.inference import feature_lap
from racebench.f1nn.lapnet import lap_features
from racebench.f1nn.train import augmented
from racebench.track import Track

from .helpers import expert_track


def mirrored_track(t: Track) -> Track:
    """The mirror image of ``t`` in the y axis: x → −x, the left border becomes the right one."""
    return Track.from_grid(-t.x_m, t.y_m, t.w_left_m, t.w_right_m, length_m=t.length_m, name=t.name + "~m")


@pytest.mark.parametrize("sigma", [1.0, 2.5])
def test_a_mirrored_tracks_features_are_the_mirrored_features(sigma):
    et = expert_track("Alpha", lobes=4, amp=0.2)
    t = et.track
    t.w_left_m[:] = 5.0 + 2.0 * np.sin(t.s_m / 90.0)  # asymmetric borders, so the swap shows
    mirror = ExpertTrack("Alpha~m", mirrored_track(t), -et.d_expert_m, -et.d_mc_m)
    assert np.allclose(mirror.track.kappa_radpm, -t.kappa_radpm, atol=1e-12)
    s_a, lap = feature_lap(t, sigma, et.d_mc_m)
    s_b, lap_m = feature_lap(mirror.track, sigma, mirror.d_mc_m)
    want = lap.mirrored()
    assert np.array_equal(s_a, s_b)
    for field in ("kappa_radpm", "w_left_m", "w_right_m", "d_mc_m"):
        assert np.allclose(getattr(lap_m, field), getattr(want, field), rtol=0, atol=1e-12), field
    for variant in ("study", "residual"):
        assert np.allclose(lap_m.geometry(variant), want.geometry(variant), atol=1e-6)
    # the direct network's multi-scale channels: κ channels change sign, the borders swap
    smooth = (4.0, 16.0)
    a = lap_features(lap.kappa_radpm, lap.w_left_m, lap.w_right_m, smooth)
    b = lap_features(lap_m.kappa_radpm, lap_m.w_left_m, lap_m.w_right_m, smooth)
    assert np.allclose(b, np.concatenate([-a[:1], a[2:3], a[1:2], -a[3:]]), atol=1e-6)


def test_mirror_augmentation_is_the_mirrored_track_with_the_mirrored_line():
    et = expert_track("Beta", lobes=3)
    mirror = ExpertTrack("Beta~m", mirrored_track(et.track), -et.d_expert_m, -et.d_mc_m)
    copy = augmented([et.lap()], ("mirror",))[1]
    real = mirror.lap()
    for field in ("kappa_radpm", "w_left_m", "w_right_m", "d_mc_m", "d_expert_m"):
        assert np.allclose(getattr(copy, field), getattr(real, field), rtol=0, atol=1e-12), field
    assert copy.target_line("study") == pytest.approx(real.target_line("study"), abs=1e-6)


def test_reverse_is_no_augmentation():
    lap = expert_track("Gamma").lap()
    with pytest.raises(ValueError, match="unknown augmentation 'reverse'"):
        augmented([lap], ("reverse",))
    assert not hasattr(LapArrays, "reversed")
