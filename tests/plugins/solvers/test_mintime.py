"""The ``mintime`` solver against known answers: steady cornering on a circle, the reference
implementation's lap time, seed independence, feasibility on a fine grid, clean failures."""

from dataclasses import replace

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.export import read_trajectory_csv, write_trajectory_csv
from racebench.harness.plugins import load_registry
from racebench.mintime.model import steady_state_lateral_accel, steady_state_speed
from racebench.plugins.solvers.mintime import MintimeSolver
from racebench.raceline import Raceline
from racebench.track import Track
from racebench.options import resolve
from tests.mintime.helpers import circle

SOLVER = MintimeSolver()
REFERENCE_SPIELBERG_S = 113.213  # TUM opt_mintime, same car, 3 m, shared/reference/tum-mintime.md
GRID_M = "8"  # Norisring's grid for the quality checks (between-point checks are sized for 8 m)


def centerline(track):
    return Raceline(track, np.zeros(track.n_points))


def test_registered_as_a_builtin_solver():
    assert isinstance(load_registry().solvers["mintime"], MintimeSolver)


@pytest.mark.parametrize("low_cog", [False, True])
def test_circle_is_steady_cornering_at_the_model_limit(tum_racecar, low_cog):
    """Constant width, aero off: the optimum hugs the inside edge at the steady-state limit."""
    car = tum_racecar.with_aero()
    if low_cog:  # then the closed-form axle limit applies (tests/mintime/test_model.py)
        car = replace(car, cog_height_m=0.01, rolling_resistance=0.0)
    track = circle(50.0, 5.0, 5.0)
    result = SOLVER.solve(centerline(track), car, resolve(SOLVER, {"step_m": "5"}))
    assert result.status == "ok", result.message
    inside = 5.0 - 0.5 * car.optimization_width_m
    radius = 50.0 - inside
    line = result.raceline
    assert np.allclose(line.d_m, inside, atol=1e-3)
    assert np.ptp(line.v_mps) < 1e-6 * line.v_mps.mean()
    expected = 2 * np.pi * radius / steady_state_speed(car, radius)
    assert line.lap_time_s == pytest.approx(expected, rel=0.01)
    if low_cog:
        closed_form = 2 * np.pi * np.sqrt(radius / steady_state_lateral_accel(car))
        assert line.lap_time_s == pytest.approx(closed_form, rel=0.01)


@pytest.fixture(scope="module")
def norisring_cl(tum_track, tum_racecar):
    track = tum_track("Norisring")
    return track, SOLVER.solve(centerline(track), tum_racecar, resolve(SOLVER, {"step_m": GRID_M}))


@pytest.mark.slow
def test_solution_holds_on_a_finer_grid_and_its_lap_time_is_consistent(norisring_cl, tmp_path):
    _track, result = norisring_cl
    assert result.status == "ok" and result.solver_status == "Solve_Succeeded"
    m, line = result.metrics, result.raceline
    # constraints between the collocation points (10 per interval, γ_y quasi-steady there)
    assert m["verify_kamm_max"] < 1.10 and m["verify_kamm_p99"] < 1.02
    assert m["verify_power_max_ratio"] < 1.001
    assert m["verify_track_violation_m"] < 0.15  # 8 m intervals: polynomial overshoot between points
    assert m["verify_defect_max"] < 0.05  # RK4 re-integration of each interval vs the next state
    # lap time: objective's quadrature = fine-grid integral = Σ ds/v along the line itself
    assert m["verify_lap_time_s"] == pytest.approx(line.lap_time_s, rel=1e-4)
    assert m["line_lap_time_s"] == pytest.approx(line.lap_time_s, rel=3e-3)
    assert line.lap_time_s < m["objective"] < 1.01 * line.lap_time_s  # small smoothing penalties
    # what every run records
    assert {"build", "ipopt", "function_evals", "total"} <= set(result.timings_s)
    assert result.timings_s["function_evals"] < result.timings_s["ipopt"] < result.timings_s["total"]
    assert len(result.history) == result.iterations + 1
    assert {"iteration", "objective", "inf_pr", "inf_du"} <= set(result.history[0])
    assert result.history[-1]["inf_pr"] < 1e-6
    for name in ("n_m", "delta_rad", "f_drive_n", "f_brake_n", "gamma_y_n", "beta_rad", "ay_mps2"):
        assert line.extra[name].shape == line.d_m.shape
    rows = read_trajectory_csv(write_trajectory_csv(line, tmp_path / "norisring.csv"))
    assert np.allclose(rows[:-1, 5], line.v_mps, atol=1e-6)


@pytest.mark.slow
def test_same_seed_same_iterations(tum_track, tum_racecar):
    """Bit-identical iterates, 30 of them on a real circuit (a full solve adds time, not proof)."""
    track = tum_track("Norisring")
    opts = resolve(SOLVER, {"step_m": "16", "max_iter": "30"})
    runs = [SOLVER.solve(centerline(track), tum_racecar, opts) for _ in range(2)]
    assert runs[0].iterations == runs[1].iterations == 30
    assert runs[0].metrics["last_iterate_lap_time_s"] == runs[1].metrics["last_iterate_lap_time_s"]
    for key in ("inf_pr", "inf_du", "objective"):
        assert [h[key] for h in runs[0].history] == [h[key] for h in runs[1].history]


