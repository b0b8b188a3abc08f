"""Lap selection: which laps of which driver and stint make the expert line, and why not the others.

Rules (each rejected lap gets every reason that applies): lap 1, pit in/out laps (inferred from
stint changes where the data has no pit flags), any track status but green, wet compounds or
rain, inaccurate or deleted laps, no lap time, a car within ``min_gap_s`` ahead or behind at
the line, and a lap time more than ``pace_tolerance`` off the stint's pace, where the pace is a
robust (Theil–Sen) linear trend of lap time over the stint, so fuel burn and a drying track are
not mistaken for traffic. Among driver/stint groups with at least ``count_share`` of the largest
usable lap count, the one with the fastest median lap is chosen; from it the ``max_laps`` laps
closest to the pace are used.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import theilslopes

from racebench.errors import InputError

STATUS_NAMES = {"1": "green", "2": "yellow flag", "3": "status 3", "4": "safety car", "5": "red flag",
                "6": "virtual safety car", "7": "VSC ending"}
WET_COMPOUNDS = {"INTERMEDIATE", "WET"}


@dataclass(frozen=True)
class SelectionRules:
    """Thresholds of the lap selection."""

    pace_tolerance: float = 0.01
    """Largest relative deviation of a lap time from the stint's pace trend (0.01 = 1 %)."""
    min_gap_s: float = 1.0
    """A car closer than this ahead or behind at the line disqualifies the lap (dirty air, DRS)."""
    max_laps: int = 15
    min_laps: int = 3
    count_share: float = 0.8
    """Stints with at least this share of the best usable lap count compete on pace."""


@dataclass
class Selection:
    """The chosen laps and a reason for every lap of the chosen driver that is not used."""

    driver: str
    stint: float | None
    laps: list[int]
    rejected: dict[int, str]
    candidates: list[dict] = field(default_factory=list)
    """Every driver/stint group: driver, stint, valid laps, median lap time."""
    checks: list[str] = field(default_factory=list)
    """Which rules could not be applied, or were applied to inferred data."""
    pace_s: dict[int, float] = field(default_factory=dict)
    """Pace trend (s) at each chosen lap."""

    def reject(self, lap: int, reason: str) -> None:
        """Drop a chosen lap later in the pipeline (unreadable file, registration outlier)."""
        if lap in self.laps:
            self.laps.remove(lap)
        self.rejected[lap] = reason


def select_laps(timing: pd.DataFrame, rules: SelectionRules = SelectionRules(),
                driver: str | None = None) -> Selection:
    """Apply the rules to a timing table (see :data:`racebench.dataset.model.TIMING_COLUMNS`)."""
    df = timing.copy().sort_values(["driver", "lap"]).reset_index(drop=True)
    if driver is not None:
        df = df[df["driver"] == driver].reset_index(drop=True)
        if df.empty:
            raise InputError(f"no laps of driver {driver} in the timing data")
    if df.empty:
        raise InputError("the session has no laps")
    checks: list[str] = []
    _infer_pit_flags(df, checks)
    reasons = [[] for _ in range(len(df))]
    _basic_rules(df, rules, reasons, checks)
    dev, trend = _pace(df, reasons, rules)
    for i in np.flatnonzero(np.isfinite(dev) & (np.abs(dev) > rules.pace_tolerance)):
        reasons[i].append(f"lap time {df.at[i, 'lap_time_s']:.3f} s is {dev[i]:+.1%} off the stint's pace "
                          f"({trend[i]:.3f} s)")
    valid = np.array([not r for r in reasons])

    groups = []
    for (drv, stint), g in df.groupby(["driver", df["stint"].fillna(-1.0)], sort=True):
        ok = g.index[valid[g.index]]
        times = df.loc[ok, "lap_time_s"].to_numpy()
        groups.append({"driver": drv, "stint": None if stint == -1.0 else float(stint),
                       "valid_laps": len(ok), "usable": min(len(ok), rules.max_laps),
                       "median_lap_s": float(np.median(times)) if np.isfinite(times).any() else None,
                       "rows": list(ok)})
    big = [g for g in groups if g["valid_laps"] >= rules.min_laps]
    if not big:
        summary = "; ".join(f"lap {df.at[i, 'lap']}: {', '.join(r)}" for i, r in enumerate(reasons) if r)
        raise InputError(f"no driver/stint has {rules.min_laps} or more valid laps ({summary})")
    best = max(g["usable"] for g in big)
    eligible = [g for g in big if g["usable"] >= rules.count_share * best]
    chosen = min(eligible, key=lambda g: (np.inf if g["median_lap_s"] is None else g["median_lap_s"], -g["usable"]))

    rows = chosen["rows"]
    if len(rows) > rules.max_laps:
        closeness = np.abs(np.nan_to_num(dev[rows], nan=0.0))
        keep = sorted(np.asarray(rows)[np.argsort(closeness, kind="stable")[:rules.max_laps]])
        for i in set(rows) - set(keep):
            reasons[i].append(f"not needed: the {rules.max_laps} laps closest to the stint's pace were kept")
        rows = keep
    for g in groups:
        if g is not chosen and g["driver"] == chosen["driver"]:
            for i in g["rows"]:
                reasons[i].append(f"valid, but stint {_fmt_stint(chosen['stint'])} was chosen "
                                  f"({chosen['valid_laps']} valid laps, median {chosen['median_lap_s']:.3f} s)"
                                  if chosen["median_lap_s"] is not None else "valid, but another stint was chosen")
    mine = df.index[df["driver"] == chosen["driver"]]
    return Selection(
        driver=str(chosen["driver"]), stint=chosen["stint"],
        laps=[int(df.at[i, "lap"]) for i in rows],
        rejected={int(df.at[i, "lap"]): "; ".join(reasons[i]) for i in mine if reasons[i]},
        candidates=[{k: v for k, v in g.items() if k != "rows"} for g in groups],
        checks=checks,
        pace_s={int(df.at[i, "lap"]): float(trend[i]) for i in rows if np.isfinite(trend[i])},
    )


