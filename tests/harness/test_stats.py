"""Summary statistics and paired tests on a hand-made table with known answers."""

import numpy as np
import pandas as pd
import pytest

from racebench.harness.stats import paired_tests, summarize


def table():
    rows = []
    for k, track in enumerate(["a", "b", "c", "d", "e", "f"]):
        for rep in range(2):
            rows.append(dict(solver="s", vehicle="v", track=track, initializer="cl", status="ok",
                             iterations=100 + 10 * k + rep, lap_time_s=90.0 + k, solve_time_s=1.0))
            rows.append(dict(solver="s", vehicle="v", track=track, initializer="mc", status="ok",
                             iterations=60 + 10 * k + rep + (k % 2), lap_time_s=90.0 + k, solve_time_s=0.5))
    rows.append(dict(solver="s", vehicle="v", track="g", initializer="gt", status="skipped"))
    return pd.DataFrame(rows)


def test_summary_means_and_counts():
    s = summarize(table()).set_index("initializer")
    assert s.loc["cl", "ok"] == 12 and s.loc["gt", "skipped"] == 1
    assert s.loc["cl", "iterations_mean"] == pytest.approx(np.mean([100 + 10 * k + r for k in range(6) for r in (0, 1)]))
    assert s.loc["mc", "solve_time_s_std"] == 0.0


def test_paired_test_finds_a_consistent_improvement():
    res = paired_tests(table(), "iterations", baseline="cl").set_index("initializer")
    assert res.loc["mc", "pairs"] == 6
    assert res.loc["mc", "mean_diff"] == pytest.approx(-40 + 0.5)
    assert res.loc["mc", "p_wilcoxon"] < 0.05 and res.loc["mc", "p_ttest"] < 1e-6


def test_identical_metric_gives_no_p_value():
    res = paired_tests(table(), "lap_time_s").set_index("initializer")
    assert res.loc["mc", "mean_diff"] == 0 and np.isnan(res.loc["mc", "p_wilcoxon"])


def test_pairs_stay_within_vehicle_and_solver_settings():
    big, small = table(), table().assign(vehicle="robo", iterations=lambda f: f.iterations / 10)
    full = table().assign(solver_options='{"mintime.seed": "full"}', iterations=lambda f: f.iterations * 2)
    res = paired_tests(pd.concat([big, small, full]), "iterations")
    assert len(res) == 3 and (res.pairs == 6).all()
    by = res.set_index(["vehicle", "solver_options"])
    assert by.loc[("v", ""), "mean_baseline"] == pytest.approx(125.5)
    assert by.loc[("robo", ""), "mean_baseline"] == pytest.approx(12.55)
    assert by.loc[("v", '{"mintime.seed": "full"}'), "mean_baseline"] == pytest.approx(251.0)


def test_summary_of_a_table_without_ok_rows():
    frame = pd.DataFrame([dict(solver="s", vehicle="v", track="a", initializer="cl", status="failed"),
                          dict(solver="s", vehicle="v", track="b", initializer="cl", status="skipped")])
    s = summarize(frame)
    assert s.loc[0, "failed"] == 1 and s.loc[0, "skipped"] == 1
    assert paired_tests(frame, "iterations").empty


# ---------------------------------------------------------------------------- Table II and Table I
from racebench.harness.stats import (  # noqa: E402
    line_error, pair_test, significant, table_i, table_ii, with_seed_mode)


def t4_cdf(t):
    """Student's t CDF with 4 degrees of freedom, in closed form."""
    u = t * t / 4
    return 0.5 + 0.375 * t / np.sqrt(1 + u) * (1 - u / (3 * (1 + u)))


def test_paired_t_test_on_five_pairs_matches_the_closed_form():
    ref = pd.Series([10.0, 20.0, 30.0, 40.0, 50.0], index=list("abcde"))
    values = ref + [1.0, 2.0, 3.0, 4.0, 5.0]  # differences 1..5: mean 3, sd sqrt(2.5), t = 3 / (sd / sqrt(5))
    t = 3.0 / (np.sqrt(2.5) / np.sqrt(5))
    res = pair_test(values, ref)
    assert res["pairs"] == 5 and res["mean_diff"] == pytest.approx(3.0)
    assert res["rel_change"] == pytest.approx(3.0 / 30.0)
    assert res["p_ttest"] == pytest.approx(2 * (1 - t4_cdf(t)), rel=1e-9)
    assert res["p_ttest"] == pytest.approx(0.013236, abs=1e-6)
    # Wilcoxon exact, n = 5, all differences positive: 2 / 2^5
    assert res["p_wilcoxon"] == pytest.approx(2 / 32)
    assert not significant(res)  # the marker needs both tests below 0.05