@pytest.mark.slow
def test_far_and_full_seeds_reach_the_same_lap_time(tum_track, tum_racecar):
    """A line weaving across the track, and the centerline with every state seeded (--seed full),
    reach the centerline's optimum. On 10 m: the same claim as on 8 m at a third of the time
    (the full seed takes 180 iterations on 8 m, 130 on 10 m)."""
    track = tum_track("Norisring")
    half = 0.5 * (track.w_left_m + track.w_right_m) - 0.5 * tum_racecar.optimization_width_m
    mid = 0.5 * (track.w_left_m - track.w_right_m)
    seeds = {
        "cl": (np.zeros(track.n_points), "geometry"),
        "weave": (mid + 0.6 * half * np.sin(14 * np.pi * track.s_m / track.length_m), "geometry"),
        "cl, full seed": (np.zeros(track.n_points), "full"),
    }
    laps = {}
    for name, (d, mode) in seeds.items():
        result = SOLVER.solve(Raceline(track, d), tum_racecar, resolve(SOLVER, {"step_m": "10", "seed": mode}))
        assert result.status == "ok", name
        laps[name] = result.raceline.lap_time_s
    assert laps["weave"] == pytest.approx(laps["cl"], rel=0.005) and laps["cl, full seed"] == pytest.approx(laps["cl"], rel=0.005)


@pytest.mark.slow
def test_reference_parameter_set_matches_the_reference_lap_time(tum_track, tum_racecar):
    """Test-sized: the reference's formulation (path constraints at interval ends) on a 9 m grid
    instead of 3 m; benchmarks/mintime_reference.py runs the full 3 m comparison. The coarse
    grid's bias is known and one-sided: +0.23 % at 6 m, +0.47 % at 9 m, +0.84 % at 12 m."""
    result = SOLVER.solve(centerline(tum_track("Spielberg")), tum_racecar,
                          resolve(SOLVER, {"step_m": "9", "path_points": "end", "verify": "false"}))
    assert result.status == "ok"
    assert 1.0 < result.raceline.lap_time_s / REFERENCE_SPIELBERG_S < 1.0075


def test_a_car_that_cannot_turn_fails_with_ipopts_status_and_why(tum_racecar):
    result = SOLVER.solve(centerline(circle(30.0, 5.0, 5.0)), replace(tum_racecar, steer_max_rad=0.02), resolve(SOLVER, {"step_m": "5"}))
    assert result.status == "failed" and result.raceline is None
    assert result.solver_status == "Infeasible_Problem_Detected"
    assert "cannot turn the tightest corner" in result.message and result.iterations > 0


def test_a_track_too_narrow_fails_with_ipopts_status_and_why(tum_racecar):
    base = circle(30.0, 5.0, 5.0)
    w = base.w_left_m.copy()
    w[12:15] = 1.0
    track = Track.from_grid(base.x_m, base.y_m, w, w, length_m=base.length_m, name="pinch")
    result = SOLVER.solve(centerline(track), tum_racecar, resolve(SOLVER, {"step_m": "5"}))
    assert result.status == "failed" and result.solver_status == "Infeasible_Problem_Detected"
    assert "narrower than the vehicle's optimization width (3.40 m): 2.00 m at s =" in result.message


@pytest.mark.parametrize("option, status, words", [
    ({"max_iter": "3"}, "Maximum_Iterations_Exceeded", "iteration cap (max_iter = 3)"),
    ({"max_time_s": "0.01"}, "Maximum_WallTime_Exceeded", "time cap (max_time_s = 0.01)"),
])
def test_caps_are_recorded_as_such(tum_racecar, option, status, words):
    result = SOLVER.solve(centerline(circle(60.0, 6.0, 4.0)), tum_racecar, resolve(SOLVER, {"step_m": "4", **option}))
    assert result.status == "failed" and result.solver_status == status and words in result.message
    assert result.history and result.metrics["last_iterate_lap_time_s"] > 0


@pytest.mark.slow
def test_coarse_to_fine_reaches_the_direct_solution(norisring_cl, tum_racecar):
    track, direct = norisring_cl
    result = SOLVER.solve(centerline(track), tum_racecar, resolve(SOLVER, {"step_m": GRID_M, "coarse_step_m": "16"}))
    assert result.status == "ok"
    assert result.metrics["coarse_iterations"] > 0
    assert {h["stage"] for h in result.history} == {0.0, 1.0}
    assert result.raceline.lap_time_s == pytest.approx(direct.raceline.lap_time_s, rel=1e-3)


