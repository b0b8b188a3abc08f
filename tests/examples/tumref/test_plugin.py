"""The track out to the reference and its line back onto racebench's grid; the reference itself
where a checkout is configured."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from racebench.track import Track
from racebench_tumref.child import seed_on_reference
from racebench_tumref.plugin import line_on_track, write_track_csv

from tests.conftest import circle_points


@pytest.fixture(scope="module")
def circle():
    return Track.from_points(*circle_points(100.0, half_width_m=6.0), name="circle", step_m=5.0)


def right_normals(xy):
    """The reference's normals (trajectory_planning_helpers' calc_splines): to the right of travel."""
    tangent = np.roll(xy, -1, axis=0) - np.roll(xy, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    return np.column_stack([tangent[:, 1], -tangent[:, 0]])


def test_the_track_file_is_the_track_densely_sampled(circle, tmp_path):
    write_track_csv(circle, tmp_path / "track.csv", 1.0)
    rows = np.loadtxt(tmp_path / "track.csv", delimiter=",")
    assert len(rows) == int(np.ceil(circle.length_m))
    assert np.allclose(np.hypot(rows[:, 0], rows[:, 1]), 100.0, atol=1e-3)
    assert np.allclose(rows[:, 2:], 6.0) and np.allclose(rows[0, :2], [circle.x_m[0], circle.y_m[0]])


def test_a_line_left_of_the_reference_line_is_positive_both_ways(circle):
    """n (the reference's, positive left) and d (racebench's, positive left) agree: a circle 2 m
    inside this counter-clockwise circle is n = d = +2, parallel (ξ = 0), on both grids."""
    phi = np.linspace(0, 2 * np.pi, 73, endpoint=False)  # the reference's own grid: 72 points
    ref_xy = 100.0 * np.column_stack([np.cos(phi), np.sin(phi)])
    reftrack = np.column_stack([ref_xy, np.full((73, 2), 6.0)])
    seed_xy = 98.0 * np.column_stack([np.cos(circle.s_m / 100), np.sin(circle.s_m / 100)])
    n, xi = seed_on_reference(reftrack, right_normals(ref_xy), 2 * np.pi * 100 / 73, seed_xy)
    assert np.allclose(n, 2.0, atol=2e-3) and np.allclose(xi, 0.0, atol=1e-3)
    arrays = {"reftrack": reftrack, "normvec": right_normals(ref_xy), "n_m": n,
              "v_mps": 30.0 + np.sin(phi), "ax_mps2": np.cos(phi)}
    line = line_on_track(circle, arrays, lap_time_s=20.5)
    assert np.allclose(line.d_m, 2.0, atol=2e-3) and line.lap_time_s == 20.5
    assert np.allclose(line.v_mps, 30.0 + np.sin(circle.s_m / 100), atol=2e-3)


@pytest.mark.slow
def test_the_reference_on_the_hairpin_beside_mintime(bench_env, tmp_path):
    """bench run as a user runs it: the reference seeded by cl beside mintime's reference profile
    (builtin hairpin, 12 m; ~1 min): both converge, laps within 0.5 %, the seed set every state."""
    env = bench_env
    run = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "run", "--init", "cl", "--solver", "tumref,mintime",
                          "-o", "mintime.profile=reference", "--track", "builtin:hairpin", "--vehicle", "tum-racecar",
                          "--step", "12", "--out", str(tmp_path), "--name", "t"], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    rows = pd.read_parquet(tmp_path / "t" / "results.parquet").set_index("solver")
    ref, ours = rows.loc["tumref"], rows.loc["mintime"]
    assert ref.status == "ok" and ref.solver_status == "Solve_Succeeded" and ref.iterations > 50
    assert ref.lap_time_s == pytest.approx(ours.lap_time_s, rel=5e-3)
    assert ref.metric_states_seeded == 1 + 4 * ref.metric_intervals and ref.metric_vehicle_changes_ini == 0
    assert json.loads(ref.options) == {"tumref.step_m": 12.0}
    report = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "report", str(tmp_path / "t"), "--no-plots"],
                            env=env, capture_output=True, text=True)
    assert report.returncode == 0, report.stderr[-2000:]


def test_a_reference_past_its_time_limit_is_a_failed_row(bench_env, tmp_path):
    """A run the reference does not finish is a row with its status; the batch exits 1, no traceback."""
    run = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "run", "--init", "cl", "--solver", "tumref",
                          "-o", "tumref.timeout_s=2", "--track", "builtin:hairpin", "--vehicle", "tum-racecar",
                          "--step", "12", "--out", str(tmp_path), "--name", "t"], env=bench_env, capture_output=True, text=True)
    assert run.returncode == 1 and "Traceback" not in run.stdout + run.stderr
    row = pd.read_parquet(tmp_path / "t" / "results.parquet").iloc[0]
    assert (row.status, row.solver_status) == ("failed", "timeout")
    assert "tumref.timeout_s = 2 s" in row.message


def test_a_wrong_checkout_variable_is_one_error_line_before_any_run(plugin_env, tmp_path):
    env = dict(plugin_env, RACEBENCH_TUMREF_DIR=str(tmp_path))
    run = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "run", "--init", "cl", "--solver", "tumref",
                          "--track", "builtin:hairpin", "--out", str(tmp_path / "out")], env=env, capture_output=True, text=True)
    assert run.returncode == 2 and not (tmp_path / "out").exists()
    assert run.stderr.strip().splitlines() == [
        f"error: tumref: $RACEBENCH_TUMREF_DIR='{tmp_path}' has no opt_mintime_traj/src/opt_mintime.py: "
        "it must name a checkout of TUMFTM/global_racetrajectory_optimization"]
