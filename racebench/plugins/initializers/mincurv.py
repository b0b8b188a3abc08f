"""``mc``: the minimum-curvature line (:mod:`racebench.mincurv`) as a seed for another solver.

The same line as the ``mincurv`` solver (the vehicle's optimization width, no extra margin,
Σκ², IQP to max |Δκ| < 1e-3 rad/m by default); its wall time is the run's generation time.
"""

from racebench import hookimpl
from racebench.mincurv import OPTIONS, MinCurvOptions
from racebench.raceline import Raceline


class MinCurvInitializer:
    name = "mc"
    description = "minimum-curvature line (Heilmeier et al. 2020; sparse QP, Clarabel, IQP)"
    options = OPTIONS

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle, options) -> Raceline:
        """Raises InputError (too narrow) or QpFailure (Clarabel's status) on failure."""
        return Raceline(track, MinCurvOptions(**options).solve(track, vehicle.optimization_width_m).d_m)


@hookimpl
def racebench_initializers():
    return [MinCurvInitializer()]