@pytest.mark.slow
def test_f1_and_roboracer_run(tum_track, tum_racecar, f1, roboracer, norisring_cl):
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track, racecar = norisring_cl
    fast = SOLVER.solve(centerline(track), f1, resolve(SOLVER, {"step_m": "12"}))
    assert fast.status == "ok"
    assert fast.raceline.lap_time_s < 0.8 * racecar.raceline.lap_time_s  # 1.6 μ, downforce, 740 kW
    small = BuiltinTracks().load("roboracer-l", 0.1)
    # the small cars' default step (0.3 m; at 0.15 m IPOPT ended in Restoration_Failed here)
    result = SOLVER.solve(centerline(small), roboracer, resolve(SOLVER, {}))
    assert result.status == "ok", result.message
    assert result.metrics["step_m"] == pytest.approx(0.3, rel=0.01) and result.metrics["verify_kamm_max"] < 1.02
    v = result.raceline.v_mps
    assert np.all(v <= roboracer.v_max_mps + 1e-6) and result.raceline.lap_time_s == pytest.approx(
        result.metrics["line_lap_time_s"], rel=3e-3)


def test_bad_options_raise_input_errors(tum_racecar):
    with pytest.raises(InputError, match="unknown option 'mintime.steps'"):
        SOLVER.solve(centerline(circle(30.0, 5.0, 5.0)), tum_racecar, resolve(SOLVER, {"steps": "3"}))


@pytest.mark.slow
def test_cl_mc_and_expert_seeds_reach_the_same_lap_time(tum_racecar, tmp_path, monkeypatch):
    """The study's three seeds on a real circuit, each through its own plugin: cl, mc, and gt
    (the expert line built from the 2025 race telemetry, written as a dataset file and served
    by the tum track plugin)."""
    from racebench.dataset.build import BuildOptions, build_track, dataset_payload
    from racebench.dataset.files import write_dataset
    from racebench.plugins.telemetry.f1race import F1RaceLaps
    from racebench.plugins.tracks.tum import TumTracks

    source = F1RaceLaps()
    track = TumTracks().load("Spielberg", 2.0)
    build = build_track(source.session("Spielberg", source.default_location()), track, BuildOptions())
    write_dataset("Spielberg", *dataset_payload(build, BuildOptions()), tmp_path)
    monkeypatch.setenv("RACEBENCH_DATASET", str(tmp_path))
    track = TumTracks().load("Spielberg", 2.0)
    reg = load_registry()
    laps, iterations = {}, {}
    for name in ("cl", "mc", "gt"):
        init = reg.initializers[name]
        assert init.skip_reason(track, tum_racecar) is None, name
        result = SOLVER.solve(init.generate(track, tum_racecar, resolve(init)), tum_racecar, resolve(SOLVER, {"step_m": "24", "verify": "false"}))
        assert result.status == "ok", (name, result.message)
        laps[name], iterations[name] = result.raceline.lap_time_s, result.iterations
    assert max(laps.values()) < 1.005 * min(laps.values()), laps
    assert len(set(iterations.values())) > 1  # the seed does reach IPOPT


def test_progress_shows_ipopt_iterations_and_changes_nothing_else(tum_racecar, capsys):
    """``progress=5`` outside a terminal: a line every 5 IPOPT iterations; same solve as without."""
    track = circle(50.0, 5.0, 10.0)
    given = {"step_m": "10", "max_iter": "12", "verify": "false"}
    quiet = SOLVER.solve(centerline(track), tum_racecar, resolve(SOLVER, given))
    assert capsys.readouterr().out == ""
    shown = SOLVER.solve(centerline(track), tum_racecar, resolve(SOLVER, {**given, "progress": "5"}))
    lines = capsys.readouterr().out.splitlines()
    assert [line.partition(": objective ")[0] for line in lines] == [
        f"mintime circle: IPOPT iteration {i}" for i in (0, 5, 10)]
    assert all(", violation " in line for line in lines)
    assert (shown.iterations, shown.solver_status) == (quiet.iterations, quiet.solver_status)
    assert shown.metrics["objective"] == quiet.metrics["objective"]  # bit for bit: the callback only reads


def test_the_reference_profile_reaches_the_default_lap(tum_racecar):
    """``profile=reference`` changes the NLP (placement, scaling, rows, bounds), not the
    problem: on a small circuit at a coarse step both reach one lap; so does the reference's
    preprocessing of the line on top (``track_prep=tum``, its exact step and ⌈L/h⌉ intervals)."""
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("figure-eight", 15.0)
    default = SOLVER.solve(centerline(track), tum_racecar, resolve(SOLVER, {"step_m": "15"}))
    profiled = SOLVER.solve(centerline(track), tum_racecar,
                            resolve(SOLVER, {"step_m": "15", "profile": "reference", "track_prep": "tum"}))
    assert default.status == "ok" and profiled.status == "ok", profiled.message
    assert profiled.raceline.track.step_m == 15.0  # the reference's exact step (track_prep=tum)
    assert profiled.metrics["intervals"] == default.metrics["intervals"] + 1  # ⌈L/h⌉, not round(L/h)
    assert profiled.raceline.lap_time_s == pytest.approx(default.raceline.lap_time_s, rel=5e-3)
