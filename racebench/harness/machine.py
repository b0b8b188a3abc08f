"""What a result row records about where it ran: code version, machine, library versions."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

LIBRARIES = ["numpy", "scipy", "pandas", "casadi", "cvxpy", "clarabel", "piqp", "torch", "pluggy"]


@functools.cache
def code_version() -> str:
    """racebench's version plus the git commit of the source tree, if it is a checkout.

    Read once per process: a commit made while a long batch runs must not be written into the
    rows of runs that still execute the code loaded before it."""
    from racebench import __version__

    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=here, capture_output=True,
            text=True, timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit, dirty = "", ""
    return f"{__version__}+{commit}{'.dirty' if dirty else ''}" if commit else __version__


@functools.cache
def machine_info() -> dict[str, str]:
    info = {
        "machine": platform.node(),
        "platform": platform.platform(),
        "cpu": _cpu_name(),
        "cpu_count": str(os.cpu_count()),
        "python": platform.python_version(),
    }
    for lib in LIBRARIES:
        try:
            info[f"version_{lib}"] = version(lib)
        except PackageNotFoundError:
            info[f"version_{lib}"] = ""
    return info


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()
