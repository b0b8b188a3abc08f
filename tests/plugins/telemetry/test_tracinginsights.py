"""``tracinginsights``: the original per-lap layout, on the shared 2026 Sakhir testing session
and on a small season folder made here (two drivers, gaps at the line)."""

import json
from pathlib import Path

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.plugins.telemetry.tracinginsights import TracingInsightsLaps


def test_the_testing_session(shared_data):
    """Read in place from $RACEBENCH_DATA (the session's own files, never copied here)."""
    src = TracingInsightsLaps()
    testing = shared_data / "telemetry" / "tracinginsights-2026-sakhir-testing"
    assert src.default_location() == str(testing)
    assert src.tracks(str(testing)) == ["Sakhir"]
    ses = src.session("Sakhir", str(testing))
    assert ses.session == "Practice 1" and ses.season == 2026 and ses.units_m == 0.1
    assert "used its only session 'Practice 1'" in ses.notes[0]
    t = ses.timing
    assert len(t) == 133 and set(t["driver"]) == {"VER"}
    assert np.isnan(t.loc[t["lap"] == 1, "lap_time_s"]).all()
    assert t.loc[t["lap"] == 19, "track_status"].item() == "251"
    lap = ses.load_lap("VER", 90)
    assert lap.file.endswith("VER/90_tel.json") and len(lap.x) == 722


def _season(root: Path):
    """<root>/Bahrain Grand Prix/Race/{AAA,BBB}/ with laptimes (incl. session times) and laps."""
    for drv, offset in (("AAA", 0.0), ("BBB", 0.7)):
        folder = root / "Bahrain Grand Prix" / "Race" / drv
        folder.mkdir(parents=True)
        laptimes = {"lap": [1, 2, 3], "time": ["None", 95.0, 95.2], "compound": ["SOFT"] * 3,
                    "stint": [1, 1, 1], "status": ["1", "1", "12"], "pin": ["None"] * 3,
                    "pout": ["None"] * 3, "iacc": [True] * 3, "del": [False] * 3, "wR": [False] * 3,
                    "pos": [1, 1, 1], "sesT": [100.0 + offset, 195.0 + offset, 290.2 + offset]}
        (folder / "laptimes.json").write_text(json.dumps(laptimes))
        for lap in (1, 2, 3):
            tel = {"tel": {"x": list(range(40)), "y": [0] * 40, "time": list(range(40))}}
            (folder / f"{lap}_tel.json").write_text(json.dumps(tel))


def test_a_season_folder_and_gaps_at_the_line(tmp_path):
    _season(tmp_path)
    src = TracingInsightsLaps()
    assert src.tracks(str(tmp_path)) == ["Sakhir"]
    ses = src.session("Sakhir", str(tmp_path))
    t = ses.timing.set_index(["driver", "lap"])
    assert t.loc[("BBB", 2), "gap_ahead_s"] == pytest.approx(0.7)
    assert t.loc[("AAA", 2), "gap_behind_s"] == pytest.approx(0.7)
    assert t.loc[("AAA", 2), "pit_in"] is None and t.loc[("AAA", 2), "accurate"] is True
    only = src.session("Sakhir", str(tmp_path), driver="BBB")
    assert set(only.timing["driver"]) == {"BBB"}
    assert only.timing["gap_ahead_s"].notna().any()  # gaps still computed from every driver


def test_errors_name_the_file(tmp_path):
    _season(tmp_path)
    src = TracingInsightsLaps()
    with pytest.raises(InputError, match="no folder for driver ZZZ"):
        src.session("Sakhir", str(tmp_path), driver="ZZZ")
    with pytest.raises(InputError, match="no such event folder for track 'Monza'"):
        src.session("Monza", str(tmp_path))
    laptimes = tmp_path / "Bahrain Grand Prix" / "Race" / "AAA" / "laptimes.json"
    data = json.loads(laptimes.read_text())
    data["time"] = data["time"][:2]
    laptimes.write_text(json.dumps(data))
    with pytest.raises(InputError, match="AAA/laptimes.json: 'time' has 2 values but 'lap' has 3"):
        src.session("Sakhir", str(tmp_path))
