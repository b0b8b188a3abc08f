"""Statistics over result rows: mean ± std per group, paired significance tests between seeds."""

from __future__ import annotations

import warnings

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
    if "step_requested_m" in ok:  # a provider refines the step per track: pair on the grid asked for
        ok = ok.assign(step_m=ok.step_requested_m.astype(float).fillna(ok.step_m.astype(float)))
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
                "mean_diff": diff.mean(),
                "rel_change": relative_change(diff.mean(), pair[baseline].mean(), min_base(metric)),
                "p_wilcoxon": wil, "p_ttest": ttest,
            })
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- the study's Table II
SEED_OPTION = "seed"
"""The mintime option that says how the seed line enters IPOPT (``geometry`` | ``full``)."""
SEED_MODE_DEFAULT = {"mintime": "geometry"}
"""The seed mode of a solver's rows that do not name one (the option's default)."""
NON_OPTIMAL_STATUSES = {
    "Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded",
    "Infeasible_Problem_Detected", "Restoration_Failed", "Error_In_Step_Computation", "Not_Enough_Degrees_Of_Freedom",
    "Search_Direction_Becomes_Too_Small", "Diverging_Iterates", "Invalid_Number_Detected", "User_Requested_Stop",
    "Feasible_Point_Found", "Internal_Error", "Invalid_Option", "Insufficient_Memory", "Unrecoverable_Exception",
    "NonIpopt_Exception_Thrown", "Invalid_Problem_Definition",
}
"""IPOPT statuses that are no optimal solve: an ok row with one of them counts as failed (solvers'
own statuses, such as qss's ``converged``, are optimal when the row is ok)."""
TABLE_II_METRICS = ["iterations", "solve_time_s", "init_time_s", "total_time_s", "lap_time_s"]
"""Table II's columns: IPOPT iterations, optimization, generation and total runtime, lap time."""
GROUP = ["solver", "vehicle", "grid_m", "setting", "seed_mode"]
"""A Table II row is one initializer within one of these (``setting``: solver options less the seed mode;
``grid_m``: the requested grid step, since a track provider refines the step per track)."""
MARKERS = {"cl": "†", "mc": "‡"}
"""Significance markers of Table II: against CL and against MC (same solver setting and seed mode)."""
ALPHA = 0.05


def _options(text) -> dict:
    import json

    if isinstance(text, dict):
        return text
    try:
        value = json.loads(text) if isinstance(text, str) and text else {}
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def with_seed_mode(frame: pd.DataFrame) -> pd.DataFrame:
    """Adds ``seed_mode`` (geometry|full for mintime, '' for solvers without one), ``setting`` (the
    solver options without the seed mode, as sorted JSON), ``grid_m`` (the requested grid step),
    ``success`` (ok and an optimal solver status) and ``total_time_s`` (init + solve)."""
    import json

    frame = frame.copy()
    for col in ("solver_options", "solver_status", "message"):
        if col not in frame:
            frame[col] = ""
    if "step_m" not in frame:
        frame["step_m"] = np.nan
    requested = frame["step_requested_m"] if "step_requested_m" in frame else pd.Series(np.nan, index=frame.index)
    frame["grid_m"] = requested.astype(float).fillna(frame.step_m.astype(float))
    opts = [_options(t) for t in frame.solver_options]
    frame["seed_mode"] = [str(o.get(SEED_OPTION, SEED_MODE_DEFAULT.get(s, ""))) for o, s in zip(opts, frame.solver)]
    frame["setting"] = [json.dumps({k: v for k, v in o.items() if k != SEED_OPTION}, sort_keys=True) for o in opts]
    status = frame.solver_status.fillna("").astype(str)
    frame["success"] = (frame.status == "ok") & ~status.isin(NON_OPTIMAL_STATUSES)
    for col in ("iterations", "init_time_s", "solve_time_s", "lap_time_s"):
        frame[col] = pd.to_numeric(frame[col], errors="coerce") if col in frame else np.nan
    frame["total_time_s"] = frame.init_time_s + frame.solve_time_s
    return frame


MIN_BASE_TIME_S = 0.1
"""The smallest reference time [s] a relative change of a time is given against. One call under
0.1 s (a qss solve, the centre line's generation of ~0 s) is mostly Python overhead and timer
jitter, so "+2800 %" against it says nothing about a seed: the change is NaN (shown as "–") and
the seconds themselves are the comparison."""


