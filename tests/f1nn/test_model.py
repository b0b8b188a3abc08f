import numpy as np
import torch

from racebench.f1nn.fast import FastDecoder
from racebench.f1nn.features import LapArrays, Windows, training_windows
from racebench.f1nn.model import F1NN, ModelConfig, f1nn_loss


def test_forward_shapes_and_fast_decoder_agrees():
    torch.manual_seed(0)
    m = F1NN(ModelConfig(history_channels=5, future_channels=4, history=12, future=10, target=6, channels=8, hidden=16))
    h, f = torch.randn(7, 12, 5), torch.randn(7, 10, 4)
    m.train()
    m(torch.randn(16, 12, 5), torch.randn(16, 10, 4))  # move the BN statistics off their defaults
    m.eval()
    with torch.no_grad():
        out = m(h, f)
        fast = FastDecoder(m)
        out_fast = fast(h, fast.encode_future(m, f))
    assert out.shape == (7, 6)
    assert torch.allclose(out, out_fast, atol=1e-5)


def test_loss_is_zero_for_a_perfect_prediction_and_grows():
    g = torch.randn(4, 6)
    assert float(f1nn_loss(g, g)) < 1e-6
    assert float(f1nn_loss(g + 1.0, g)) > float(f1nn_loss(g + 0.1, g))
    # 0.5·(1 − cos) with cos = −1 plus 0.5·mean‖2g‖
    expect = 1.0 + 0.5 * float(torch.linalg.vector_norm(2 * g, dim=1).mean())
    assert abs(float(f1nn_loss(-g, g)) - expect) < 1e-4


def test_window_shapes_and_wrap():
    n = 30
    lap = LapArrays("x", np.linspace(0, 0.01, n), np.full(n, 5.0), np.full(n, 6.0), np.zeros(n), np.arange(n, dtype=float))
    w = Windows(5, 4, 2)
    h, f, t = training_windows([lap], "residual", w, stride=3)
    assert h.shape == (10, 5, 5) and f.shape == (10, 4, 4) and t.shape == (10, 2)
    # the first window's history wraps to the end of the lap; its line channel is d/10
    assert np.allclose(h[0, :, -1], np.arange(25, 30) / 10)
    assert np.allclose(t[1], np.arange(3, 5) / 10)


def test_mirror_flips_signs_and_swaps_borders():
    n = 10
    lap = LapArrays("x", np.linspace(-0.01, 0.02, n), np.full(n, 5.0), np.full(n, 7.0), np.ones(n), np.arange(n, dtype=float))
    m = lap.mirrored()
    assert np.allclose(m.kappa_radpm, -lap.kappa_radpm) and np.allclose(m.w_left_m, 7.0) and np.allclose(m.d_expert_m, -lap.d_expert_m)
