"""Source specs, JSON reading, track names from folder names, the plugin registry."""

from pathlib import Path

import pytest

from racebench.dataset.sources import parse_source_spec, read_json, resolve_source, track_from_folder_name
from racebench.errors import InputError


def test_source_specs():
    assert parse_source_spec("f1-race") == ("f1-race", None)
    assert parse_source_spec("csv:/data/laps") == ("csv", "/data/laps")
    assert parse_source_spec("fastf1:2025/Bahrain Grand Prix/R") == ("fastf1", "2025/Bahrain Grand Prix/R")
    with pytest.raises(InputError, match="expected NAME or NAME:LOCATION"):
        parse_source_spec(":x")


def test_builtin_sources_are_registered():
    from racebench.harness.plugins import load_registry

    sources = load_registry().telemetry_sources
    assert {"f1-race", "tracinginsights", "fastf1", "csv"} <= set(sources)
    with pytest.raises(InputError, match="unknown telemetry source 'nope'"):
        resolve_source("nope", sources)
    with pytest.raises(InputError, match="found no data .*: set RACEBENCH_DATA to the data folder or give --source csv:PATH"):
        resolve_source("csv", sources)


def test_read_json_reports_truncation(tmp_path):
    path = tmp_path / "lap_4.json"
    path.write_text('{"x": [1, 2, 3], "y": [4, 5')
    with pytest.raises(InputError, match=r"lap_4.json: not valid JSON \(truncated\?\)"):
        read_json(path)
    with pytest.raises(InputError, match="no such file"):
        read_json(tmp_path / "missing.json")


def test_track_from_folder_name():
    known = ["Sakhir", "Spa", "Monza"]
    assert track_from_folder_name(Path("tracinginsights-2026-sakhir-testing"), known) == "Sakhir"
    assert track_from_folder_name(Path("Belgian Grand Prix"), known) == "Spa"
    assert track_from_folder_name(Path("Spanish Grand Prix"), known) == "Catalunya"
    assert track_from_folder_name(Path("workspace"), known) is None
