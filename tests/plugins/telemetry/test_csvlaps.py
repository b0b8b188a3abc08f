"""``csv``: plain x,y per lap."""

import json

import pytest

from racebench.errors import InputError
from racebench.plugins.telemetry.csvlaps import CsvLaps


def _write(folder, name, rows, header="x_m,y_m"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text((header + "\n" if header else "") + "\n".join(f"{x},{y}" for x, y in rows) + "\n")


def test_metres_from_the_header(tmp_path):
    rows = [(i * 10.0, 0.5 * i) for i in range(30)]
    _write(tmp_path / "Monza", "lap_7.csv", rows)
    _write(tmp_path / "Monza", "lap_8.csv", rows)
    src = CsvLaps()
    assert src.tracks(str(tmp_path)) == ["Monza"]
    ses = src.session("Monza", str(tmp_path))
    assert ses.units_m == 1.0 and ses.timing["lap"].tolist() == [7, 8]
    lap = ses.load_lap("?", 8)
    assert lap.x[3] == 30.0 and lap.y[3] == 1.5


def test_units_from_meta_and_timing(tmp_path):
    folder = tmp_path / "Spa"
    _write(folder, "3.csv", [(i * 100, i) for i in range(30)], header="x,y")
    (folder / "meta.json").write_text(json.dumps({"driver": "PIA", "units_m": 0.1,
                                                  "laps": [{"lap": 3, "lap_time_s": 106.2, "status": "1"}]}))
    ses = CsvLaps().session("Spa", str(tmp_path))
    assert ses.units_m == 0.1 and ses.timing.iloc[0]["lap_time_s"] == 106.2
    assert ses.timing.iloc[0]["driver"] == "PIA"


def test_bad_rows_name_file_and_line(tmp_path):
    folder = tmp_path / "Spa"
    _write(folder, "lap_1.csv", [(1, 2), ("x", 3)])
    ses = CsvLaps().session("Spa", str(tmp_path))
    with pytest.raises(InputError, match=r"lap_1.csv: line 3: not a number"):
        ses.load_lap("?", 1)
    _write(folder, "lap_1.csv", [(1, 2)], header="a,b")
    with pytest.raises(InputError, match=r"lap_1.csv: header has no x/y"):
        ses.load_lap("?", 1)
    with pytest.raises(InputError, match="no lap CSV files for track 'Monza'"):
        CsvLaps().session("Monza", str(tmp_path))
