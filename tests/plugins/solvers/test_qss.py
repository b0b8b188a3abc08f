"""The qss plugin: a thin adapter over racebench.qss."""

import numpy as np

from racebench.plugins.solvers.qss import QssSolver
from racebench.raceline import Raceline
from racebench.options import resolve


def test_qss_is_fast_and_consistent(circle_track, f1):
    line = Raceline(circle_track, np.zeros(circle_track.n_points))
    r = QssSolver().solve(line, f1, resolve(QssSolver(), {}))
    assert r.status == "ok" and r.timings_s["solve"] < 1.0
    assert r.raceline.lap_time_s > 0 and np.all(r.raceline.v_mps > 0)
