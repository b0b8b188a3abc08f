"""Warm starts from a stored solution: storing, mapping onto another grid and car, IPOPT's warm start."""

from dataclasses import replace

import numpy as np
import pytest

from racebench.mintime.config import parse_options
from racebench.mintime.nlp import Transcription
from racebench.mintime.solve import solve_mintime, solver_track
from racebench.mintime.warm import (REGRID_FAR, REGRID_MU, _resample, costate_rows, mismatch, regrid_multipliers,
                                    rows_per_interval, stored_solution, warm_point, warm_start)
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from racebench.solution import StoredSolution
from racebench.vehicle import parameter_hash

STEP_M = 15.0


@pytest.fixture(scope="module")
def hairpin():
    return BuiltinTracks().load("hairpin", STEP_M)


@pytest.fixture(scope="module")
def optimum(hairpin, f1):
    """A cold solve of the builtin hairpin at 15 m and its stored solution (read back from bytes)."""
    cfg = parse_options({"step_m": str(STEP_M), "verify": "false"}, f1)
    run = solve_mintime(Raceline(hairpin, np.zeros(hairpin.n_points)), f1, cfg)
    assert run.solution.success
    stored = stored_solution(run.transcription, run.solution, parameter_hash(f1))
    return run, StoredSolution.from_bytes(stored.to_bytes(), source_key="k")


def test_warm_start_from_the_exact_optimum_converges_at_once_to_the_same_lap(hairpin, f1, optimum):
    cold, stored = optimum
    cfg = parse_options({"step_m": str(STEP_M), "verify": "false"}, f1)
    warm = solve_mintime(Raceline(hairpin, np.zeros(hairpin.n_points)), f1, cfg, guess=stored)
    assert warm.warm_started and warm.start_mu_init == 1e-9 and warm.fallback_iterations == 0
    assert warm.solution.success and warm.solution.iterations <= 10 < cold.solution.iterations
    assert warm.solution.lap_time_s == pytest.approx(cold.solution.lap_time_s, abs=1e-4)


