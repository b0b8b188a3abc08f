"""The timing table, lap validation and gaps at the line."""

import numpy as np
import pytest

from racebench.dataset.model import gaps_at_line, lap_positions, timing_frame
from racebench.errors import InputError


def test_timing_frame_normalizes_flags_and_missing_values():
    df = timing_frame([{"driver": "A", "lap": 2, "lap_time_s": "None", "pit_in": "None", "pit_out": 5012.3,
                        "accurate": "true", "deleted": False, "compound": "nan", "track_status": 1}])
    row = df.iloc[0]
    assert np.isnan(row["lap_time_s"]) and row["pit_in"] is None and row["pit_out"] is True
    assert row["accurate"] is True and row["deleted"] is False
    assert row["compound"] is None and row["track_status"] == "1"
    assert np.isnan(row["gap_ahead_s"])


def test_lap_positions_errors_name_the_file():
    with pytest.raises(InputError, match="lap_3.json: x has 30 values but y has 29"):
        lap_positions("A", 3, np.zeros(30), np.zeros(29), "lap_3.json")
    y = np.zeros(30)
    y[7] = np.inf
    with pytest.raises(InputError, match=r"lap_3.json: y\[7\] is not a finite number"):
        lap_positions("A", 3, np.zeros(30), y, "lap_3.json")
    with pytest.raises(InputError, match="lap_3.json: x/y hold values that are not numbers"):
        lap_positions("A", 3, ["a"] * 30, np.zeros(30), "lap_3.json")
    with pytest.raises(InputError, match="only 5 position points"):
        lap_positions("A", 3, np.zeros(5), np.zeros(5), "lap_3.json")


def test_gaps_at_the_line():
    drivers = ["A", "B", "A", "B", "C"]
    ends = [100.0, 100.8, 190.0, 192.0, np.nan]
    ahead, behind = gaps_at_line(drivers, ends)
    np.testing.assert_allclose(ahead[:4], [np.nan, 0.8, 89.2, 2.0], equal_nan=True)
    np.testing.assert_allclose(behind[:4], [0.8, 89.2, 2.0, np.nan], equal_nan=True)
    assert np.isnan(ahead[4]) and np.isnan(behind[4])
