"""``f1-race``: the shared per-circuit race laps (lap_<N>.json + meta.json)."""

import json
from pathlib import Path

import numpy as np
import pytest

from racebench.data import find_data
from racebench.errors import InputError
from racebench.plugins.telemetry.f1race import F1RaceLaps

RACE = find_data("telemetry/f1-2025-race") or Path("../shared/data/telemetry/f1-2025-race")
needs_race = pytest.mark.skipif(not RACE.is_dir(), reason=f"needs {RACE}")


@needs_race
def test_the_13_circuits_and_their_laps():
    src = F1RaceLaps()
    tracks = src.tracks(str(RACE))
    assert len(tracks) == 13 and "Sakhir" in tracks and "Melbourne" in tracks
    ses = src.session("Spielberg", str(RACE))
    assert ses.season == 2025 and ses.units_m == 0.1 and ses.event == "Austrian Grand Prix"
    t = ses.timing
    assert t["lap"].tolist() == [33, 34, 35, 36, 37, 38] and set(t["driver"]) == {"NOR"}
    assert set(t["track_status"]) == {"1"}  # '1 (inferred from rcm.json)' → '1'
    lap = ses.load_lap("NOR", 36)  # a file with ', ' separators
    assert lap.file.endswith("Spielberg/lap_36.json") and len(lap.x) == len(lap.y) > 400
    assert np.isfinite(lap.x).all()


@needs_race
def test_unknown_track_lists_the_known_ones():
    with pytest.raises(InputError, match=r"no telemetry folder for track 'Sochi' \(have: Austin, Budapest"):
        F1RaceLaps().session("Sochi", str(RACE))


def test_meta_errors_name_the_file(tmp_path):
    folder = tmp_path / "Monza"
    folder.mkdir()
    (folder / "lap_3.json").write_text(json.dumps({"x": list(range(30)), "y": list(range(30))}))
    (folder / "meta.json").write_text(json.dumps({"driver": "X", "units_m": -1, "laps": [{"lap": 3}]}))
    with pytest.raises(InputError, match="meta.json: units_m must be a positive number"):
        F1RaceLaps().session("Monza", str(tmp_path))
    (folder / "meta.json").write_text(json.dumps({"driver": "X", "laps": [{"file": "lap_3.json"}]}))
    with pytest.raises(InputError, match=r"meta.json: laps\[0\] has no 'lap' number"):
        F1RaceLaps().session("Monza", str(tmp_path))
    (folder / "lap_4.json").write_text(json.dumps([1, 2]))
    (folder / "meta.json").unlink()
    ses = F1RaceLaps().session("Monza", str(tmp_path))
    assert ses.timing["lap"].tolist() == [3, 4] and "no lap timing" in ses.notes[0]
    with pytest.raises(InputError, match="lap_4.json: expected an object with 'x' and 'y'"):
        ses.load_lap("X", 4)
