"""``cl``: the centerline seed, d(s) = 0."""

import numpy as np

from racebench import hookimpl
from racebench.raceline import Raceline


class Centerline:
    name = "cl"
    description = "centerline: the track's reference line, d = 0"
    options = ()

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle, options) -> Raceline:
        return Raceline(track, np.zeros(track.n_points))


@hookimpl
def racebench_initializers():
    return [Centerline()]
