"""Statistics over result rows: mean ± std per group, paired significance tests between seeds."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

METRICS = ["iterations", "init_time_s", "solve_time_s", "total_time_s", "lap_time_s"]


def summarize(frame: pd.DataFrame, by=("solver", "vehicle", "initializer")) -> pd.DataFrame:
    """Counts by status and mean/std of each metric over the ok runs of each group."""
    by = list(by)
    counts = frame.groupby(by)["status"].value_counts().unstack(fill_value=0)
    ok = frame[frame.status == "ok"]
    cols = [m for m in METRICS if m in ok and ok[m].notna().any()]
    if ok.empty or not cols:
        return counts.reset_index()
    agg = ok.groupby(by)[cols].agg(["mean", "std"])
    agg.columns = [f"{m}_{s}" for m, s in agg.columns]
    return counts.join(agg, how="left").reset_index()


PAIR_WITHIN = ["solver", "vehicle", "step_m", "solver_options"]
"""Runs are paired only within these: the same solver and settings, car and grid, on one track."""


def paired_tests(frame: pd.DataFrame, metric: str, baseline: str = "cl") -> pd.DataFrame:
    """Each initializer against ``baseline`` on the same track, within :data:`PAIR_WITHIN`.

    Repetitions are averaged first, so each track counts once. Reports the group, the number of
    pairs, the mean difference, the relative change of the mean, and the p-values of the
    Wilcoxon signed-rank test and the paired t-test (NaN where fewer than two pairs differ).
    """
    ok = frame[(frame.status == "ok") & frame[metric].notna()] if metric in frame else frame.iloc[:0]
    if ok.empty:
        return pd.DataFrame()
    ok = ok.assign(**{c: ok[c].fillna("").astype(str) if c in ok else "" for c in PAIR_WITHIN if c != "step_m"})
    if "step_m" not in ok:
        ok = ok.assign(step_m=np.nan)
    means = ok.groupby(PAIR_WITHIN + ["track", "initializer"], dropna=False)[metric].mean().unstack("initializer")
    if baseline not in means:
        return pd.DataFrame()
    rows = []
    for group, block in means.groupby(level=PAIR_WITHIN, dropna=False):
        for init in block.columns:
            if init == baseline:
                continue
            pair = block[[baseline, init]].dropna()
            if pair.empty:
                continue
            diff = pair[init] - pair[baseline]
            n_diff = int((diff != 0).sum())
            wil = stats.wilcoxon(pair[init], pair[baseline]).pvalue if n_diff >= 2 else np.nan
            ttest = stats.ttest_rel(pair[init], pair[baseline]).pvalue if n_diff >= 2 else np.nan
            rows.append({
                **dict(zip(PAIR_WITHIN, group)), "initializer": init, "baseline": baseline, "metric": metric,
                "pairs": len(pair), "mean_baseline": pair[baseline].mean(), "mean": pair[init].mean(),
                "mean_diff": diff.mean(), "rel_change": diff.mean() / pair[baseline].mean(),
                "p_wilcoxon": wil, "p_ttest": ttest,
            })
    return pd.DataFrame(rows)