def _fmt_stint(stint) -> str:
    return "?" if stint is None else str(int(stint))


def _infer_pit_flags(df: pd.DataFrame, checks: list[str]) -> None:
    """Where a driver has no pit flags but stints, a stint change marks out- and in-laps."""
    for drv, g in df.groupby("driver"):
        if g["pit_in"].notna().any() or g["pit_out"].notna().any():
            continue
        if g["stint"].isna().all():
            checks.append(f"{drv}: pit in/out laps not checked (no pit flags, no stints)")
            continue
        laps = g["lap"].to_numpy()
        stint = g["stint"].to_numpy()
        prev_same = np.r_[False, (np.diff(laps) == 1)]
        next_same = np.r_[np.diff(laps) == 1, False]
        out = prev_same & (stint != np.r_[np.nan, stint[:-1]])
        inn = next_same & (stint != np.r_[stint[1:], np.nan])
        df.loc[g.index, "pit_out"] = np.where(out, "inferred", None)
        df.loc[g.index, "pit_in"] = np.where(inn, "inferred", None)
        checks.append(f"{drv}: pit in/out laps inferred from stint changes")


def _basic_rules(df: pd.DataFrame, rules: SelectionRules, reasons: list[list[str]], checks: list[str]) -> None:
    has_times = df.groupby("driver")["lap_time_s"].transform(lambda s: s.notna().any()).to_numpy()
    for col, what in (("track_status", "track status"), ("accurate", "timing accuracy"),
                      ("deleted", "deleted lap times"), ("rainfall", "rain"), ("compound", "tyre compound"),
                      ("gap_ahead_s", "gaps to other cars")):
        if df[col].isna().all():
            checks.append(f"{what}: not in the data, not checked")
    if not has_times.any():
        checks.append("lap times: not in the data, pace not checked")
    for i, row in df.iterrows():
        r = reasons[i]
        if row["lap"] == 1:
            r.append("lap 1 (start)")
        for col, label in (("pit_out", "pit out-lap"), ("pit_in", "pit in-lap")):
            if row[col] == "inferred":
                r.append(f"{label} (inferred from the stint change)")
            elif _true(row[col]):
                r.append(label)
        status = row["track_status"]
        if status is not None and set(status) - {"1"}:
            names = ", ".join(STATUS_NAMES.get(c, f"status {c}") for c in dict.fromkeys(status) if c != "1")
            r.append(f"track status {status} ({names})")
        if row["compound"] is not None and row["compound"].upper() in WET_COMPOUNDS:
            r.append(f"wet compound {row['compound']}")
        if _true(row["rainfall"]):
            r.append("rain during the lap")
        if _false(row["accurate"]):
            r.append("timing marked inaccurate")
        if _true(row["deleted"]):
            r.append("lap time deleted")
        if has_times[i] and not np.isfinite(row["lap_time_s"]):
            r.append("no lap time recorded")
        for col, where in (("gap_ahead_s", "ahead"), ("gap_behind_s", "behind")):
            if np.isfinite(row[col]) and row[col] < rules.min_gap_s:
                r.append(f"car {row[col]:.2f} s {where} at the line")


def _true(value) -> bool:
    return isinstance(value, (bool, np.bool_)) and bool(value)


def _false(value) -> bool:
    return isinstance(value, (bool, np.bool_)) and not bool(value)


def _pace(df: pd.DataFrame, reasons: list[list[str]], rules: SelectionRules) -> tuple[np.ndarray, np.ndarray]:
    """Relative deviation of each clean lap from its stint's robust lap-time trend (NaN: none)."""
    dev = np.full(len(df), np.nan)
    trend = np.full(len(df), np.nan)
    clean = np.array([not r for r in reasons]) & np.isfinite(df["lap_time_s"].to_numpy())
    for _, g in df[clean].groupby(["driver", df["stint"].fillna(-1.0)]):
        lap = g["lap"].to_numpy(float)
        t = g["lap_time_s"].to_numpy(float)
        if len(g) >= 3:
            slope, icpt, _, _ = theilslopes(t, lap)
            ref = icpt + slope * lap
        elif len(g) == 2:
            ref = np.full(len(g), np.median(t))
        else:
            continue
        trend[g.index] = ref
        dev[g.index] = t / ref - 1.0
    return dev, trend
