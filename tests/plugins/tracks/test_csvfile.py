"""Tracks given by path."""

import pytest

from racebench.errors import InputError
from racebench.plugins.tracks.csvfile import CsvTracks


def test_loads_any_tum_format_file(shared_data):
    p = shared_data / "tracks/tum-racetrack-database/tracks/Sakhir.csv"
    provider = CsvTracks()
    assert provider.accepts(str(p)) and not provider.accepts("Monza")
    t = provider.load(str(p), 2.0)
    assert t.name == "csv:Sakhir" and t.length_m > 5000
    assert provider.names() == []


def test_missing_path(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        CsvTracks().load(str(tmp_path / "x.csv"), 2.0)
