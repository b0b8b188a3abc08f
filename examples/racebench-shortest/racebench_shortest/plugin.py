"""Hooks of the example plugin: one initializer and one vehicle.

cvxpy and scipy are imported inside ``generate``, not at the top: racebench imports every plugin
to list it (``bench --help``, ``bench list``), so a plugin that registers cheaply keeps those fast.
"""

from pathlib import Path

import numpy as np

from racebench import Raceline, hookimpl
from racebench.errors import RacebenchError
from racebench.options import Option


class ShortestPath:
    """The shortest closed path inside the track limits (minus half the vehicle's width).

    A geometric baseline, not a raceline: a shortest path hugs the inner borders, so its turning
    is concentrated there and its laps are slow by nature. The border widths of real tracks
    are sampled data with kinks; a line pressed against them would inherit every kink, so a
    small bending term (``smooth_m2`` · Σ|Δ²p|²/h³) spreads each turn over a few metres.
    """

    name = "shortest"
    description = ("shortest closed path inside the limits (SOCP, cvxpy + Clarabel): a geometric "
                   "baseline that hugs the inner borders, not a raceline")
    options = (Option("smooth_m2", float, 20.0, "weight of the bending term [m²] (0: pure shortest path)", low=0),)

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle, options) -> Raceline:
        import cvxpy as cp
        import scipy.sparse as sp

        n = track.n_points
        half = vehicle.optimization_width_m / 2
        c = np.column_stack([track.x_m, track.y_m])
        nrm = track.normal
        nxt = sp.eye(n, format="csr")[np.r_[1:n, 0]]  # cyclic shift: (nxt @ v)_i = v_{i+1}
        alpha = cp.Variable(n)
        # p_{i+1} - p_i with p_i = c_i + alpha_i n_i, one row per segment
        delta = (nxt @ c - c) + cp.multiply(cp.reshape(nxt @ alpha, (n, 1), order="C"), nxt @ nrm) \
            - cp.multiply(cp.reshape(alpha, (n, 1), order="C"), nrm)
        bending = nxt @ delta - delta  # second differences of the points
        problem = cp.Problem(
            cp.Minimize(cp.sum(cp.norm(delta, 2, axis=1))
                        + options["smooth_m2"] / track.step_m**3 * cp.sum_squares(bending)),
            [alpha <= track.w_left_m - half, alpha >= -(track.w_right_m - half)],
        )
        problem.solve(solver=cp.CLARABEL)
        if alpha.value is None:
            raise RacebenchError(f"shortest path on {track.name}: Clarabel returned {problem.status}")
        return Raceline(track, np.asarray(alpha.value))


@hookimpl
def racebench_initializers():
    return [ShortestPath()]


@hookimpl
def racebench_vehicles():
    return [Path(__file__).with_name("f1-lowdrag.toml")]
