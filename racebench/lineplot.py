"""PNG plot of a track with named lines d(s): layout with borders, and curvature along s."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench.raceline import Raceline
from racebench.track import Track


def plot_lines(track: Track, lines: dict[str, np.ndarray], path: Path | str, *,
               title: str | None = None, zoom_s_m: tuple[float, float] | None = None) -> Path:
    """Write a PNG: the track (borders, reference line) with each line, and κ(s) of each line.

    ``lines`` maps a label to d(s) on the track grid (``track.lines`` fits as it is);
    ``zoom_s_m`` = (s0, s1) also draws that stretch enlarged.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    n_rows = 3 if zoom_s_m else 2
    fig, axes = plt.subplots(n_rows, 1, figsize=(10, 4.5 * n_rows),
                             gridspec_kw={"height_ratios": [3] + [2] * (n_rows - 1)})
    left, right = track.borders()
    xy = {label: Raceline(track, np.asarray(d, float)).xy for label, d in lines.items()}

    def layout(ax, mask):
        for b in (left, right):
            ax.plot(*_closed(b, mask), color="0.3", lw=0.8)
        ax.plot(*_closed(np.column_stack([track.x_m, track.y_m]), mask), color="0.6", lw=0.6, ls="--",
                label="reference")
        for label, pts in xy.items():
            ax.plot(*_closed(pts, mask), lw=1.0, label=label)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")

    layout(axes[0], np.ones(track.n_points, bool))
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title or track.name)
    ax_k = axes[-1]
    for label, d in lines.items():
        ax_k.plot(track.s_m, Raceline(track, np.asarray(d, float)).kappa_radpm, lw=0.8, label=label)
    ax_k.set_xlabel("s (m)")
    ax_k.set_ylabel("κ (rad/m)")
    ax_k.legend(loc="best", fontsize=8)
    if zoom_s_m:
        s0, s1 = zoom_s_m
        mask = (track.s_m >= s0) & (track.s_m <= s1)
        layout(axes[1], mask)
        axes[1].set_title(f"s = {s0:.0f} … {s1:.0f} m")
        ax_k.set_xlim(s0, s1)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _closed(points: np.ndarray, mask: np.ndarray):
    if mask.all():
        points = np.vstack([points, points[:1]])
    else:
        points = points[mask]
    return points[:, 0], points[:, 1]
