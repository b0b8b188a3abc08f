"""The stage-ordered NLP for fatrop: same variables, same derivatives, same optimum as IPOPT's,
and a failing fatrop solve falls back to IPOPT with its reason in the result."""

import casadi as ca
import numpy as np
import pytest

from racebench.errors import InputError
from racebench.mintime.config import FATROP_LU_FACT_TOL, parse_options
from racebench.mintime.nlp import Transcription
from racebench.options import resolve
from racebench.plugins.solvers.mintime import MintimeSolver
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from tests.mintime.helpers import centerline_start, circle

SOLVER = MintimeSolver()


@pytest.fixture(scope="module")
def circle_fatrop(tum_racecar):
    track = circle(40.0, 5.0, 8.0)
    return Transcription(track, tum_racecar, parse_options({"step_m": "8", "nlp_solver": "fatrop"}, tum_racecar))


def test_stage_order_round_trip_fills_the_carried_constants(circle_fatrop):
    tr, st = circle_fatrop, circle_fatrop.stages
    w = np.random.default_rng(0).normal(size=tr.n_vars)
    ws = st.to_stages(w)
    assert np.array_equal(st.from_stages(ws), w)
    # + P_0, then P, X0, P0 at stages 1..N−1, then stage N's 18 states
    assert st.n_vars == tr.n_vars + 4 + 13 * (tr.grid.n - 1) + 18
    # a periodic point satisfies the gap-closing and periodic rows exactly where they are linear:
    g = np.asarray(ca.Function("g", [st.mapped.w], [st.mapped.f_and_g[1]])(ws)).ravel()
    assert np.allclose(g[-9:], 0.0)  # X_N = X0_N, P_N = P0_N
    assert st._opts["nx"][0] == 9 and set(st._opts["nx"][1:]) == {18} and st._opts["nu"][-1] == 0


def test_fatrop_from_the_centerline_reaches_ipopts_lap(circle_fatrop):
    """The known answer is IPOPT's optimum of the same transcription: fatrop, started from the
    centerline seed on the 8 m circle, converges by its own tolerance (no fallback) to the same
    lap within 0.01 %. At fatrop's default LU pivot tolerance it never finished its first
    iteration here (the stall guard stopped it)."""
    tr = circle_fatrop
    w0 = centerline_start(tr)
    ref = tr.solve_ipopt(w0)
    sol = tr.solve(w0)
    assert ref.success and sol.nlp_solver == "fatrop" and not sol.fallback_reason
    assert sol.return_status == "Solve_Succeeded" and sol.iterations < 60
    assert sol.lap_time_s == pytest.approx(ref.lap_time_s, rel=1e-4)
    assert tr.violation(sol.w) < 1e-6


def test_fatrop_derivatives_equal_casadis_own(circle_fatrop):
    st = circle_fatrop.stages
    m = st.mapped
    w, (f, g) = m.w, m.f_and_g
    lf, lg = ca.MX.sym("lf"), ca.MX.sym("lg", g.size1())
    lag = lf * f + ca.dot(lg, g)
    ref = ca.Function("ref", [w, lf, lg], [ca.gradient(f, w), ca.gradient(lag, w), ca.hessian(lag, w)[0]])
    rng = np.random.default_rng(1)
    w0 = np.clip(0.3 * rng.normal(size=st.n_vars), -2, 2)
    w0[st._tr_columns()[:, 0]] = 0.6  # positive speeds
    l0 = rng.normal(size=len(st.lbg))
    grad, grad_l, hess = ref(w0, 0.7, l0)
    gl, hf = m.hess_lag_full(w0, [], 0.7, l0)
    assert np.allclose(np.asarray(m.grad_f_only(w0, [])).ravel(), np.asarray(grad).ravel(), atol=1e-12)
    assert np.allclose(np.asarray(gl).ravel(), np.asarray(grad_l).ravel(), rtol=1e-10, atol=1e-10)
    assert np.allclose(ca.DM(hf).full(), hess.full(), rtol=1e-9, atol=1e-8)


