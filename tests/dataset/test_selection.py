"""Lap selection: every rule with a known answer, the driver/stint choice, the lap cap."""

import numpy as np
import pytest

from racebench.dataset.model import timing_frame
from racebench.dataset.selection import SelectionRules, select_laps
from racebench.errors import InputError


def _race(driver="AAA", base=90.0, n=30, **overrides):
    """A 30-lap race of one driver: stint 1 laps 1-14 (in-lap 14), stint 2 laps 15-30 (out-lap 15),
    0.05 s/lap faster from fuel burn, with pit flags as FastF1 sets them."""
    rows = []
    for lap in range(1, n + 1):
        rows.append({"driver": driver, "lap": lap, "lap_time_s": base - 0.05 * lap + (0.3 if lap > 14 else 0.0),
                     "compound": "MEDIUM" if lap <= 14 else "HARD", "stint": 1 if lap <= 14 else 2,
                     "track_status": "1", "pit_in": lap == 14, "pit_out": lap == 15,
                     "accurate": True, "deleted": False, "rainfall": False})
    for lap, fields in overrides.items():
        rows[int(lap.removeprefix("lap")) - 1].update(fields)
    return rows


def test_each_rule_names_its_reason():
    rows = _race(lap5={"track_status": "124"}, lap6={"compound": "INTERMEDIATE"}, lap7={"deleted": True},
                 lap8={"accurate": False}, lap9={"lap_time_s": 92.5}, lap10={"rainfall": True},
                 lap11={"lap_time_s": None})
    sel = select_laps(timing_frame(rows), SelectionRules(min_laps=3))
    r = sel.rejected
    assert r[1].startswith("lap 1")
    assert "track status 124 (yellow flag, safety car)" in r[5]
    assert "wet compound INTERMEDIATE" in r[6]
    assert "lap time deleted" in r[7]
    assert "timing marked inaccurate" in r[8]
    assert "off the stint's pace" in r[9] and "+3." in r[9]
    assert "rain during the lap" in r[10]
    assert "no lap time recorded" in r[11]
    assert "pit in-lap" in r[14] and "pit out-lap" in r[15]


def test_the_longer_stint_wins_and_other_stints_are_named():
    sel = select_laps(timing_frame(_race()))
    assert sel.stint == 2.0
    assert sel.laps == list(range(16, 31))
    assert "stint 2 was chosen" in sel.rejected[2]


def test_pace_trend_keeps_a_fuel_burn_stint():
    """A stint 2 % faster at its end than at its start (fuel) is not cut by a 1 % band."""
    rows = [{"driver": "AAA", "lap": lap, "lap_time_s": 100.0 - 0.1 * lap, "stint": 1} for lap in range(2, 22)]
    rows[9]["lap_time_s"] += 2.0  # lap 11: traffic
    sel = select_laps(timing_frame(rows))
    assert 11 not in sel.laps and "off the stint's pace" in sel.rejected[11]
    assert len(sel.laps) == 15
    assert set(sel.laps) <= set(range(2, 22)) - {11}
    assert all("not needed" in sel.rejected[lap] for lap in set(range(2, 22)) - {11} - set(sel.laps))


def test_fast_driver_wins_among_long_stints():
    rows = _race("SLO", base=91.0) + _race("FST", base=90.0) + _race("FEW", base=85.0, n=6)
    sel = select_laps(timing_frame(rows))
    assert sel.driver == "FST"
    drivers = {c["driver"] for c in sel.candidates}
    assert drivers == {"SLO", "FST", "FEW"}


def test_a_close_car_disqualifies_the_lap():
    rows = _race()
    rows[20]["gap_ahead_s"] = 0.6
    rows[21]["gap_behind_s"] = 0.4
    rows[22]["gap_ahead_s"] = 2.5
    sel = select_laps(timing_frame(rows))
    assert "car 0.60 s ahead" in sel.rejected[21]
    assert "car 0.40 s behind" in sel.rejected[22]
    assert 23 in sel.laps


def test_pit_laps_are_inferred_from_stint_changes():
    rows = _race()
    for r in rows:
        r["pit_in"] = r["pit_out"] = None
    sel = select_laps(timing_frame(rows))
    assert "inferred from the stint change" in sel.rejected[14]
    assert "inferred from the stint change" in sel.rejected[15]
    assert any("inferred from stint changes" in c for c in sel.checks)


def test_no_timing_at_all_keeps_every_lap():
    sel = select_laps(timing_frame([{"driver": "X", "lap": lap} for lap in (3, 4, 5, 6)]))
    assert sel.laps == [3, 4, 5, 6]
    assert any("pace not checked" in c for c in sel.checks)


def test_too_few_valid_laps_is_an_error():
    rows = _race(n=3)  # lap 1 out, two valid laps left
    with pytest.raises(InputError, match="no driver/stint has 3 or more valid laps"):
        select_laps(timing_frame(rows))


def test_unknown_driver_is_an_error():
    with pytest.raises(InputError, match="no laps of driver ZZZ"):
        select_laps(timing_frame(_race()), driver="ZZZ")


def test_reasons_cover_every_lap_of_the_driver():
    sel = select_laps(timing_frame(_race()))
    assert set(sel.laps) | set(sel.rejected) == set(range(1, 31))
    assert not set(sel.laps) & set(sel.rejected)
    assert np.isfinite(list(sel.pace_s.values())).all()