def test_wilcoxon_exact_p_for_six_positive_differences():
    ref = pd.Series(np.arange(6, dtype=float) * 10, index=list("abcdef"))
    res = pair_test(ref + [0.5, 1.0, 1.5, 2.0, 2.5, 3.5], ref)
    assert res["p_wilcoxon"] == pytest.approx(2 / 64) == 0.03125
    assert res["p_ttest"] < 0.05 and significant(res)


def test_pair_test_pairs_only_common_tracks_and_needs_two_differences():
    a = pd.Series([1.0, 2.0, 3.0], index=["x", "y", "z"])
    b = pd.Series([1.0, 2.0, 9.0, 4.0], index=["x", "y", "w", "q"])
    res = pair_test(a, b)
    assert res["pairs"] == 2 and np.isnan(res["p_wilcoxon"]) and np.isnan(res["p_ttest"])
    assert pair_test(a, pd.Series(dtype=float))["pairs"] == 0


def study_table():
    """6 tracks; mc saves 20-25 iterations on every track, f1nn 40-46; f1nn fails on one track and
    stops at the iteration cap on another (ok row, non-optimal status); one full-seed block."""
    rows = []
    for k, track in enumerate("abcdef"):
        base = 100.0 + 20 * k
        for init, it, init_s in (("cl", base, 0.0), ("mc", base - 20 - k, 2.0), ("f1nn", base - 40 - 1.2 * k, 0.5)):
            for mode, factor in (("geometry", 1.0), ("full", 0.5)):
                row = dict(track=track, vehicle="f1", solver="mintime", initializer=init, status="ok",
                           solver_status="Solve_Succeeded", iterations=it * factor, init_time_s=init_s,
                           solve_time_s=it * factor / 10, lap_time_s=90.0 + k, step_m=2.0 + 0.001 * k,
                           step_requested_m=2.0, solver_options=f'{{"seed": "{mode}", "step_m": 15.0}}',
                           run_key=f"{track}-{init}-{mode}")
                rows.append(row)
    frame = pd.DataFrame(rows)
    failed = (frame.track == "a") & (frame.initializer == "f1nn") & (frame.solver_options.str.contains("geometry"))
    frame.loc[failed, ["status", "iterations", "solver_status"]] = ["failed", np.nan, "Infeasible_Problem_Detected"]
    capped = (frame.track == "b") & (frame.initializer == "f1nn") & (frame.solver_options.str.contains("geometry"))
    frame.loc[capped, ["solver_status", "iterations"]] = ["Maximum_Iterations_Exceeded", 3000]
    qss = dict(track="a", vehicle="f1", solver="qss", initializer="cl", status="ok", solver_status="converged",
               iterations=np.nan,
               init_time_s=0.0, solve_time_s=0.01, lap_time_s=95.0, step_m=2.0, solver_options="{}", run_key="q")
    skipped = dict(track="g", vehicle="f1", solver="mintime", initializer="gt", status="skipped",
                   solver_options='{"seed": "geometry", "step_m": 15.0}', step_m=2.0, run_key="s")
    return pd.concat([frame, pd.DataFrame([qss, skipped])], ignore_index=True)


def test_seed_mode_and_setting_come_from_the_solver_options():
    f = with_seed_mode(study_table())
    assert set(f[f.solver == "mintime"].seed_mode) == {"geometry", "full"}
    assert (f[f.solver == "qss"].seed_mode == "").all()
    assert set(f[f.solver == "mintime"].setting) == {'{"step_m": 15.0}'}
    assert (f.grid_m == 2.0).all()  # the requested grid: per-track refinements still pair
    default = with_seed_mode(pd.DataFrame([dict(solver="mintime", status="ok", solver_options="{}")]))
    assert default.seed_mode[0] == "geometry"


