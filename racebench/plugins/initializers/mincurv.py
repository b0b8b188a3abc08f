"""``mc``: the minimum-curvature line as a seed for another solver.

The same line as the ``mincurv`` solver with its defaults (the vehicle's optimization width, no
extra margin, Σκ², IQP to max |Δκ| < 1e-3 rad/m); its wall time is the run's generation time.
"""

from racebench import hookimpl
from racebench.plugins.solvers.mincurv import MinCurvOptions
from racebench.raceline import Raceline


class MinCurvInitializer:
    name = "mc"
    description = "minimum-curvature line (Heilmeier et al. 2020; sparse QP, Clarabel, IQP)"

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle) -> Raceline:
        """Raises InputError (too narrow) or QpFailure (Clarabel's status) on failure."""
        return Raceline(track, MinCurvOptions().solve(track, vehicle).d_m)


@hookimpl
def racebench_initializers():
    return [MinCurvInitializer()]
