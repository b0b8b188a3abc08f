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
