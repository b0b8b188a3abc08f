"""Saving matplotlib figures as PNG files, the one way every plot in racebench does it."""

from __future__ import annotations

from pathlib import Path


def save_figure(fig, path: Path | str, dpi: int, *, tight: bool = True) -> Path:
    """Write ``fig`` to ``path`` (folders made as needed), close it, return the path.

    ``tight`` lays the figure out first; a figure with a colorbar spanning several axes keeps
    its own layout (``tight=False``).
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    if tight:
        fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
