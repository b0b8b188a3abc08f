import numpy as np
import torch

from racebench.f1nn.lapnet import LapNet, LapNetConfig, dilated_conv, lap_features, mirror_features


def test_dilated_conv_is_torchs_convolution():
    torch.manual_seed(0)
    conv = torch.nn.Conv1d(6, 5, 3, dilation=4)
    h = torch.randn(3, 6, 40)
    assert torch.allclose(dilated_conv(conv, h), conv(h), atol=1e-6)


def test_symmetric_network_gives_a_mirrored_track_the_mirrored_line():
    torch.manual_seed(0)
    n = 300
    s = np.arange(n) * 2.0
    kappa, wl, wr = 0.02 * np.sin(s / 40.0), 5.0 + np.cos(s / 70.0), 6.0 + 0.5 * np.sin(s / 30.0)
    x = lap_features(kappa, wl, wr, (4.0, 16.0))
    xm = lap_features(-kappa, wr, wl, (4.0, 16.0))
    assert np.allclose(mirror_features(torch.from_numpy(x)[None])[0].numpy(), xm, atol=1e-6)
    sym = LapNet(LapNetConfig(channels=8, dilations=(1, 2, 4), kappa_smooth=(4.0, 16.0), symmetric=True))
    assert np.allclose(sym.lap(xm), -sym.lap(x), atol=1e-6)
    plain = LapNet(LapNetConfig(channels=8, dilations=(1, 2, 4), kappa_smooth=(4.0, 16.0)))
    assert not np.allclose(plain.lap(xm), -plain.lap(x), atol=1e-3)  # only the symmetric one is exact


def test_corridor_output_stays_inside_the_corridor_whatever_the_weights():
    """d = centre + tanh(y) × (half width − 1.25 m): inside the borders less 1.25 m even for
    weights that put the plain output far outside; a zero output is the corridor's centre."""
    torch.manual_seed(0)
    n = 300
    s = np.arange(n) * 2.0
    kappa, wl, wr = 0.02 * np.sin(s / 40.0), 5.0 + np.cos(s / 70.0), 6.0 + 0.5 * np.sin(s / 30.0)
    x = lap_features(kappa, wl, wr, ())
    net = LapNet(LapNetConfig(channels=8, dilations=(1, 2, 4), corridor=True))
    with torch.no_grad():
        net.members[0].out.weight.mul_(100.0)  # a plain output of tens of metres
    d = net.lap(x) * 10.0
    assert np.all(d <= wl - 1.25 + 1e-5) and np.all(d >= -wr + 1.25 - 1e-5)
    assert np.abs(d).max() > 3.0  # it does use the corridor
    with torch.no_grad():
        for p in net.members[0].out.parameters():
            p.zero_()
    assert np.allclose(net.lap(x) * 10.0, (wl - wr) / 2, atol=1e-5)
