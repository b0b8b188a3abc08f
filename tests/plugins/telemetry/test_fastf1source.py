"""``fastf1``: everything from the point where FastF1 hands over its DataFrames (built here, in
FastF1's column names and dtypes; no network, FastF1 itself is not needed)."""

import numpy as np
import pandas as pd
import pytest

from racebench.dataset.build import BuildOptions, build_track
from racebench.errors import InputError
from racebench.plugins.telemetry.fastf1source import (FastF1Laps, parse_location, positions_from_fastf1,
                                                      session_from_fastf1, timing_from_fastf1)
from racebench.plugins.tracks.builtin import BuiltinTracks

TD = pd.to_timedelta
THETA = np.deg2rad(37.0)


def _laps_frame(n_laps=8):
    """Two drivers; AAA leads, BBB is 0.5 s behind on lap 5 and 3 s elsewhere."""
    rows = []
    for drv, lag in (("AAA", 0.0), ("BBB", 3.0)):
        t = 0.0
        for lap in range(1, n_laps + 1):
            lt = 80.0 + 0.1 * lap
            start = t
            t += lt
            rows.append({"Driver": drv, "LapNumber": float(lap), "LapTime": TD(lt, "s"),
                         "Time": TD(t + (0.5 if (drv == "BBB" and lap == 5) else lag), "s"),
                         "LapStartTime": TD(start + lag, "s"), "Stint": 1.0, "Compound": "MEDIUM",
                         "TrackStatus": "1", "PitInTime": pd.NaT, "PitOutTime": pd.NaT,
                         "IsAccurate": True, "Deleted": False, "Position": 1.0 if drv == "AAA" else 2.0})
    df = pd.DataFrame(rows)
    for col in ("PitInTime", "PitOutTime"):  # FastF1: timedelta64 columns, NaT where no pit
        df[col] = pd.Series(pd.NaT, index=df.index, dtype="timedelta64[ns]")
    a = df["Driver"] == "AAA"
    df.loc[a & (df["LapNumber"] == 3), "TrackStatus"] = "14"
    df.loc[a & (df["LapNumber"] == 4), "Deleted"] = True
    df.loc[a & (df["LapNumber"] == 6), "IsAccurate"] = False
    df.loc[a & (df["LapNumber"] == 8), "PitInTime"] = TD(700.0, "s")
    return df


def _weather():
    """Rain reported once, during AAA's lap 7 (session time 480-561 s)."""
    t = np.arange(0.0, 800.0, 60.0)
    return pd.DataFrame({"Time": TD(t, "s"), "Rainfall": (t == 540.0)})


def test_timing_conversion():
    t = timing_from_fastf1(_laps_frame(), _weather()).set_index(["driver", "lap"])
    assert t.loc[("AAA", 2), "lap_time_s"] == pytest.approx(80.2)
    assert t.loc[("AAA", 3), "track_status"] == "14"
    assert t.loc[("AAA", 4), "deleted"] is True and t.loc[("AAA", 6), "accurate"] is False
    assert t.loc[("AAA", 8), "pit_in"] is True and t.loc[("AAA", 2), "pit_in"] is False
    assert t.loc[("AAA", 7), "rainfall"] is True and t.loc[("AAA", 2), "rainfall"] is False
    assert t.loc[("BBB", 5), "gap_ahead_s"] == pytest.approx(0.5)
    assert t.loc[("AAA", 5), "gap_behind_s"] == pytest.approx(0.5)


def test_missing_columns_are_named():
    with pytest.raises(InputError, match="FastF1 laps: missing column"):
        timing_from_fastf1(pd.DataFrame({"Driver": ["A"]}))


def test_positions_keep_on_track_raw_fixes():
    pos = pd.DataFrame({"X": np.arange(30.0), "Y": np.zeros(30), "Status": ["OnTrack"] * 29 + ["OffTrack"],
                        "Source": ["pos", "interpolation"] * 15})
    lap = positions_from_fastf1("AAA", 3, pos, "fastf1 test")
    assert len(lap.x) == 29 and lap.raw.sum() == 15
    with pytest.raises(InputError, match="no 'X' column"):
        positions_from_fastf1("AAA", 3, pd.DataFrame({"Y": [1.0]}), "fastf1 test")


def test_location_and_missing_fastf1():
    assert parse_location("2025/Bahrain Grand Prix/R") == (2025, "Bahrain Grand Prix", "R")
    assert parse_location("2025") == (2025, None, None)
    with pytest.raises(InputError, match="expected SEASON"):
        parse_location("Bahrain")
    assert FastF1Laps().tracks("2025/Bahrain Grand Prix") == ["Sakhir"]
    try:
        import fastf1  # noqa: F401
    except ImportError:
        with pytest.raises(InputError, match=r"pip install 'racebench\[fastf1\]'"):
            FastF1Laps().session("Sakhir", "2025")


@pytest.mark.slow
def test_a_fastf1_session_builds(syn_track_points):
    track, pos_for = syn_track_points
    ses = session_from_fastf1("Sweepers", _laps_frame(), _weather(), pos_for, season=2030, event="Test GP",
                              session="R", location="2030/Test GP/R")
    build = build_track(ses, track, BuildOptions())
    sel = build.selection
    # AAA keeps one valid lap (see test_timing_conversion); BBB loses lap 5 (0.5 s behind AAA)
    # and laps 7 and 8 (the rain sample at 540 s is the last one before lap 8 starts).
    assert sel.driver == "BBB" and sel.laps == [2, 3, 4, 6]
    for lap, why in {1: "lap 1", 5: "car 0.50 s ahead", 7: "rain", 8: "rain"}.items():
        assert why in sel.rejected[lap], (lap, sel.rejected[lap])
    assert abs(np.rad2deg(build.result.registration.transform.theta_rad) - 37.0) < 0.2


@pytest.fixture(scope="module")
def syn_track_points():
    """Positions in FastF1 units (1/10 m, rotated 37°, offset) of a known line on builtin sweepers."""
    track = BuiltinTracks().load("sweepers", 2.0)
    rng = np.random.default_rng(2)

    def pos_for(drv, lap):
        s = np.mod(rng.uniform(0, track.length_m) + np.arange(0, track.length_m, 14.0), track.length_m)
        d = 5.8 * np.sin(2 * np.pi * 5 * s / track.length_m + 0.4)
        x, y = track.to_cartesian(s, d)
        p = np.column_stack([x, y]) + rng.normal(0, 0.2, (len(s), 2)) - [-3000.0, 8000.0]
        c, sn = np.cos(THETA), np.sin(THETA)
        q = np.round(p @ np.array([[c, -sn], [sn, c]]) / 0.1)
        return pd.DataFrame({"X": q[:, 0], "Y": q[:, 1], "Z": 0.0, "Status": "OnTrack", "Source": "pos"})

    return track, pos_for
