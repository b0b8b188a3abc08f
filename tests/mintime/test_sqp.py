"""The elastic SQP with hpipm (``nlp_solver=sqp-hpipm``): stage-local slacks, convex stage
blocks, IPOPT's lap on a builtin track, and the fallback to IPOPT with its reason."""

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.mintime.config import parse_options
from racebench.mintime.nlp import Transcription
from racebench.mintime.sqp import ElasticSqp, SqpOptions
from racebench.options import resolve
from racebench.plugins.solvers.mintime import MintimeSolver
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from tests.mintime.helpers import centerline_start, circle

SOLVER = MintimeSolver()


@pytest.fixture(scope="module")
def circle_sqp(tum_racecar):
    track = circle(40.0, 5.0, 8.0)
    tr = Transcription(track, tum_racecar, parse_options({"step_m": "8", "nlp_solver": "sqp-hpipm"}, tum_racecar))
    return tr, ElasticSqp(tr.stages)


def test_every_inequality_row_has_a_slack_in_its_own_stage(circle_sqp):
    tr, sqp = circle_sqp
    st = tr.stages
    eq = st.lbg == st.ubg
    sides = (np.isfinite(st.lbg) & ~eq).sum() + (np.isfinite(st.ubg) & ~eq).sum()
    assert len(sqp.s_col) == sides and sqp.ns[-1] == 0
    starts = np.array([b[0] for b in sqp.blocks])
    stage_of_col = np.searchsorted(starts, sqp.s_col, side="right") - 1
    row_start = np.cumsum([0] + [sqp.nx[k + 1] + sqp.ng[k] for k in range(st.n)])
    stage_of_row = np.searchsorted(row_start, sqp.s_rows, side="right") - 1
    assert np.array_equal(stage_of_col, stage_of_row)
    # the NLP's variables keep their order, the slacks fill the rest of the QP's columns
    assert np.all(np.diff(sqp.new_col) > 0)
    assert sorted(np.r_[sqp.new_col, sqp.s_col]) == list(range(sqp.n_new))


def test_stage_blocks_are_mirrored_to_their_absolute_eigenvalues(circle_sqp):
    """Known answer: each block of the QP Hessian has the eigenvalues |λ| (at least the margin)
    of the same block of the NLP's Hessian."""
    tr, sqp = circle_sqp
    m = tr.stages.mapped
    rng = np.random.default_rng(3)
    w = np.clip(tr.stages.to_stages(centerline_start(tr)), tr.stages.lbx, tr.stages.ubx)
    H = m.hess_lag_full(w, [], 1.0, rng.normal(size=len(tr.stages.lbg)))[1]
    H_full = np.zeros((sqp.n_new, sqp.n_new))
    r, c = (np.asarray(a) for a in H.sparsity().get_triplet())
    H_full[sqp.new_col[r], sqp.new_col[c]] = np.asarray(H.nonzeros())
    h = sqp._convex_blocks(np.asarray(H.nonzeros()))
    sp = sqp._h_sp
    Q = np.zeros((sqp.n_new, sqp.n_new))
    Q[np.asarray(sp.get_triplet()[0]), np.asarray(sp.get_triplet()[1])] = h
    for s0, size in sqp.blocks[1:4]:
        ev_nlp = np.linalg.eigvalsh(H_full[s0:s0 + size, s0:s0 + size])
        ev_qp = np.linalg.eigvalsh(Q[s0:s0 + size, s0:s0 + size])
        tol = 1e-10 * np.abs(ev_nlp).max()  # round-off of the reassembled block
        assert ev_qp.min() >= sqp.opts.margin - tol
        assert np.allclose(np.sort(ev_qp), np.sort(np.maximum(np.abs(ev_nlp), sqp.opts.margin)), rtol=1e-8, atol=tol)


def test_sqp_from_the_centerline_reaches_ipopts_lap_on_the_circle(circle_sqp):
    tr, _sqp = circle_sqp
    w0 = centerline_start(tr)
    ref = tr.solve_ipopt(w0)
    sol = tr.solve(w0)
    assert ref.success and sol.nlp_solver == "sqp-hpipm" and not sol.fallback_reason
    assert sol.lap_time_s == pytest.approx(ref.lap_time_s, rel=1e-4)
    assert tr.violation(sol.w) < 1e-6
    last = sol.history[-1]
    assert last["inf_pr"] < 1e-6 and last["inf_du"] < 1e-5 and sol.timings_s["linear_algebra"] > 0
    assert {"qp_status", "qp_iterations", "penalty", "alpha_pr"} <= set(sol.history[0])


@pytest.fixture(scope="module")
def roboracer_runs(roboracer):
    """builtin:roboracer-l at a coarse 0.5 m step: IPOPT, sqp-hpipm, and sqp-hpipm whose every QP
    fails (hpipm.iter_max=1)."""
    track = BuiltinTracks().load("roboracer-l", 0.1)
    seed = Raceline(track, np.zeros(track.n_points))
    base = {"step_m": "0.5", "verify": "false"}
    runs = {name: SOLVER.solve(seed, roboracer, resolve(SOLVER, {**base, **extra})) for name, extra in (
        ("ipopt", {}), ("sqp", {"nlp_solver": "sqp-hpipm"}),
        ("forced", {"nlp_solver": "sqp-hpipm", "hpipm.iter_max": "1"}))}
    return runs


@pytest.mark.slow
def test_sqp_hpipm_reaches_ipopts_lap_on_a_builtin_track(roboracer_runs):
    """A whole run on builtin:roboracer-l at 0.5 m: the SQP's own answer (38 iterations when
    measured, IPOPT 111), IPOPT's lap within 0.01 %."""
    ipopt, sqp = roboracer_runs["ipopt"], roboracer_runs["sqp"]
    assert sqp.status == "ok" and sqp.solver_status == "Solve_Succeeded"
    assert sqp.metrics["nlp_solver_sqp_hpipm"] == 1.0 and sqp.metrics["nlp_fallback"] == 0.0
    assert sqp.raceline.lap_time_s == pytest.approx(ipopt.raceline.lap_time_s, rel=1e-4)
    assert sqp.timings_s["linear_algebra"] > 0 and sqp.history


@pytest.mark.slow
def test_a_failing_sqp_falls_back_to_ipopt_with_its_reason(roboracer_runs):
    ipopt, forced = roboracer_runs["ipopt"], roboracer_runs["forced"]
    assert forced.status == "ok" and forced.metrics["nlp_fallback"] == 1.0
    assert forced.metrics["nlp_solver_sqp_hpipm"] == 0.0
    assert "nlp_solver=sqp-hpipm fell back to IPOPT" in forced.message and "hpipm status" in forced.message
    assert forced.raceline.lap_time_s == ipopt.raceline.lap_time_s
    assert forced.timings_s["sqp_hpipm_attempt_solve"] > 0


def test_an_unknown_hpipm_option_is_one_clear_error(roboracer):
    with pytest.raises(InputError, match="mintime.hpipm.nosuch.*hpipm has no option 'nosuch'"):
        resolve(SOLVER, {"nlp_solver": "sqp-hpipm", "hpipm.nosuch": "1"})
    assert resolve(SOLVER, {"hpipm.iter_max": "50"})["hpipm"] == {"iter_max": 50}
    assert SqpOptions().hpipm == {}

