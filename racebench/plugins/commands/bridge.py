"""``bench stream`` and ``bench drive``: the zenoh bridge's commands (racebench.bridge.cli)."""

from racebench import hookimpl
from racebench.bridge.cli import drive, stream


@hookimpl
def racebench_commands():
    return [stream, drive]