@pytest.fixture(scope="module")
def hairpin_runs(f1):
    """builtin:hairpin at a coarse 40 m step with IPOPT, and fatrop forced to fail (1 iteration)."""
    track = BuiltinTracks().load("hairpin", 40.0)
    seed = Raceline(track, np.zeros(track.n_points))
    base = {"step_m": "40", "verify": "false"}
    ipopt = SOLVER.solve(seed, f1, resolve(SOLVER, base))
    forced = SOLVER.solve(seed, f1, resolve(SOLVER, {**base, "nlp_solver": "fatrop", "fatrop.max_iter": "1"}))
    return track, ipopt, forced


@pytest.mark.slow
def test_fatrop_from_ipopts_optimum_stays_at_its_lap(hairpin_runs, f1):
    """The stage-ordered NLP has IPOPT's optimum: fatrop started there converges to the same lap
    (within 0.01 %); the iteration count is not asserted."""
    track, ipopt, _forced = hairpin_runs
    cfg = parse_options({"step_m": "40", "nlp_solver": "fatrop"}, f1)
    tr = Transcription(track, f1, cfg)
    ref = tr.solve_ipopt(centerline_start(tr))
    assert ref.success and ref.lap_time_s == pytest.approx(ipopt.raceline.lap_time_s, rel=1e-9)
    sol = tr.solve(ref.w, ipopt={"mu_init": 1e-6, "bound_push": 1e-6, "bound_frac": 1e-6})
    assert sol.nlp_solver == "fatrop" and not sol.fallback_reason
    assert sol.lap_time_s == pytest.approx(ref.lap_time_s, rel=1e-4)
    assert sol.iterations > 0 and sol.history and {"objective", "inf_pr", "inf_du"} <= set(sol.history[-1])
    assert sol.history[-1]["inf_pr"] < 1e-6 and sol.timings_s["linear_algebra"] > 0


@pytest.mark.slow
def test_fatrop_from_the_centerline_reaches_ipopts_lap_on_a_builtin_track(hairpin_runs, f1):
    """A whole run with nlp_solver=fatrop on builtin:hairpin at 40 m: fatrop's own answer (no
    fallback), IPOPT's lap within 0.01 % (89 iterations against IPOPT's 73 when measured)."""
    track, ipopt, _forced = hairpin_runs
    seed = Raceline(track, np.zeros(track.n_points))
    run = SOLVER.solve(seed, f1, resolve(SOLVER, {"step_m": "40", "verify": "false", "nlp_solver": "fatrop"}))
    assert run.status == "ok" and run.solver_status == "Solve_Succeeded"
    assert run.metrics["nlp_solver_fatrop"] == 1.0 and run.metrics.get("nlp_fallback", 0.0) == 0.0
    assert run.raceline.lap_time_s == pytest.approx(ipopt.raceline.lap_time_s, rel=1e-4)


@pytest.mark.slow
def test_a_failing_fatrop_falls_back_to_ipopt_with_its_reason(hairpin_runs):
    _track, ipopt, forced = hairpin_runs
    assert ipopt.status == forced.status == "ok"
    assert forced.raceline.lap_time_s == ipopt.raceline.lap_time_s  # IPOPT's answer, not fatrop's
    assert forced.metrics["nlp_fallback"] == 1.0 and forced.metrics["nlp_solver_fatrop"] == 0.0
    assert "fell back to IPOPT" in forced.message and "fatrop stopped without converging" in forced.message
    assert forced.timings_s["fatrop_attempt_solve"] > 0
    assert ipopt.metrics["nlp_solver_fatrop"] == 0.0 and "nlp_fallback" not in ipopt.metrics


def test_fatrop_options_are_checked_up_front(tum_racecar):
    assert parse_options({"fatrop.mu_init": "0.01"}, tum_racecar).fatrop == {"mu_init": 0.01}
    assert parse_options({}, tum_racecar).fatrop_options()["linsol_lu_fact_tol"] == FATROP_LU_FACT_TOL
    assert parse_options({"fatrop.linsol_lu_fact_tol": "1e-5"}, tum_racecar).fatrop_options()["linsol_lu_fact_tol"] == 1e-5
    with pytest.raises(InputError, match=r"mintime.fatrop.mu_inti: fatrop has no option 'mu_inti'"):
        parse_options({"fatrop.mu_inti": "0.01"}, tum_racecar)
    with pytest.raises(InputError, match="nlp_solver"):
        parse_options({"nlp_solver": "snopt"}, tum_racecar)
