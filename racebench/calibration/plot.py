"""A model speed trace against a real one, to PNG (docs/vehicles.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench.figures import save_figure


def plot_traces(path: Path | str, traces: dict[str, tuple[np.ndarray, np.ndarray]], title: str) -> Path:
    """``traces``: label → (distance [m], speed [m/s]); the first is drawn as the reference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(11, 4))
    for k, (label, (d, v)) in enumerate(traces.items()):
        ax.plot(d, 3.6 * np.asarray(v), lw=1.6 if k == 0 else 1.1, color="k" if k == 0 else None, label=label)
    ax.set_xlabel("distance [m]")
    ax.set_ylabel("speed [km/h]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path, dpi=110)
