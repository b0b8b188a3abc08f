"""The minimum-curvature QP: spline matrices, known answers on a circle, an ellipse, TUM tracks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from racebench import mincurv as mc
from racebench.data import root_of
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
    root = root_of("tracks/tum-racetrack-database")
    if root is None:
        pytest.fail("the TUM database is missing: put it at ../shared/data or set RACEBENCH_DATA")
    return root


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


@pytest.mark.parametrize("radius_m, w_left_m, w_right_m, width_m, margin_m", [
    (10.0, 4.0, 4.0, 2.0, 0.0),  # the ring: the old IQP ended at radius 7.25 m
    (50.0, 5.0, 5.0, 2.0, 0.5),
    (200.0, 6.0, 6.0, 2.5, 0.0),
    (20.0, 2.0, 8.0, 2.0, 0.25),  # asymmetric: much more room outside
    (50.0, 1.0, 6.0, 2.0, 0.0),  # inner limit at the reference line
])
@pytest.mark.parametrize("backend", ["piqp", "clarabel"])
def test_ring_line_is_the_outer_border_less_half_width_and_margin(radius_m, w_left_m, w_right_m,
                                                                  width_m, margin_m, backend):
    # ∫κ²ds = 2π/r falls with r: the minimum-curvature line on a ring is its outer limit
    track = circle(radius_m=radius_m, w_left_m=w_left_m, w_right_m=w_right_m,
                   n=max(int(2 * np.pi * radius_m / 1.0), 128))
    res = mc.min_curvature(track, width_m=width_m, margin_m=margin_m, min_spacing_ratio=0.0, backend=backend)
    outer = -(w_right_m - 0.5 * width_m - margin_m)  # d < 0 is away from the centre
    assert res.converged
    assert np.allclose(res.d_m, outer, atol=1e-6)
    assert np.allclose(res.kappa_radpm, 1 / (radius_m - outer), rtol=5e-4)
    objectives = [h["objective"] for h in res.history]
    assert all(b <= a for a, b in zip(objectives, objectives[1:]))  # never rises
    assert res.objective == pytest.approx(2 * np.pi / (radius_m - outer), rel=1e-3)  # ∫κ²ds
    # unweighted Σκ² (N/r²) also falls with r
    flat = mc.min_curvature(track, width_m=width_m, margin_m=margin_m, min_spacing_ratio=0.0,
                            weighted=False, backend=backend)
    assert np.allclose(flat.d_m, outer, atol=1e-6)


def test_an_iqp_started_from_another_line_reaches_the_rings_known_answer():
    # start_m (the coarse-to-fine lever's hook): from the inner limit, 2π/r rises to the start's
    # cost, and the IQP still ends on the outer limit; out-of-bounds starts are clipped
    track = circle(radius_m=50.0, w_left_m=5.0, w_right_m=5.0, n=314)
    inner, outer = 4.0, -4.0
    res = mc.min_curvature(track, width_m=2.0, min_spacing_ratio=0.0, start_m=np.full(314, 9.0))
    assert res.history[0]["objective"] == pytest.approx(2 * np.pi / (50.0 - inner), rel=1e-3)
    assert res.converged and np.allclose(res.d_m, outer, atol=1e-6)
    with pytest.raises(InputError, match="track circle: start_m must be 314 finite offsets"):
        mc.min_curvature(track, width_m=2.0, start_m=np.zeros(313))


def test_frozen_model_on_a_ring_is_rejected_rather_than_raising_the_curvature():
    # Heilmeier's frozen-derivative model moves a ring's line inwards (more curvature): the
    # IQP measures the line's true cost and keeps the reference line instead
    track = circle(radius_m=10.0, w_left_m=4.0, w_right_m=4.0, n=64)
    res = mc.min_curvature(track, width_m=2.0, linearization="frozen", min_spacing_ratio=0.0)
    assert np.max(np.abs(res.d_m)) == 0.0
    assert res.objective == res.history[0]["objective"]
    assert res.history[-1]["step"] == 0.0


def test_exact_model_is_the_derivative_of_the_splines_curvature():
    # J = ∂κ/∂(α, M) with T₀ dM + G dα = 0 gives the total dκ/dα: compare with central differences
    n = 40
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    track = Track.from_grid(60 * np.cos(th), 30 * np.sin(th), np.full(n, 5.0), np.full(n, 5.0),
                            length_m=2 * np.pi * 45, name="e")
    alpha = np.random.default_rng(0).uniform(-2, 2, n)
    lin = mc.linearize(mc._points(track, alpha))
    g, r, blocks = mc.curvature_jacobian(lin, track.normal, alpha)
    t_mat = mc.spline_system(lin.h_m)[0].toarray()

    def band(b):
        out = np.zeros((n, n))
        for k, off in enumerate((-1, 0, 1)):
            out[np.arange(n), (np.arange(n) + off) % n] += b[k]
        return out

    def two(j0, j1):
        out = np.diag(j0)
        out[np.arange(n), (np.arange(n) + 1) % n] += j1
        return out

    dm = [-np.linalg.solve(t_mat, band(g[c])) for c in (0, 1)]
    m = lin.m_1pm
    for c in (0, 1):  # the linearized spline equations hold at the linearization point
        assert np.allclose(t_mat @ m[:, c] + band(g[c]) @ alpha, r[c], atol=1e-12)
    eps = 1e-6
    fd_k, fd_m = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        da = np.zeros(n)
        da[j] = eps
        hi, lo = (mc.linearize(mc._points(track, alpha + s * da)) for s in (1, -1))
        fd_k[:, j] = (hi.kappa_radpm - lo.kappa_radpm) / (2 * eps)
        fd_m[:, j] = (hi.kappa_mid_radpm - lo.kappa_mid_radpm) / (2 * eps)
    for (jac, e), fd, kappa in zip(blocks, (fd_k, fd_m), (lin.kappa_radpm, lin.kappa_mid_radpm)):
        total = two(jac["a0"], jac["a1"]) + two(jac["x0"], jac["x1"]) @ dm[0] + two(jac["y0"], jac["y1"]) @ dm[1]
        assert np.max(np.abs(total - fd)) < 1e-7 * np.max(np.abs(fd))
        at_0 = e + two(jac["a0"], jac["a1"]) @ alpha + two(jac["x0"], jac["x1"]) @ m[:, 0] + two(jac["y0"], jac["y1"]) @ m[:, 1]
        assert np.allclose(at_0, kappa, atol=1e-14)
    # the weights' gradient (weighted objective, κ held fixed)
    grad = mc._weight_gradient(lin, track.normal)

    def cost_frozen_kappa(a):
        wk, wm = mc.simpson_weights(mc.linearize(mc._points(track, a)).h_m, True)
        return np.sum(wk * lin.kappa_radpm**2) + np.sum(wm * lin.kappa_mid_radpm**2)

    fd = [(cost_frozen_kappa(alpha + eps * np.eye(n)[j]) - cost_frozen_kappa(alpha - eps * np.eye(n)[j])) / (2 * eps)
          for j in range(n)]
    assert np.allclose(grad, fd, atol=1e-8)


def test_ellipse_line_is_inside_bounds_and_has_lower_curvature_than_centerline():
    track = ellipse()
    res = mc.min_curvature(track, width_m=2.0, margin_m=0.25)
    half = 1.0 + 0.25
    assert np.all(res.d_m <= track.w_left_m - half + 1e-9)
    assert np.all(res.d_m >= -track.w_right_m + half - 1e-9)
    k_cl = mc.line_curvature(track, np.zeros(track.n_points))
    cost_cl = mc.line_cost(mc.linearize(mc._points(track, np.zeros(track.n_points))), weighted=True)
    assert res.objective < 0.85 * cost_cl
    assert res.objective == pytest.approx(mc.line_cost(mc.linearize(mc._points(track, res.d_m)), True), rel=1e-12)
    assert np.max(np.abs(res.kappa_radpm)) < 0.6 * np.max(np.abs(k_cl))
    # the reported curvature is the line's own
    assert np.allclose(res.kappa_radpm, mc.line_curvature(track, res.d_m))
    # the line uses the room: it touches both limits somewhere
    assert res.d_m.max() > track.w_left_m[0] - half - 1e-3
    assert res.d_m.min() < -track.w_right_m[0] + half + 1e-3


def test_unweighted_objective_also_beats_the_centerline_and_each_is_best_on_its_own_measure():
    track = ellipse()
    flat = mc.min_curvature(track, width_m=2.0, weighted=False)
    geo = mc.min_curvature(track, width_m=2.0, weighted=True)
    lin_cl = mc.linearize(mc._points(track, np.zeros(track.n_points)))
    assert flat.converged and geo.converged
    assert flat.objective < 0.9 * mc.line_cost(lin_cl, weighted=False)
    # each line is the better one on the measure it minimizes (the old frozen model failed this)
    lin_flat, lin_geo = (mc.linearize(mc._points(track, r.d_m)) for r in (flat, geo))
    assert mc.line_cost(lin_flat, False) <= mc.line_cost(lin_geo, False)
    assert mc.line_cost(lin_geo, True) <= mc.line_cost(lin_flat, True)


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


def test_same_call_gives_bit_identical_results_whatever_ran_before():
    # the old cache reused one Clarabel solver per N through update(): b's answer depended on
    # whether a had built that solver (hairpin: objectives 0.11493196565866212 / ...3366711035)
    a = ellipse()
    b = ellipse(a_m=50.0, b_m=36.0, half_width_m=5.0)
    b = b.resampled(b.length_m / a.n_points)  # same N, other numbers everywhere
    assert a.n_points == b.n_points
    for backend in mc.BACKENDS:
        mc._CACHE.clear()
        fresh_b = mc.min_curvature(b, width_m=2.0, backend=backend)
        fresh_a = mc.min_curvature(a, width_m=2.0, backend=backend)  # a after b
        again_b = mc.min_curvature(b, width_m=2.0, backend=backend)  # b after a
        mc._CACHE.clear()
        again_a = mc.min_curvature(a, width_m=2.0, backend=backend)  # a first
        for one, two in ((fresh_b, again_b), (fresh_a, again_a)):
            assert np.array_equal(one.d_m, two.d_m)
            assert one.objective == two.objective
            assert [h["qp_iterations"] for h in one.history] == [h["qp_iterations"] for h in two.history]


def test_backends_agree():
    b = ellipse(a_m=50.0, b_m=36.0, half_width_m=5.0)
    # the same QPs, all bounds in each and all to 1e-8 (the cvxpy backend neither screens nor
    # solves early QPs loosely)
    direct = mc.min_curvature(b, width_m=2.0, screen_m=0.0, early_tol=0.0)
    via_cvxpy = mc.min_curvature(b, width_m=2.0, backend="cvxpy")
    assert via_cvxpy.iterations == direct.iterations
    assert np.allclose(via_cvxpy.d_m, direct.d_m, atol=1e-5)
    assert via_cvxpy.objective == pytest.approx(direct.objective, rel=1e-7)


@pytest.mark.parametrize("track_name", ["builtin:chicane", "tum:Spielberg"])
def test_piqp_reaches_clarabels_optimum(track_name):
    # the default backend: PIQP for each QP (bounds as variable bounds, nothing screened); the
    # same optimum as Clarabel's QPs, screened and early as they are (docs/mincurv.md: 21 TUM
    # tracks within 3 mm and 1e-7)
    kind, name = track_name.split(":")
    if kind == "tum":
        from racebench.plugins.tracks.tum import TumTracks
        tum_root()
        track = TumTracks().load(name, 2.0)
    else:
        from racebench.plugins.tracks.builtin import BuiltinTracks
        track = BuiltinTracks().load(name, 2.0)
    via_piqp = mc.min_curvature(track, 2.5)
    via_clarabel = mc.min_curvature(track, 2.5, backend="clarabel")
    assert via_piqp.converged and via_clarabel.converged
    assert sum(h["qp_fallbacks"] for h in via_piqp.history) == 0  # PIQP solved every QP itself
    assert via_piqp.objective == pytest.approx(via_clarabel.objective, rel=1e-6)
    assert np.max(np.abs(via_piqp.d_m - via_clarabel.d_m)) < 0.01
    assert np.all((via_piqp.d_m >= via_piqp.lower_m) & (via_piqp.d_m <= via_piqp.upper_m))


def test_a_qp_piqp_does_not_solve_is_solved_by_clarabel(monkeypatch):
    # PIQP stopped after one iteration on every QP: each is solved by Clarabel exactly as the
    # clarabel backend solves it, so the line is Clarabel's to the last bit
    import racebench.mincurv.qp as qp

    b = ellipse(a_m=50.0, b_m=36.0, half_width_m=5.0)
    clarabel_only = mc.min_curvature(b, width_m=2.0, backend="clarabel")
    monkeypatch.setattr(qp, "PIQP_MAX_ITER", 1)
    res = mc.min_curvature(b, width_m=2.0)
    assert [h["qp_fallbacks"] for h in res.history[1:]] == [1] * res.iterations
    assert np.array_equal(res.d_m, clarabel_only.d_m) and res.objective == clarabel_only.objective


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
def test_tum_tracks_integral_kappa_sq_no_worse_than_tums_line_in_its_limits(name):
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
    tum_cost = mc.line_cost(mc.linearize(mc._points(track, d_tum)), weighted=True)  # ∫κ²ds
    assert res.objective <= tum_cost
    # TUM's line comes from Heilmeier's frozen model: ours with that model agrees closely (the
    # exact model finds lines with less ∫κ²ds that differ more: Oschersleben 1.8 m RMSE)
    frozen = mc.min_curvature(track, width_m=0.0, bounds_m=bounds, linearization="frozen")
    assert np.sqrt(np.mean((frozen.d_m - d_tum) ** 2)) < 1.0
    assert res.objective <= frozen.objective
    # the converged line's true cost is no higher than after the first QP, and never rose
    objectives = [h["objective"] for h in res.history]
    assert res.objective <= objectives[1]
    assert all(b <= a for a, b in zip(objectives, objectives[1:]))


def test_frame_bound_keeps_the_line_off_the_centre_of_curvature():
    # R = 8 m with the inner border 0.5 m from the centre: the plain limit would be 6.5 m
    track = circle(radius_m=8.0, w_left_m=7.5, w_right_m=3.0, n=200)
    res = mc.min_curvature(track, width_m=2.0, min_spacing_ratio=0.5)
    assert np.allclose(res.upper_m, 4.0, rtol=1e-3)  # (1 − ρ)·R, R from the track's spline
    assert np.allclose(res.d_m, -2.0, atol=1e-6)  # and the line is the outer limit
    assert np.allclose(res.kappa_radpm, 1 / (8.0 - res.d_m), rtol=5e-4)
    loose = mc.min_curvature(track, width_m=2.0, min_spacing_ratio=0.0)
    assert np.allclose(loose.upper_m, 6.5)


def test_frame_bound_without_room_names_track_and_s():
    track = circle(radius_m=8.0, w_left_m=7.5, w_right_m=1.0, n=200)
    with pytest.raises(InputError, match=r"track circle: at s = 0.0 m the reference line's curvature radius \(8.00 m\)"):
        mc.min_curvature(track, width_m=4.0, min_spacing_ratio=0.9)
    with pytest.raises(InputError, match="min_spacing_ratio"):
        mc.min_curvature(track, width_m=2.0, min_spacing_ratio=1.0)


@pytest.mark.parametrize("weighted", [True, False])
def test_hairpin_line_never_raises_its_true_cost_and_repeats_bit_identically(weighted):
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("hairpin", 2.0)
    res = mc.min_curvature(track, 2.0, weighted=weighted)
    objectives = [h["objective"] for h in res.history]
    assert res.converged
    assert res.objective <= objectives[1] < objectives[0]
    assert all(b <= a for a, b in zip(objectives, objectives[1:]))
    # the reported cost is the line's own, measured from its points
    assert res.objective == mc.line_cost(mc.linearize(mc._points(track, res.d_m)), weighted)
    again = mc.min_curvature(track, 2.0, weighted=weighted)  # the issue: 4.86 cm apart before
    assert np.array_equal(again.d_m, res.d_m) and again.objective == res.objective


def test_screened_bounds_give_the_optimum_of_all_bounds_and_of_the_cvxpy_formulation():
    # QPs after the first get only the bounds near the line; the answer is checked against the
    # rest. Same optimum as every QP with all bounds, and as the cvxpy formulation of the QP.
    # (Not the hairpin: there the IQP stops in a flat valley 0.69 m from the optimum at tol 1e-7,
    # and Clarabel through cvxpy ends 1.9 cm from Clarabel directly; docs/mincurv.md)
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("chicane", 2.0)
    full = mc.min_curvature(track, 2.0, screen_m=0.0)
    fast = mc.min_curvature(track, 2.0)  # the default, screen_m = 0.5 m
    via_cvxpy = mc.min_curvature(track, 2.0, backend="cvxpy")  # cvxpy: all bounds
    assert all(h["qp_solves"] == 1 for h in full.history[1:] + via_cvxpy.history[1:])
    for res in (fast, via_cvxpy):
        assert res.converged
        assert res.objective == pytest.approx(full.objective, rel=1e-6)
        assert np.max(np.abs(res.d_m - full.d_m)) < 0.01
        assert np.all((res.d_m >= res.lower_m) & (res.d_m <= res.upper_m))
    with pytest.raises(InputError, match="screen_m"):
        mc.min_curvature(track, 2.0, screen_m=-1.0)


def test_a_screened_qp_whose_answer_crosses_a_dropped_bound_is_solved_again():
    from racebench.mincurv.qp import _ClarabelQP, _qp_data
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("hairpin", 2.0)
    first = mc.min_curvature(track, 2.0, max_iterations=1, backend="clarabel")  # the line after one QP
    lin = mc.linearize(mc._points(track, first.d_m))
    qd = _qp_data(track, lin, first.d_m, first.lower_m, first.upper_m, True)
    all_bounds = _ClarabelQP(track.n_points, 200)
    alpha, *_, status, _ = all_bounds.solve(qd)
    screened = _ClarabelQP(track.n_points, 200)
    # only the bounds the line touches now: the QP's answer reaches others, found and added
    alpha_s, *_, status_s, _ = screened.solve(qd, (first.d_m, 1e-9))
    assert status == status_s == "Solved"
    assert screened.solves >= 2 and all_bounds.solves == 1
    assert np.max(np.abs(alpha_s - alpha)) < 1e-3
    assert np.all((alpha_s <= qd.ub + 1e-8) & (alpha_s >= qd.lb - 1e-8))


def test_inexact_early_qps_reach_the_optimum_of_exact_qps():
    # early_tol: QPs while the line moves by more than early_step_m are solved to 1e-4, the later
    # ones to Clarabel's 1e-8; the IQP ends on an exact QP, at the optimum of all-exact QPs
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("chicane", 2.0)
    exact = mc.min_curvature(track, 2.0, early_tol=0.0)
    fast = mc.min_curvature(track, 2.0)  # the default, early_tol = 1e-4
    tols = [h["qp_tol"] for h in fast.history[1:]]
    assert tols[0] == mc.DEFAULT_EARLY_TOL and tols[-1] == 0.0  # loose first, exact last
    assert all(h["qp_tol"] == 0.0 for h in exact.history)
    assert fast.converged
    assert sum(h["qp_iterations"] for h in fast.history) < sum(h["qp_iterations"] for h in exact.history)
    assert fast.objective == pytest.approx(exact.objective, rel=1e-6)
    assert np.max(np.abs(fast.d_m - exact.d_m)) < 0.01
    one = mc.min_curvature(track, 2.0, max_iterations=1)  # the only QP allowed is exact
    assert one.history[1]["qp_tol"] == 0.0
    for bad in ({"early_tol": -1e-4}, {"early_step_m": float("nan")}):
        with pytest.raises(InputError, match=next(iter(bad))):
            mc.min_curvature(track, 2.0, **bad)


def _hairpin_qp():
    """The hairpin's QP linearized at the line after one QP (bounds active in its answer)."""
    from racebench.mincurv.qp import _qp_data
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("hairpin", 2.0)
    first = mc.min_curvature(track, 2.0, max_iterations=1, backend="clarabel")
    lin = mc.linearize(mc._points(track, first.d_m))
    return track, _qp_data(track, lin, first.d_m, first.lower_m, first.upper_m, True)


