"""The package is optional and not installed by CI: its folder goes on sys.path when it is not
importable. Tests that run the reference need ``$RACEBENCH_TUMREF_DIR`` (and, unless
trajectory_planning_helpers is installed, ``$RACEBENCH_TPH_DIR``), read as the plugin reads them."""

from __future__ import annotations

import importlib.util
import os
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

PACKAGE_ROOT = Path(__file__).resolve().parents[3] / "examples" / "racebench-tumref"
if importlib.util.find_spec("racebench_tumref") is None:
    sys.path.insert(0, str(PACKAGE_ROOT))


@pytest.fixture
def reference_dir() -> Path:
    """The user's checkout of the reference; the test is skipped where none is configured."""
    path = os.environ.get("RACEBENCH_TUMREF_DIR")
    if not path:
        pytest.skip("no reference checkout: set RACEBENCH_TUMREF_DIR (and RACEBENCH_TPH_DIR) to run it")
    return Path(path)


@pytest.fixture
def plugin_env() -> dict:
    """The environment for a ``bench`` process that has the plugin: the package on PYTHONPATH,
    and named in $RACEBENCH_PLUGINS where it is not installed (no entry point to find it)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(PACKAGE_ROOT), os.environ.get("PYTHONPATH", "")) if p))
    if not any(ep.name == "tumref" for ep in entry_points(group="racebench")):
        env["RACEBENCH_PLUGINS"] = "racebench_tumref.plugin"
    return env


@pytest.fixture
def bench_env(reference_dir, plugin_env) -> dict:
    """:func:`plugin_env` where a reference checkout is configured (skipped elsewhere)."""
    return plugin_env
