"""``bench dataset build`` / ``show`` on a real circuit of the shared race telemetry."""

import json

import pytest
from click.testing import CliRunner

from racebench.harness.cli import main


@pytest.fixture(scope="module")
def built(syn, tmp_path_factory):
    if not (syn.has_data("telemetry/f1-2025-race/Spielberg") and syn.has_data("tracks/tum-racetrack-database")):
        pytest.skip("needs the shared race telemetry and the TUM database")
    out = tmp_path_factory.mktemp("ds")
    result = CliRunner().invoke(main, ["dataset", "build", "--track", "Spielberg", "--out", str(out),
                                          "--report", str(out / "quality.md")],
                                env={"RACEBENCH_DATA": str(syn.DATA)})
    return result, out


@pytest.mark.slow
def test_build_writes_files_and_prints_the_quality_table(built):
    result, out = built
    assert result.exit_code == 0, result.output
    assert "expert-line quality" in result.output and "Spielberg" in result.output
    assert "done 1/1: Spielberg (" in result.output  # no terminal: a line per built track
    meta = json.loads((out / "Spielberg.json").read_text())
    assert meta["driver"] == "NOR" and meta["laps_used"] == [33, 34, 35, 36, 37, 38]
    assert meta["quality"]["residual_m"] < 3.5
    assert "study Table I" in (out / "quality.md").read_text()


def test_show_writes_a_png_into_results_not_into_the_dataset(built, syn, tmp_path, monkeypatch):
    _, out = built
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["dataset", "show", "Spielberg", "--dir", str(out)],
                                env={"RACEBENCH_DATA": str(syn.DATA)})
    assert result.exit_code == 0, result.output
    assert (tmp_path / "results" / "dataset-Spielberg.png").read_bytes()[:4] == b"\x89PNG"
    assert not list(out.glob("*.png"))


def test_errors_are_one_line(tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["dataset", "show", "Nowhere", "--dir", str(tmp_path)])
    assert res.exit_code == 2 and "error: no dataset for track 'Nowhere'" in res.output
    res = runner.invoke(main, ["dataset", "build", "--source", "nope", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "unknown telemetry source 'nope'" in res.output
    res = runner.invoke(main, ["dataset", "build", "--source", f"f1-race:{tmp_path}", "--track", "Monza",
                                  "--out", str(tmp_path)])
    assert res.exit_code == 2 and "1 of 1 tracks failed" in res.output and "Monza" in res.output