def test_a_reused_solver_gives_the_answer_of_a_fresh_one():
    # reuse_solver: the second QP goes through DefaultSolver.update (no new solver), and with the
    # same numbers it gives the fresh solver's answer (the equilibration is applied in one step
    # instead of Ruiz's iterations, so not to the last bit)
    from racebench.mincurv.qp import _ClarabelQP

    track, qd = _hairpin_qp()
    fresh = _ClarabelQP(track.n_points, 200)
    alpha, *_ = fresh.solve(qd)
    reused = _ClarabelQP(track.n_points, 200, reuse=True)
    reused.solve(qd)
    alpha_r, *_, status, _ = reused.solve(qd)
    assert status == "Solved" and reused.builds == 1 and reused.solves == 2
    assert np.max(np.abs(alpha_r - alpha)) < 1e-6  # Clarabel's 1e-8 gap and feasibility tolerance


def test_the_active_guess_is_kept_only_when_it_is_the_qps_optimum():
    # active_guess: the equality QP of the last exact answer's active bounds solves the same QP
    # again; a wrong guess (no bound active) fails the KKT check and the QP is solved as usual
    from racebench.mincurv.qp import _ClarabelQP

    track, qd = _hairpin_qp()
    qp = _ClarabelQP(track.n_points, 200, guess=True)
    ipm = qp.solve(qd)  # the interior-point answer: its active bounds are the guess
    assert qp.guesses == [0, 0] and (qp.active[0].any() or qp.active[1].any())
    guessed = qp.solve(qd)
    assert guessed[3] == "Solved" and qp.guesses[1] == 1 and guessed[4] <= 5
    # the same optimum: the QP is flat along some directions (its answers differ by < 1 mm)
    assert _qp_cost(qd, *guessed[:3]) == pytest.approx(_qp_cost(qd, *ipm[:3]), rel=1e-8)
    assert np.max(np.abs(guessed[0] - ipm[0])) < 1e-3
    assert np.all((guessed[0] <= qd.ub + 1e-9) & (guessed[0] >= qd.lb - 1e-9))
    qp.active = (np.zeros(track.n_points, bool), np.zeros(track.n_points, bool))
    wrong = qp.solve(qd)
    assert qp.guesses[1] == 1  # rejected, solved with the inequalities
    assert np.max(np.abs(wrong[0] - ipm[0])) < 1e-6


