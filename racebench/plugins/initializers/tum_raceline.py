"""``tum-raceline``: the minimum-curvature line that the TUM database publishes with a track.

A geometric reference, not an expert line, so it is its own initializer and never ``gt``.
"""

from racebench import hookimpl
from racebench.raceline import Raceline


class TumRaceline:
    name = "tum-raceline"
    description = "TUM's published minimum-curvature raceline (TUM database tracks only)"
    options = ()

    def skip_reason(self, track, vehicle):
        if "tum-raceline" not in track.lines:
            return f"track {track.name} has no published TUM raceline"
        return None

    def generate(self, track, vehicle, options) -> Raceline:
        return Raceline(track, track.lines["tum-raceline"].copy())


@hookimpl
def racebench_initializers():
    return [TumRaceline()]
