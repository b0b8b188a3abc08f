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


def test_each_seed_keeps_its_colour_and_iqp_histories_get_their_own_axis(tmp_path):
    import pandas as pd

    from racebench.harness.plots import plot_convergence, seed_color

    assert seed_color("mc (81.2 s)") == seed_color("mc") != seed_color("cl")
    assert seed_color("my-seed") == seed_color("my-seed (3 s)")
    iqp = pd.DataFrame({"iteration": [0, 1, 2], "objective": [3.0, 2.0, 1.9], "dkappa_max_radpm": [1e-1, 1e-2, 1e-4]})
    path = plot_convergence({"mc": iqp}, tmp_path / "c.png", iteration="IQP iteration")
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_box_plots_and_speed_coloured_lines_write_pngs(tmp_path):
    from racebench.harness.plots import plot_boxes, plot_lines_speed

    box = plot_boxes({"cl · geometry": np.array([60.0, 70.0, np.nan]), "mc · full": np.array([50.0])},
                     tmp_path / "b.png", "IPOPT iterations")
    assert box.read_bytes()[:4] == b"\x89PNG"
    t = np.linspace(0.0, 2 * np.pi, 80, endpoint=False)
    panels = {"cl": {"seed": (50 * np.cos(t), 30 * np.sin(t)), "line": (48 * np.cos(t), 29 * np.sin(t)),
                     "v_mps": 20 + 5 * np.sin(t)},
              "mc": {"seed": None, "line": (49 * np.cos(t), 29 * np.sin(t)), "v_mps": None}}
    border = (np.column_stack([55 * np.cos(t), 35 * np.sin(t)]), np.column_stack([45 * np.cos(t), 25 * np.sin(t)]))
    lines = plot_lines_speed(panels, tmp_path / "sub" / "l.png", title="ellipse", borders=border)
    assert lines.read_bytes()[:4] == b"\x89PNG"
