"""Hooks of the example plugin: one initializer and one vehicle."""

from pathlib import Path

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from racebench import Raceline, hookimpl
from racebench.errors import RacebenchError


class ShortestPath:
    """The shortest closed path inside the track limits (minus half the vehicle's width)."""

    name = "shortest"
    description = "shortest closed path inside the track limits (SOCP, cvxpy + Clarabel)"

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle) -> Raceline:
        n = track.n_points
        half = vehicle.optimization_width_m / 2
        c = np.column_stack([track.x_m, track.y_m])
        nrm = track.normal
        nxt = sp.eye(n, format="csr")[np.r_[1:n, 0]]  # cyclic shift: (nxt @ v)_i = v_{i+1}
        alpha = cp.Variable(n)
        # p_{i+1} - p_i with p_i = c_i + alpha_i n_i, one row per segment
        delta = (nxt @ c - c) + cp.multiply(cp.reshape(nxt @ alpha, (n, 1), order="C"), nxt @ nrm) \
            - cp.multiply(cp.reshape(alpha, (n, 1), order="C"), nrm)
        problem = cp.Problem(
            cp.Minimize(cp.sum(cp.norm(delta, 2, axis=1))),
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
