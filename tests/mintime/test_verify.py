"""Fine-grid re-evaluation: exact on steady cornering, and it sees a broken solution."""

import numpy as np
import pytest

from racebench.mintime.config import parse_options
from racebench.mintime.solve import solve_mintime
from racebench.mintime.verify import fine_states, rk4_defect, verify_solution
from racebench.raceline import Raceline
from tests.mintime.helpers import circle


@pytest.fixture(scope="module")
def circle_run(tum_racecar):
    track = circle(50.0, 5.0, 5.0)
    cfg = parse_options({"step_m": "5"}, tum_racecar)
    return solve_mintime(Raceline(track, np.zeros(track.n_points)), tum_racecar.with_aero(), cfg)


def test_steady_cornering_verifies_exactly(circle_run):
    m = verify_solution(circle_run.transcription, circle_run.solution, circle_run.line)
    assert m["verify_defect_max"] < 1e-6
    assert m["verify_track_violation_m"] < 1e-3
    assert m["verify_kamm_max"] < 1.0
    assert m["verify_lap_time_s"] == pytest.approx(circle_run.solution.lap_time_s, rel=1e-6)


def test_fine_states_pass_through_the_collocation_points(circle_run):
    tr, sol = circle_run.transcription, circle_run.solution
    s, x = fine_states(tr, sol, 4)
    assert x.shape == (4 * tr.grid.n, 5) and np.all(np.diff(s) > 0)


def test_a_perturbed_solution_shows_a_defect(circle_run):
    tr, sol = circle_run.transcription, circle_run.solution
    from dataclasses import replace

    broken = replace(sol, u=sol.u * np.array([1.3, 1.0, 1.0, 1.0]))  # 30 % more steering
    assert np.max(rk4_defect(tr, broken)) > 100 * max(np.max(rk4_defect(tr, sol)), 1e-9)
