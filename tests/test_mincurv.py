"""The minimum-curvature QP: spline matrices, known answers on a circle, an ellipse, TUM tracks."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from racebench import mincurv as mc
from racebench.errors import InputError
from racebench.track import Track


def circle(radius_m=50.0, w_left_m=5.0, w_right_m=5.0, n=160) -> Track:
    """A counter-clockwise circle on an exact grid: left (d > 0) is towards the centre."""
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return Track.from_grid(radius_m * np.cos(th), radius_m * np.sin(th), np.full(n, w_right_m),
                           np.full(n, w_left_m), length_m=2 * np.pi * radius_m, name="circle")


def ellipse(a_m=60.0, b_m=30.0, half_width_m=6.0, n=200) -> Track:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    w = np.full(n, half_width_m)
    return Track.from_points(a_m * np.cos(t), b_m * np.sin(t), w, w, name="ellipse")


def tum_root() -> Path:
    root = os.environ.get("RACEBENCH_DATA") or str(Path(__file__).resolve().parents[2] / "shared" / "data")
    db = Path(root) / "tracks" / "tum-racetrack-database"
    if not (db / "tracks").is_dir():
        pytest.fail("the TUM database is missing: set RACEBENCH_DATA to ../shared/data")
    return Path(root)


def test_spline_system_matches_scipy_periodic_spline():
    rng = np.random.default_rng(1)
    th = np.sort(rng.uniform(0, 2 * np.pi, 40))
    pts = np.column_stack([30 * np.cos(th), 20 * np.sin(th)])
    spline, knots = mc.closed_spline(pts)
    t_mat, d_mat = mc.spline_system(np.diff(knots))
    m = np.linalg.solve(t_mat.toarray(), d_mat @ pts)  # small N: dense solve is fine in a test
    assert np.allclose(m, spline(knots[:-1], 2), atol=1e-12)
    # curvature at the knots from first derivatives and M, as the QP linearizes it
    ref = CubicSpline(knots, np.vstack([pts, pts[:1]]), bc_type="periodic")
    d1 = ref(knots[:-1], 1)
    kappa = (d1[:, 0] * m[:, 1] - d1[:, 1] * m[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    lin = mc.linearize(pts)
    assert np.allclose(lin.kappa_radpm, kappa, atol=1e-12)
    assert np.allclose(lin.qx * m[:, 0] + lin.qy * m[:, 1], kappa, atol=1e-12)


def test_circle_reference_curvature_is_one_over_r():
    # chord-length knots on a circle overestimate κ by about (h/R)²/12 ≈ 1.3e-4 here
    track = circle(radius_m=50.0)
    assert np.allclose(mc.line_curvature(track, np.zeros(track.n_points)), 1 / 50.0, rtol=5e-4)


def test_circle_whose_inner_border_is_the_limit_keeps_alpha_zero_and_kappa_one_over_r():
    # Heilmeier's model (first derivatives frozen) favours the shorter concentric circle: with
    # the inner limit exactly at the reference line, the answer is α = 0, κ = 1/R.
    track = circle(radius_m=50.0, w_left_m=1.0, w_right_m=6.0)
    res = mc.min_curvature(track, width_m=2.0)
    assert res.converged
    assert np.max(np.abs(res.d_m)) < 1e-6
    assert np.allclose(res.kappa_radpm, 1 / 50.0, rtol=5e-4)


def test_wide_circle_line_is_the_concentric_circle_at_the_inner_limit():
    track = circle(radius_m=50.0, w_left_m=5.0, w_right_m=5.0)
    res = mc.min_curvature(track, width_m=2.0, margin_m=0.5, min_spacing_ratio=0.0)
    inner = 5.0 - 1.0 - 0.5
    assert np.allclose(res.d_m, inner, atol=1e-5)
    assert np.allclose(res.kappa_radpm, 1 / (50.0 - inner), rtol=5e-4)
    assert np.allclose(res.upper_m, inner) and np.allclose(res.lower_m, -inner)


def test_ellipse_line_is_inside_bounds_and_has_lower_curvature_than_centerline():
    track = ellipse()
    res = mc.min_curvature(track, width_m=2.0, margin_m=0.25)
    half = 1.0 + 0.25
    assert np.all(res.d_m <= track.w_left_m - half + 1e-9)
    assert np.all(res.d_m >= -track.w_right_m + half - 1e-9)
    k_cl = mc.line_curvature(track, np.zeros(track.n_points))
    assert res.objective < 0.85 * mc.curvature_cost(k_cl)
    assert np.max(np.abs(res.kappa_radpm)) < 0.6 * np.max(np.abs(k_cl))
    # the reported curvature is the line's own
    assert np.allclose(res.kappa_radpm, mc.line_curvature(track, res.d_m))
    # the line uses the room: it touches both limits somewhere
    assert res.d_m.max() > track.w_left_m[0] - half - 1e-3
    assert res.d_m.min() < -track.w_right_m[0] + half + 1e-3


def test_weighted_objective_also_beats_the_centerline():
    track = ellipse()
    res = mc.min_curvature(track, width_m=2.0, weighted=True)
    lin_cl = mc.linearize(mc._points(track, np.zeros(track.n_points)))
    assert res.converged
    assert res.objective < 0.9 * mc.curvature_cost(lin_cl.kappa_radpm, lin_cl.h_m)


def test_iqp_converges_and_the_curvature_change_falls_below_tol():
    track = ellipse()
    res = mc.min_curvature(track, width_m=2.0, tol_radpm=1e-5, max_iterations=30)
    dk = [h["dkappa_max_radpm"] for h in res.history[1:]]
    assert res.converged and 2 < res.iterations < 30
    assert len(res.history) == res.iterations + 1
    assert dk[-1] < 1e-5 and dk[-1] < dk[-2] < dk[-3]
    # the linearization at the converged line predicts its curvature
    assert res.history[-1]["lin_error_radpm"] < 1e-5
    single = mc.min_curvature(track, width_m=2.0, max_iterations=1)
    assert single.iterations == 1 and not single.converged
    assert res.objective < single.objective


def test_backends_agree_and_a_reused_solver_gives_the_fresh_answer():
    a = ellipse()
    b = ellipse(a_m=50.0, b_m=36.0, half_width_m=5.0)
    b = b.resampled(b.length_m / a.n_points)  # same N, other numbers everywhere
    assert a.n_points == b.n_points
    mc._CACHE.clear()
    fresh_b = mc.min_curvature(b, width_m=2.0)
    mc.min_curvature(a, width_m=2.0)  # the cached solver now holds a's numbers
    reused_b = mc.min_curvature(b, width_m=2.0)
    assert len([k for k in mc._CACHE if k[0] == "clarabel"]) == 1
    assert np.allclose(reused_b.d_m, fresh_b.d_m, atol=1e-9)
    via_cvxpy = mc.min_curvature(b, width_m=2.0, backend="cvxpy")
    assert via_cvxpy.iterations == fresh_b.iterations
    assert np.allclose(via_cvxpy.d_m, fresh_b.d_m, atol=1e-5)
    assert via_cvxpy.objective == pytest.approx(fresh_b.objective, rel=1e-7)


def test_infeasible_bounds_name_the_track_and_the_first_s():
    n = 200
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    w = np.full(n, 6.0)
    w[120:130] = 1.0  # 2 m wide there: too narrow for 2.5 m
    track = Track.from_points(60 * np.cos(t), 30 * np.sin(t), w, w, name="pinch")
    first = track.s_m[np.flatnonzero(track.w_left_m + track.w_right_m < 2.5)[0]]
    with pytest.raises(InputError, match=rf"track pinch: .* at s = {first:.1f} m"):
        mc.min_curvature(track, width_m=2.5)
    with pytest.raises(InputError, match="margin"):
        mc.min_curvature(ellipse(), width_m=2.0, margin_m=-1.0)
    with pytest.raises(InputError, match="backend"):
        mc.min_curvature(ellipse(), width_m=2.0, backend="osqp")


def test_clarabel_failure_carries_clarabel_status():
    with pytest.raises(mc.QpFailure, match="MaxIterations") as info:
        mc.min_curvature(ellipse(), width_m=2.0, qp_max_iter=2)
    assert info.value.status == "MaxIterations"


@pytest.mark.parametrize("name", ["Spielberg", "Oschersleben"])
def test_tum_tracks_sum_kappa_sq_no_worse_than_tums_line_in_its_limits(name):
    from racebench.plugins.tracks.tum import TumTracks

    tum_root()
    track = TumTracks().load(name, step_m=2.0)
    d_tum = track.lines["tum-raceline"]
    # TUM's line's own limits: the smallest clearance it keeps to either border
    half = min(np.min(track.w_left_m - d_tum), np.min(track.w_right_m + d_tum))
    bounds = (-track.w_right_m + half, track.w_left_m - half)
    res = mc.min_curvature(track, width_m=0.0, bounds_m=bounds)
    assert res.converged
    assert np.all((res.d_m >= bounds[0] - 1e-9) & (res.d_m <= bounds[1] + 1e-9))
    tum_cost = mc.curvature_cost(mc.line_curvature(track, d_tum))
    assert res.objective <= tum_cost
    assert np.sqrt(np.mean((res.d_m - d_tum) ** 2)) < 1.0  # the two lines agree closely


def test_frame_bound_keeps_the_line_off_the_centre_of_curvature():
    # R = 8 m with the inner border 0.5 m from the centre: the plain limit would be 6.5 m
    track = circle(radius_m=8.0, w_left_m=7.5, w_right_m=3.0, n=200)
    res = mc.min_curvature(track, width_m=2.0, min_spacing_ratio=0.5)
    assert np.allclose(res.upper_m, 4.0, rtol=1e-3)  # (1 − ρ)·R, R from the track's spline
    assert np.allclose(res.d_m, res.upper_m, atol=1e-6)
    assert np.allclose(res.kappa_radpm, 1 / (8.0 - res.d_m), rtol=5e-4)
    loose = mc.min_curvature(track, width_m=2.0, min_spacing_ratio=0.0)
    assert np.allclose(loose.upper_m, 6.5)


def test_frame_bound_without_room_names_track_and_s():
    track = circle(radius_m=8.0, w_left_m=10.0, w_right_m=1.0, n=200)
    with pytest.raises(InputError, match=r"track circle: at s = 0.0 m the reference line's curvature radius \(8.00 m\)"):
        mc.min_curvature(track, width_m=11.0)
    with pytest.raises(InputError, match="min_spacing_ratio"):
        mc.min_curvature(track, width_m=2.0, min_spacing_ratio=1.0)
