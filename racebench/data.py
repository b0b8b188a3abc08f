"""Where racebench finds data, in one documented order.

1. ``$RACEBENCH_DATA``, when set;
2. the user cache (``$RACEBENCH_CACHE`` or the platform's cache folder), where ``bench tracks
   fetch tum`` and ``bench dataset build`` write;
3. ``../shared/data`` beside a source checkout (the folder next to the repository that a clone
   with the project's data has), so the README's commands work with no variable set.

The first root that holds what is asked for wins (:func:`find_data`).
"""

from __future__ import annotations

import os
from pathlib import Path

DATA_ENV, CACHE_ENV = "RACEBENCH_DATA", "RACEBENCH_CACHE"


def _beside_checkout() -> Path | None:
    repo = Path(__file__).resolve().parents[1]
    return repo.parent / "shared" / "data" if (repo / "pyproject.toml").is_file() else None


BESIDE_CHECKOUT: Path | None = _beside_checkout()
"""``../shared/data`` next to this source checkout; None for an installed package."""

LOOKUP_ORDER = "$RACEBENCH_DATA, then the user cache ('bench tracks fetch tum'), then ../shared/data beside the checkout"


def cache_dir() -> Path:
    """The user cache directory (``bench tracks fetch`` and ``bench dataset build`` write here)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    import platformdirs

    return Path(platformdirs.user_cache_dir("racebench"))


def data_dirs() -> list[Path]:
    """Data roots in search order (see the module docstring)."""
    roots = [Path(os.environ[DATA_ENV])] if os.environ.get(DATA_ENV) else []
    roots.append(cache_dir())
    if BESIDE_CHECKOUT is not None:
        roots.append(BESIDE_CHECKOUT)
    return roots


def find_data(relative: str) -> Path | None:
    """``root / relative`` for the first data root that holds it, or None."""
    for root in data_dirs():
        if (root / relative).exists():
            return root / relative
    return None


def root_of(relative: str) -> Path | None:
    """The data root that holds ``relative``, or None."""
    found = find_data(relative)
    return found.parents[len(Path(relative).parts) - 1] if found else None


def dataset_dir() -> Path:
    """Where expert-raceline dataset files are read from and built into.

    ``$RACEBENCH_DATASET`` if set, else ``<cache>/datasets/f1-expert``.
    """
    env = os.environ.get("RACEBENCH_DATASET")
    return Path(env) if env else cache_dir() / "datasets" / "f1-expert"
