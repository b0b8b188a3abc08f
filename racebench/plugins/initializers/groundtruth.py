"""``gt``: the expert (Formula 1 telemetry) line stored with a track.

Tracks get it from the expert-raceline dataset (``bench dataset build``); a track without one
is skipped with a reason, not failed.
"""

from racebench import hookimpl
from racebench.raceline import Raceline


class GroundTruth:
    name = "gt"
    description = "expert line from Formula 1 telemetry (the expert-raceline dataset)"
    options = ()

    def skip_reason(self, track, vehicle):
        if "gt" not in track.lines:
            return (f"track {track.name} has no expert line (the dataset covers TUM circuits with "
                    f"Formula 1 telemetry: bench dataset build)")
        return None

    def generate(self, track, vehicle, options) -> Raceline:
        return Raceline(track, track.lines["gt"].copy())


@hookimpl
def racebench_initializers():
    return [GroundTruth()]