def test_the_same_grid_and_car_map_to_the_stored_point_itself(optimum):
    cold, stored = optimum
    point = warm_point(stored, cold.transcription)
    tr = cold.transcription
    np.testing.assert_allclose(point.w, np.clip(cold.solution.w, tr.lbx, tr.ubx), rtol=1e-14, atol=0)
    np.testing.assert_allclose(point.lam_x, cold.solution.lam_x, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(point.lam_g, cold.solution.lam_g)
    assert stored.meta["vehicle_hash"] == parameter_hash(cold.transcription.vehicle)
    assert stored.meta["settings"]["path_points"] == "all" and stored.meta["intervals"] == cold.transcription.grid.n


def test_a_solution_mapped_to_a_finer_grid_and_another_car_stays_inside_the_bounds(hairpin, f1, optimum):
    _cold, stored = optimum
    # a narrower, slower car with less steering: its bounds cut into the stored optimum
    other = replace(f1, v_max_mps=70.0, steer_max_rad=0.2, optimization_width_m=4.0, drive_force_max_n=7000.0)
    fine = solver_track(hairpin, STEP_M / 2)
    tr = Transcription(fine, other, parse_options({"step_m": str(STEP_M / 2)}, other))
    point = warm_point(stored, tr)
    assert point.w.shape == (tr.n_vars,) and point.regridded
    assert np.all(point.w >= tr.lbx) and np.all(point.w <= tr.ubx)
    # the multipliers come along, of the finer NLP's sizes, with the signs its KKT conditions
    # allow (lam ≥ 0 on an upper bound only, ≤ 0 on a lower one; 0 where nothing is bounded)
    assert point.lam_x.shape == (tr.n_vars,) and point.lam_g.shape == tr.lbg.shape
    assert np.all(point.lam_x[np.isinf(tr.lbx) & np.isinf(tr.ubx)] == 0.0)
    assert np.all(point.lam_g[np.isinf(tr.lbg)] >= -1e-8) and np.all(point.lam_g[np.isinf(tr.ubg)] <= 1e-8)
    assert np.all(point.lam_x[np.isinf(tr.lbx)] >= -1e-8) and np.all(point.lam_x[np.isinf(tr.ubx)] <= 1e-8)
    off = Transcription(fine, other, parse_options({"step_m": str(STEP_M / 2), "regrid_multipliers": "false"}, other))
    assert warm_point(stored, off).lam_x is None and warm_point(stored, off).lam_g is None
    x, u, _xc = tr.unpack(point.w)
    assert x[:, 0].max() <= 70.0 + 1e-9 and np.abs(u[:, 0]).max() <= 0.2 + 1e-12
    assert np.abs(x[:, 3]).max() <= 6.0 - 2.0 + 1e-9  # half width 6 m less half the car's 4 m
    # on the finer grid the states follow the stored ones along s (the speed profile keeps its range)
    v_old = stored.arrays["w"].reshape(stored.meta["intervals"], -1)[:, 0] * stored.arrays["column_scales"][0]
    assert x[:, 0].min() == pytest.approx(v_old.min(), rel=0.05)
    # the same grid, the other car: multipliers too, of the NLP's sizes
    same = Transcription(solver_track(hairpin, STEP_M), other, parse_options({"step_m": str(STEP_M)}, other))
    point = warm_point(stored, same)
    assert point.lam_x.shape == (same.n_vars,) and point.lam_g.shape == same.lbg.shape
    assert np.all(point.w >= same.lbx) and np.all(point.w <= same.ubx)


def test_another_nlp_layout_is_refused_with_one_line(hairpin, f1, optimum):
    _cold, stored = optimum
    tr = Transcription(solver_track(hairpin, STEP_M), f1, parse_options({"step_m": str(STEP_M), "path_points": "end"}, f1))
    problem = mismatch(stored, tr)
    assert "mintime.path_points=all" in problem and "end" in problem and "\n" not in problem


def test_the_start_follows_the_points_violation():
    assert warm_start(1e-5, True, {})["mu_init"] == 1e-9
    assert warm_start(0.05, True, {})["mu_init"] == 1e-7
    assert warm_start(3.0, True, {})["warm_start_init_point"] == "yes"
    assert warm_start(50.0, True, {}) is None and warm_start(1e-5, False, {}) is None
    assert warm_start(1e-5, True, {"mu_init": 0.01})["mu_init"] == 0.01  # ipopt.* wins
    # from another grid: one barrier start up to REGRID_FAR, then the primal values only
    assert warm_start(0.9, True, {}, regridded=True)["mu_init"] == REGRID_MU == 1e-4
    assert warm_start(REGRID_FAR * 1.5, True, {}, regridded=True) is None


def test_a_coarse_solution_maps_linear_fields_exactly_onto_a_finer_grid():
    """States (at τ = 0) and controls (at τ = ½) of a coarse grid, linear between its points (a
    periodic triangle wave in s), land on a grid twice as fine exactly (coarse-to-fine and warm)."""
    n_coarse, n_fine = 32, 64

    def tri(frac):
        return 1.0 - np.abs(np.mod(frac, 1.0) * 2 - 1.0)

    k = np.arange(n_coarse)
    values = np.stack([tri(k / n_coarse) * 3, tri((k + 0.5) / n_coarse) * 2], axis=1)
    mapped = _resample(values, np.array([0.0, 0.5]), n_coarse, n_fine)
    kf = np.arange(n_fine)
    assert np.allclose(mapped[:, 0], 3 * tri(kf / n_fine), atol=1e-12)
    mid = (kf + 0.5) / n_fine
    kinks = np.array([0.0, 0.5, 1.0])  # the triangle's kinks fall between two coarse controls: not linear there
    away = np.min(np.abs(mid[:, None] - kinks[None, :]), axis=1) > 1 / n_coarse
    assert np.allclose(mapped[away, 1], 2 * tri(mid[away]), atol=1e-9)
    assert np.array_equal(_resample(values, np.array([0.0, 0.5]), n_coarse, n_coarse), values)


def _fit_and_total(mapped, own):
    """(best factor from mapped onto own, Σ own / Σ mapped)."""
    m, t = mapped.ravel(), own.ravel()
    return m @ t / (m @ m), t.sum() / m.sum()


@pytest.fixture(scope="module")
def coarse_optimum(hairpin, f1):
    """A cold solve of the hairpin at twice the step (30 m) and its stored solution."""
    cfg = parse_options({"step_m": str(2 * STEP_M), "verify": "false"}, f1)
    run = solve_mintime(Raceline(hairpin, np.zeros(hairpin.n_points)), f1, cfg)
    assert run.solution.success
    return run, stored_solution(run.transcription, run.solution, parameter_hash(f1))


def test_multipliers_mapped_from_a_coarser_grid_match_the_fine_optimums_own_kind_by_kind(optimum, coarse_optimum):
    """The known answer: the 15 m optimum's own multipliers. A 30 m optimum's, mapped: the
    costate rows as they are (fit ≈ 1), the point constraints scaled by h_new / h_old = ½, so
    each kind's total along the lap is kept (without the scaling it would be twice the fine one)."""
    fine, _stored = optimum
    tr = fine.transcription
    coarse, stored = coarse_optimum
    assert coarse.transcription.grid.h_m / tr.grid.h_m == pytest.approx(2.0, rel=0.01)
    lam_x, lam_g = regrid_multipliers(stored, tr)
    n, rows = tr.grid.n, rows_per_interval(tr)
    own, mapped = fine.solution.lam_g[:n * rows].reshape(n, rows), lam_g[:n * rows].reshape(n, rows)
    kinds = tr.row_kinds()[:rows]
    for state in (0, 4):  # the costate of v and of ξ: collocation and continuity rows
        sel = costate_rows(tr) & (np.arange(rows) % 5 == state)
        fit, _total = _fit_and_total(mapped[:, sel], own[:, sel])
        err = np.linalg.norm(mapped[:, sel] - own[:, sel]) / np.linalg.norm(own[:, sel])
        assert fit == pytest.approx(1.0, abs=0.1) and err < 0.3
    power = kinds == "power"
    assert _fit_and_total(mapped[:, power], own[:, power])[1] == pytest.approx(1.0, abs=0.05)
    friction = kinds == "friction"  # shared differently between the end and the collocation rows
    assert _fit_and_total(mapped[:, friction], own[:, friction])[1] == pytest.approx(1.0, abs=0.25)
    for col in (6, 7):  # the bounds of F_drive and F_brake (physical: λ / scale)
        m, t = (v.reshape(n, -1)[:, col] / tr.scales.u[col - 5] for v in (lam_x, fine.solution.lam_x))
        assert _fit_and_total(m, t)[1] == pytest.approx(1.0, abs=0.2)


def test_a_coarse_solution_too_far_from_the_fine_optimum_hands_on_its_primal_values_only(hairpin, f1, optimum, coarse_optimum):
    """30 m → 15 m on the hairpin: θ₀ ≈ 4.5 > REGRID_FAR. With its multipliers at μ₀ = 1e-4 IPOPT
    ended 0.34 s slower, in another local optimum (docs/seeds.md); from its primal values it
    reaches the cold lap."""
    cold, _stored = optimum
    _coarse, stored = coarse_optimum
    cfg = parse_options({"step_m": str(STEP_M), "verify": "false"}, f1)
    run = solve_mintime(Raceline(hairpin, np.zeros(hairpin.n_points)), f1, cfg, guess=stored)
    assert run.initial_violation > REGRID_FAR and not run.warm_started and run.start_mu_init == cfg.warm_mu_init
    assert run.solution.success and run.solution.lap_time_s == pytest.approx(cold.solution.lap_time_s, abs=1e-4)