def _qp_cost(qd, alpha, mx, my) -> float:
    """The QP's objective Σ (e + J z)² + q_α·α at z = (α, M^x, M^y)."""
    z = (alpha, np.roll(alpha, -1), mx, np.roll(mx, -1), my, np.roll(my, -1))
    return float(sum(np.sum((e + sum(jac[k] * v for k, v in zip(("a0", "a1", "x0", "x1", "y0", "y1"), z))) ** 2)
                     for jac, e in qd.blocks) + qd.q_alpha @ alpha)


@pytest.mark.parametrize("opts", [{"reuse_solver": True}, {"active_guess": True}])
def test_reuse_and_active_guess_reach_the_default_optimum_and_repeat_bit_identically(opts):
    from racebench.plugins.tracks.builtin import BuiltinTracks

    track = BuiltinTracks().load("chicane", 2.0)
    default = mc.min_curvature(track, 2.0, backend="clarabel")
    res = mc.min_curvature(track, 2.0, backend="clarabel", **opts)
    assert res.converged
    assert res.objective == pytest.approx(default.objective, rel=1e-6)
    assert np.max(np.abs(res.d_m - default.d_m)) < 0.01
    mc.min_curvature(BuiltinTracks().load("hairpin", 2.0), 2.0, backend="clarabel", **opts)  # something else in between
    again = mc.min_curvature(track, 2.0, backend="clarabel", **opts)
    with pytest.raises(InputError, match="clarabel backend"):
        mc.min_curvature(track, 2.0, **opts)  # PIQP's QPs have no solver to reuse or guess for
    assert np.array_equal(again.d_m, res.d_m) and again.objective == res.objective
