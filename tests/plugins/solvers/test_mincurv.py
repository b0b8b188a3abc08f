"""The ``mincurv`` solver plugin: the MC line with its QSS speed profile, options, failures."""

from __future__ import annotations


import numpy as np
import pytest

from racebench.errors import InputError
from racebench.harness.plugins import load_registry
from racebench.mincurv import min_curvature
from racebench.raceline import Raceline
from racebench.track import Track
from racebench.options import resolve


@pytest.fixture(scope="module")
def registry():
    return load_registry()


@pytest.fixture(scope="module")
def f1(registry):
    return registry.vehicle("f1")


def ellipse() -> Track:
    t = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    w = np.full(200, 6.0)
    return Track.from_points(80 * np.cos(t), 40 * np.sin(t), w, w, name="ellipse")


def test_registered(registry):
    assert "mincurv" in registry.solvers and "mc" in registry.initializers
    assert registry.origin[("solvers", "mincurv")] == "solvers.mincurv"


def test_solve_gives_mc_line_qss_speed_and_a_faster_lap_than_the_centerline(registry, f1):
    track = ellipse()
    seed = Raceline(track, np.zeros(track.n_points))
    res = registry.solvers["mincurv"].solve(seed, f1, resolve(registry.solvers["mincurv"]))
    assert res.status == "ok" and res.solver_status == "Solved" and res.message == ""
    line = res.raceline
    assert np.allclose(line.d_m, min_curvature(track, f1.optimization_width_m).d_m, atol=1e-9)
    half = f1.optimization_width_m / 2
    assert np.all(np.abs(line.d_m) <= 6.0 - half + 1e-9)
    assert line.v_mps is not None and np.all(line.v_mps > 0)
    cl = registry.solvers["qss"].solve(seed, f1, resolve(registry.solvers["qss"], {})).raceline
    assert line.lap_time_s < cl.lap_time_s - 0.1
    assert res.iterations == len(res.history) - 1 >= 2
    assert res.metrics["iqp_converged"] == 1.0
    assert res.metrics["kappa_sq_sum"] == pytest.approx(res.history[-1]["objective"])
    assert {"qp", "linearize", "mincurv", "qss"} <= set(res.timings_s)


def test_options_change_the_limits_and_backends_agree(registry, f1):
    track = ellipse()
    seed = Raceline(track, np.zeros(track.n_points))
    solver = registry.solvers["mincurv"]
    wide = solver.solve(seed, f1, resolve(solver, {"width_m": "6", "margin_m": "0.5"})).raceline
    assert np.max(np.abs(wide.d_m)) <= 6.0 - 3.0 - 0.5 + 1e-9
    assert np.max(np.abs(wide.d_m)) > 2.4  # it still uses the (smaller) room
    # the same QPs: cvxpy solves every QP to 1e-8, so the direct path does too here (early_tol=0)
    a = solver.solve(seed, f1, resolve(solver, {"backend": "clarabel", "early_tol": "0"})).raceline
    b = solver.solve(seed, f1, resolve(solver, {"backend": "cvxpy"})).raceline
    assert np.allclose(a.d_m, b.d_m, atol=1e-5)
    weighted = solver.solve(seed, f1, resolve(solver, {"weighted": "true", "iterations": "3", "tol_radpm": "1e-9"}))
    assert weighted.iterations == 3 and weighted.message.startswith("IQP stopped at the cap of 3")
    wide_no_margin = solver.solve(seed, f1, resolve(solver, {"width_m": "6"})).raceline.d_m
    assert np.max(np.abs(wide_no_margin)) <= 3.0 + 1e-9


@pytest.mark.parametrize("options, match", [
    ({"widht_m": "2"}, "unknown option 'mincurv.widht_m' \\(did you mean 'width_m'\\?\\)"),
    ({"weighted": "maybe"}, "mincurv.weighted='maybe': must be true or false"),
    ({"iterations": "many"}, "mincurv.iterations='many': must be a whole number"),
    ({"backend": "osqp"}, "mincurv.backend='osqp': must be one of piqp, clarabel, cvxpy"),
    ({"margin_m": "5"}, "track ellipse: too narrow"),
    ({"width_m": "inf"}, "mincurv.width_m='inf': must be a finite number"),
    ({"margin_m": "1e308"}, "mincurv.margin_m='1e308': must be ≤ 1000"),
])
def test_bad_options_are_one_line_input_errors(registry, f1, options, match):
    track = ellipse()
    solver = registry.solvers["mincurv"]
    with pytest.raises(InputError, match=match):
        solver.solve(Raceline(track, np.zeros(track.n_points)), f1, resolve(solver, options))


def test_clarabel_failure_is_a_failed_result_with_clarabels_status(registry, f1):
    track = ellipse()
    res = registry.solvers["mincurv"].solve(Raceline(track, np.zeros(track.n_points)), f1, resolve(registry.solvers["mincurv"], {"qp_max_iter": "2"}))
    assert res.status == "failed" and res.raceline is None
    assert res.solver_status == "MaxIterations"
    assert "track ellipse" in res.message and "MaxIterations" in res.message


@pytest.mark.parametrize("name", ["Spielberg", "Norisring"])
def test_tum_track_mc_line_is_faster_than_the_centerline(registry, f1, name, shared_data):
    track = registry.track_providers["tum"].load(name, 2.0)
    seed = Raceline(track, np.zeros(track.n_points))
    res = registry.solvers["mincurv"].solve(seed, f1, resolve(registry.solvers["mincurv"], {}))
    assert res.status == "ok" and res.metrics["iqp_converged"] == 1.0
    cl = registry.solvers["qss"].solve(seed, f1, resolve(registry.solvers["qss"], {})).raceline
    assert res.raceline.lap_time_s < 0.95 * cl.lap_time_s


def test_same_run_gives_bit_identical_results_alone_after_other_runs_and_in_reverse_order(registry, f1):
    # the issue: lap 103.12166474591274 s after a resume, 103.12166462239725 s in a clean run
    from racebench.plugins.tracks.builtin import BuiltinTracks

    solver = registry.solvers["mincurv"]
    tracks = [BuiltinTracks().load(name, 4.0) for name in ("hairpin", "chicane")]
    tracks.append(tracks[1].resampled(tracks[1].length_m / tracks[0].n_points))  # same N as hairpin

    def run(track):
        res = solver.solve(Raceline(track, np.zeros(track.n_points)), f1, {})
        return res.raceline.lap_time_s, res.raceline.d_m, res.metrics

    forward = [run(t) for t in tracks]
    backward = [run(t) for t in reversed(tracks)][::-1]
    alone = run(tracks[2])
    for one, two in zip(forward, backward):
        assert one[0] == two[0] and np.array_equal(one[1], two[1]) and one[2] == two[2]
    assert alone[0] == forward[2][0] and np.array_equal(alone[1], forward[2][1])
