"""PNG plots."""

import numpy as np

from racebench.harness.plots import plot_lines
from racebench.track import Track


def test_plot_lines_writes_a_png(tmp_path):
    t = np.linspace(0.0, 2 * np.pi, 100, endpoint=False)
    w = np.full(100, 5.0)
    track = Track.from_points(60 * np.cos(t), 30 * np.sin(t), w, w, name="ellipse")
    d = 3.0 * np.sin(2 * np.pi * track.s_m / track.length_m)
    out = plot_lines(track, {"zero": np.zeros(track.n_points), "wave": d}, tmp_path / "sub" / "lines.png",
                     zoom_s_m=(0.0, 50.0))
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