def test_table_ii_means_success_worst_case_and_markers():
    t = table_ii(study_table()).set_index(["solver", "seed_mode", "initializer"])
    cl, mc, nn = (t.loc[("mintime", "geometry", i)] for i in ("cl", "mc", "f1nn"))
    assert cl.iterations_mean == pytest.approx(np.mean([100 + 20 * k for k in range(6)]))
    assert cl.iterations_std == pytest.approx(np.std([100 + 20 * k for k in range(6)], ddof=1))
    assert cl.success_rate == 1.0 and cl.planned == 6
    # f1nn: one failed, one non-optimal: both count against it; its stats are over the 4 optimal solves
    assert (nn.planned, nn.ok, nn.failed) == (6, 4, 2) and nn.success_rate == pytest.approx(4 / 6)
    assert nn.iterations_n == 4
    assert nn.iterations_mean == pytest.approx(np.mean([100 + 20 * k - 40 - 1.2 * k for k in (2, 3, 4, 5)]))
    assert nn.iterations_max == pytest.approx(100 + 100 - 40 - 6.0)  # the worst case, never the cap's 3000
    assert nn.total_time_s_max == pytest.approx((200 - 46) / 10 + 0.5)
    # markers: mc and f1nn below cl on every track (6 and 4 pairs), f1nn below mc on 4 pairs
    assert mc.sig_iterations_vs_cl and mc.p_wilcoxon_iterations_vs_cl == pytest.approx(2 / 64)
    assert not mc.sig_iterations_vs_mc and not cl.sig_iterations_vs_cl
    assert nn.p_wilcoxon_iterations_vs_cl == pytest.approx(2 / 16) and not nn.sig_iterations_vs_cl
    assert not mc.sig_lap_time_s_vs_cl and np.isnan(mc.p_ttest_lap_time_s_vs_cl)
    assert mc.rel_iterations_vs_cl == pytest.approx(np.mean([-20 - k for k in range(6)]) / 150)


def test_table_ii_compares_full_seed_rows_with_cl_geometry():
    t = table_ii(study_table()).set_index(["solver", "seed_mode", "initializer"])
    full_cl, full_mc, geo_cl = (t.loc[("mintime", m, i)] for m, i in (("full", "cl"), ("full", "mc"), ("geometry", "cl")))
    assert full_cl.rel_iterations_vs_cl_geometry == pytest.approx(-0.5)
    assert full_cl.rel_iterations_vs_cl == 0.0 and geo_cl.rel_iterations_vs_cl_geometry == 0.0
    assert full_mc.rel_iterations_vs_cl == pytest.approx(np.mean([-20 - k for k in range(6)]) / 150)
    assert full_cl.p_wilcoxon_iterations_vs_cl_geometry == pytest.approx(2 / 64)
    assert full_mc.sig_iterations_vs_cl  # within the full seed mode
    qss = t.loc[("qss", "", "cl")]
    assert qss.planned == 1 and qss.ok == 1 and np.isnan(qss.iterations_mean) and qss.lap_time_s_mean == 95.0
    assert ("mintime", "geometry", "gt") in t.index and t.loc[("mintime", "geometry", "gt")].planned == 0


def test_line_errors_of_known_offsets():
    assert line_error([2.0, 2.0, 2.0], [0.0, 0.0, 0.0]) == pytest.approx((2.0, 2.0))
    assert line_error([1.0, -1.0, 3.0, -3.0], np.zeros(4)) == pytest.approx((np.sqrt(5.0), 2.0))
    s = np.arange(0.0, 10.0, 1.0)
    fine = np.arange(0.0, 10.0, 0.5)
    rmse, mae = line_error(np.full(fine.size, 1.0), np.zeros(s.size), fine, s)
    assert rmse == pytest.approx(1.0) and mae == pytest.approx(1.0)


def test_table_i_means_over_tracks():
    errors = pd.DataFrame([dict(track=t, initializer=i, rmse_m=r, mae_m=r / 2)
                           for t, i, r in [("a", "cl", 3.0), ("b", "cl", 4.0), ("a", "mc", 2.0), ("b", "mc", 2.0)]])
    t1 = table_i(errors).set_index("initializer")
    assert t1.loc["cl", "rmse_m_mean"] == 3.5 and t1.loc["cl", "rmse_m_std"] == pytest.approx(np.sqrt(0.5))
    assert t1.loc["mc", "mae_m_mean"] == 1.0 and t1.loc["mc", "tracks"] == 2
    assert table_i(errors.iloc[:0]).empty


def test_paired_tests_pair_tracks_whose_grid_was_refined_differently():
    f = table().assign(step_requested_m=2.0, step_m=lambda x: 2.0 + x.track.map(dict(zip("abcdef", range(6)))) * 1e-4)
    res = paired_tests(f, "iterations")
    assert len(res) == 1 and res.pairs.iloc[0] == 6