def min_base(metric: str) -> float:
    """The smallest meaningful reference mean of ``metric`` for a relative change (0: any non-zero)."""
    return MIN_BASE_TIME_S if metric.endswith("_time_s") else 0.0


def relative_change(diff_mean: float, ref_mean: float, min_ref: float = 0.0) -> float:
    """diff / ref, or NaN where the reference is zero, missing or below ``min_ref`` in size."""
    if pd.isna(ref_mean) or not ref_mean or abs(ref_mean) < min_ref:
        return np.nan
    return diff_mean / ref_mean


def pair_test(values: pd.Series, reference: pd.Series, min_ref: float = 0.0) -> dict:
    """Paired comparison of two per-track Series (index: track): pairs, means, mean difference,
    relative change of the mean (NaN where the reference mean is below ``min_ref``, see
    :data:`MIN_BASE_TIME_S`), and the p-values of the Wilcoxon signed-rank test (exact for small
    samples without ties) and of the paired t-test (NaN where fewer than two pairs differ)."""
    pair = pd.concat({"a": values, "b": reference}, axis=1).dropna()
    out = {"pairs": len(pair), "mean": np.nan, "mean_ref": np.nan, "mean_diff": np.nan, "rel_change": np.nan,
           "p_wilcoxon": np.nan, "p_ttest": np.nan}
    if pair.empty:
        return out
    a, b = pair.a.astype(float), pair.b.astype(float)
    diff = a - b
    out.update(mean=a.mean(), mean_ref=b.mean(), mean_diff=diff.mean(),
               rel_change=relative_change(diff.mean(), b.mean(), min_ref))
    if int((diff != 0).sum()) >= 2:
        with warnings.catch_warnings():  # equal differences on every track: scipy warns, the answer stands
            warnings.simplefilter("ignore", RuntimeWarning)
            out["p_wilcoxon"] = float(stats.wilcoxon(a, b).pvalue)
            out["p_ttest"] = float(stats.ttest_rel(a, b).pvalue)
    return out


def significant(test: dict, alpha: float = ALPHA) -> bool:
    """The marker rule: both the Wilcoxon signed-rank test and the paired t-test give p < alpha."""
    return bool(test["p_wilcoxon"] < alpha and test["p_ttest"] < alpha)


def per_track(frame: pd.DataFrame, metric: str) -> pd.DataFrame:
    """The metric of the successful runs, averaged over repetitions: index GROUP + track, one column per
    initializer (so each track counts once)."""
    ok = frame[frame.success & frame[metric].notna()] if metric in frame else frame.iloc[:0]
    return ok.groupby(GROUP + ["track", "initializer"], dropna=False)[metric].mean().unstack("initializer")


