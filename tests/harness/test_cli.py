"""The bench command line, run as a user would."""

import subprocess
import sys

import pandas as pd
from click.testing import CliRunner

from racebench.harness.cli import main
from tests.plugins.tracks.test_tum import make_archive


def bench(*args, cwd=None):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_list_shows_builtins_and_the_example_plugin():
    out = bench("list").output
    for name in ("cl", "gt", "tum-raceline", "qss", "builtin:roboracer-l", "f1", "roboracer", "shortest", "f1-lowdrag"):
        assert name in out, name
    assert "tum:Monza" in bench("list", "tracks").output
    sources = bench("list", "telemetry_sources").output
    for name in ("f1-race", "tracinginsights", "fastf1", "csv"):
        assert name in sources, name


def test_console_script_is_installed():
    proc = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "bench run --init all --track all" in proc.stdout


def test_run_all_on_builtin_tracks_and_resume(tmp_path):
    res = bench("run", "--init", "all", "--track", "builtin:roboracer-l,builtin:hairpin", "--out", str(tmp_path),
                "--name", "x")
    assert res.exit_code == 0, res.output
    assert "summary" in res.output and "ok" in res.output
    table = pd.read_parquet(tmp_path / "x" / "results.parquet")
    assert set(table.initializer) >= {"cl", "gt", "shortest"}
    assert (table[table.initializer == "cl"].status == "ok").all()
    assert (table[table.initializer == "gt"].status == "skipped").all()
    again = bench("run", "--init", "all", "--track", "builtin:roboracer-l,builtin:hairpin", "--out", str(tmp_path),
                  "--name", "x")
    assert again.exit_code == 2 and "already holds" in again.output
    resumed = bench("run", "--init", "all", "--track", "builtin:roboracer-l,builtin:hairpin", "--out", str(tmp_path),
                    "--resume")
    assert resumed.exit_code == 0 and "resumed" in resumed.output


def test_example_plugin_runs_through_bench(tmp_path):
    res = bench("run", "--init", "shortest", "--track", "builtin:hairpin", "--vehicle", "f1-lowdrag",
                "--out", str(tmp_path), "--name", "s")
    assert res.exit_code == 0, res.output
    row = pd.read_parquet(tmp_path / "s" / "results.parquet").iloc[0]
    assert (row.initializer, row.vehicle, row.status) == ("shortest", "f1-lowdrag", "ok")


def test_bad_input_is_one_line(tmp_path):
    res = CliRunner().invoke(main, ["run", "--track", "Atlantis", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "error: unknown track 'Atlantis'" in res.output
    assert "Traceback" not in res.output
    car = tmp_path / "car.toml"
    car.write_text("name = 'car'\n")
    res = CliRunner().invoke(main, ["run", "--vehicle", str(car), "--track", "builtin:hairpin", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "car.toml: missing table [chassis]" in res.output
    res = CliRunner().invoke(main, ["run", "-o", "novalue", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "key=value" in res.output


def test_show_track_writes_png(tmp_path):
    out = tmp_path / "monza.png"
    res = bench("show", "track", "tum:Monza", "--out", str(out))
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "tum-raceline" in res.output


def test_tracks_fetch_from_local_archive(shared_data, tmp_path):
    archive = make_archive(shared_data, tmp_path / "db.zip", tracks=("Monza",))
    res = bench("tracks", "fetch", "tum", "--source", str(archive), "--dest", str(tmp_path / "db"))
    assert res.exit_code == 0 and "1 tracks" in res.output
    assert (tmp_path / "db" / "tracks" / "Monza.csv").is_file()


def test_report_prints_statistics_and_writes_plots(tmp_path):
    res = bench("run", "--init", "cl,shortest", "--track", "builtin:hairpin,builtin:chicane,builtin:sweepers",
                "--out", str(tmp_path), "--name", "rep")
    assert res.exit_code == 0, res.output
    rep = bench("report", str(tmp_path / "rep"))
    assert rep.exit_code == 0, rep.output
    assert "mean ± std" in rep.output and "paired against 'cl'" in rep.output
    pngs = sorted(p.name for p in (tmp_path / "rep" / "plots").glob("*.png"))
    assert pngs == ["speed-builtin-chicane-qss-f1.png", "speed-builtin-hairpin-qss-f1.png",
                    "speed-builtin-sweepers-qss-f1.png"]
