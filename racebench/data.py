"""Where racebench finds data: ``$RACEBENCH_DATA`` first, then the user cache directory."""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs


def cache_dir() -> Path:
    """The user cache directory (``bench tracks fetch`` and ``bench dataset build`` write here)."""
    return Path(os.environ.get("RACEBENCH_CACHE") or platformdirs.user_cache_dir("racebench"))


def data_dirs() -> list[Path]:
    """Data roots in search order: ``$RACEBENCH_DATA`` (if set), then the cache directory."""
    roots = []
    if os.environ.get("RACEBENCH_DATA"):
        roots.append(Path(os.environ["RACEBENCH_DATA"]))
    roots.append(cache_dir())
    return roots


def find_data(relative: str) -> Path | None:
    """The first data root that holds ``relative``, or None."""
    for root in data_dirs():
        if (root / relative).exists():
            return root / relative
    return None


def dataset_dir() -> Path:
    """Where expert-raceline dataset files are read from and built into.

    ``$RACEBENCH_DATASET`` if set, else ``<cache>/datasets/f1-expert``.
    """
    env = os.environ.get("RACEBENCH_DATASET")
    return Path(env) if env else cache_dir() / "datasets" / "f1-expert"