def table_ii(frame: pd.DataFrame, references=("cl", "mc"), baseline: str = "cl",
             baseline_mode: str = "geometry", alpha: float = ALPHA) -> pd.DataFrame:
    """One row per solver setting, seed mode and initializer (the study's Table II).

    Columns: ``planned`` (rows that were not skipped), ``ok`` (successful solves), ``failed`` (failed or
    non-optimal: counted against the initializer), ``skipped``, ``success_rate`` = ok / planned;
    ``<metric>_mean``/``_std``/``_n`` across tracks over the successful runs (repetitions averaged per
    track first); ``iterations_max``, ``total_time_s_max`` (the worst case);
    ``p_wilcoxon_<metric>_vs_<ref>``, ``p_ttest_<metric>_vs_<ref>`` and ``sig_<metric>_vs_<ref>``
    (paired over tracks against each of ``references`` in the same setting and seed mode);
    ``rel_<metric>_vs_<baseline>`` (same seed mode) and ``rel_<metric>_vs_<baseline>_<baseline_mode>``
    (the reference row the study compares with) with its p-values; a relative change of a time is NaN
    where the reference's mean is below :data:`MIN_BASE_TIME_S`. Rows are sorted.
    """
    frame = with_seed_mode(frame) if "seed_mode" not in frame else frame
    frame = frame.assign(setting=frame.setting.fillna("{}"), grid_m=frame.grid_m.astype(float))
    metrics = [m for m in TABLE_II_METRICS if m in frame]
    tracks = {m: per_track(frame, m) for m in metrics}
    rows = []
    for key, block in frame.groupby(GROUP + ["initializer"], dropna=False, sort=True):
        group, init = key[:-1], key[-1]
        planned = int((block.status != "skipped").sum())
        ok = int(block.success.sum())
        row = dict(zip(GROUP, group), initializer=init, planned=planned, ok=ok, failed=planned - ok,
                   skipped=int((block.status == "skipped").sum()),
                   success_rate=ok / planned if planned else np.nan,
                   tracks=int(block.loc[block.success, "track"].nunique()))
        ref_group = (*group[:-1], baseline_mode)
        for m in metrics:
            means = tracks[m]
            col = _column(means, group, init)
            row[f"{m}_mean"], row[f"{m}_std"], row[f"{m}_n"] = col.mean(), col.std(ddof=1), int(col.count())
            row[f"{m}_max"] = col.max()
            for ref in references:
                test = pair_test(col, _column(means, group, ref)) if ref != init else None
                row[f"p_wilcoxon_{m}_vs_{ref}"] = test["p_wilcoxon"] if test else np.nan
                row[f"p_ttest_{m}_vs_{ref}"] = test["p_ttest"] if test else np.nan
                row[f"sig_{m}_vs_{ref}"] = significant(test, alpha) if test else False
            same = pair_test(col, _column(means, group, baseline), min_base(m))
            row[f"rel_{m}_vs_{baseline}"] = same["rel_change"] if init != baseline else _zero(col, min_base(m))
            geo = pair_test(col, _column(means, ref_group, baseline), min_base(m))
            is_ref = init == baseline and group[-1] == baseline_mode
            row[f"rel_{m}_vs_{baseline}_{baseline_mode}"] = _zero(col, min_base(m)) if is_ref else geo["rel_change"]
            row[f"p_wilcoxon_{m}_vs_{baseline}_{baseline_mode}"] = np.nan if is_ref else geo["p_wilcoxon"]
            row[f"p_ttest_{m}_vs_{baseline}_{baseline_mode}"] = np.nan if is_ref else geo["p_ttest"]
        rows.append(row)
    return pd.DataFrame(rows)


def _zero(col: pd.Series, min_ref: float) -> float:
    """The reference row's change against itself: 0, or NaN where its mean is no meaningful base."""
    return relative_change(0.0, col.mean() if len(col) else np.nan, min_ref)


def _column(means: pd.DataFrame, group: tuple, init: str) -> pd.Series:
    """One initializer's per-track values within one group (empty where there are none)."""
    if init not in means:
        return pd.Series(dtype=float)
    try:
        block = means.xs(tuple(group), level=GROUP, drop_level=True)
    except KeyError:
        return pd.Series(dtype=float)
    return block[init].dropna()


# ---------------------------------------------------------------------------- the study's Table I
def line_error(d_m, ref_d_m, s_m=None, ref_s_m=None) -> tuple[float, float]:
    """(RMSE, MAE) [m] of a line's lateral offset d(s) against a reference line's.

    Lines on the same grid are compared point by point; otherwise the reference is interpolated
    (periodically) at the line's s."""
    d, ref = np.asarray(d_m, float), np.asarray(ref_d_m, float)
    if d.shape != ref.shape or (s_m is not None and ref_s_m is not None
                                and not np.allclose(np.asarray(s_m), np.asarray(ref_s_m))):
        s, rs = np.asarray(s_m, float), np.asarray(ref_s_m, float)
        period = rs[-1] + (rs[-1] - rs[-2])
        ref = np.interp(s, rs, ref, period=period)
    err = d - ref
    return float(np.sqrt(np.mean(err ** 2))), float(np.mean(np.abs(err)))


def table_i(errors: pd.DataFrame) -> pd.DataFrame:
    """Mean ± std over tracks of each initializer's seed-line RMSE and MAE (``errors``: one row per
    track and initializer with ``rmse_m``, ``mae_m``)."""
    if errors.empty:
        return pd.DataFrame(columns=["initializer", "tracks", "rmse_m_mean", "rmse_m_std", "mae_m_mean", "mae_m_std"])
    agg = errors.groupby("initializer", sort=True).agg(
        tracks=("track", "nunique"), rmse_m_mean=("rmse_m", "mean"), rmse_m_std=("rmse_m", "std"),
        mae_m_mean=("mae_m", "mean"), mae_m_std=("mae_m", "std"))
    return agg.reset_index()
