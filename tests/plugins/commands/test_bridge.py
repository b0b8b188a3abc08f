"""bench stream and bench drive as a user runs them (the walkthrough, exit codes, bad options);
picking a run's line."""

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from racebench.bridge import LinePublisher, open_session
from racebench.harness.cli import main
from racebench.harness.records import RunRecord, Status
from racebench.plugins.commands.bridge import EXIT_INCOMPLETE, drive, line_from_run, pick_row, stream
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore
from racebench.plugins.solvers.qss import solve_qss
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from tests.bridge.helpers import ROOT, circle_message, env, free_port, listen_config

KEY = "racebench/test-cli/raceline"


def test_plugin_module_offers_both_commands():
    from racebench.plugins.commands.bridge import racebench_commands

    assert {c.name for c in racebench_commands()} == {"stream", "drive"}


@pytest.mark.slow
def test_walkthrough_from_a_fresh_folder(tmp_path, monkeypatch):
    """docs/bridge.md's walkthrough, smaller: bench run writes the run, bench stream (its own
    process) publishes its fastest line, bench drive drives it at 0.8 of the planned speeds."""
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(main, ["run", "--init", "cl,mc", "--solver", "qss", "--track", "builtin:roboracer-l",
                                    "--vehicle", "roboracer", "--name", "bridge"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    port = free_port()
    cmd = [sys.executable, "-m", "racebench.harness.cli", "stream", "--from-run", str(tmp_path / "results" / "bridge"),
           "--track", "builtin:roboracer-l", "--no-multicast", "--listen", f"tcp/127.0.0.1:{port}", "--duration", "40"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env(), cwd=ROOT)
    try:
        res = CliRunner().invoke(drive, ["--no-multicast", "--connect", f"tcp/127.0.0.1:{port}", "--laps", "1",
                                         "--speed-scale", "0.8", "--timeout", "30"], catch_exceptions=False)
        assert res.exit_code == 0, res.output
        assert "mc → qss" in res.output and "1 laps:" in res.output and "0 gap(s)" in res.output, res.output
        assert "0 lap(s) off track" in res.output, res.output
        assert (tmp_path / "results" / "drive-roboracer.png").is_file()
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate(timeout=5)
    assert "publishing on racebench/roboracer/raceline" in out, out


def test_incomplete_drive_exits_1_and_png_stays_in_results(tmp_path, monkeypatch):
    """A line too fast for the car (1.6 × the friction-limited speed on a circle): the car leaves
    it in the first lap, so 1 of 3 laps is not driven: exit 1. The vehicle's hostile ``name``
    ends up as one safe file name under results/."""
    toml = (ROOT / "racebench" / "plugins" / "vehicles" / "roboracer.toml").read_text()
    vehicle = tmp_path / "evil.toml"
    vehicle.write_text(toml.replace('name = "roboracer"', 'name = "../../pwned"'))
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    port = free_port()
    too_fast = circle_message(radius_m=3.0, v_mps=1.6 * np.sqrt(1.0489 * 9.81 * 3.0))
    with open_session(listen_config(port)) as session, LinePublisher(session, KEY) as pub:
        pub.publish(too_fast)
        res = CliRunner().invoke(drive, ["--no-multicast", "--connect", f"tcp/127.0.0.1:{port}", "--key", KEY,
                                         "--vehicle", str(vehicle), "--laps", "3", "--timeout", "10"],
                                 catch_exceptions=False)
    assert res.exit_code == EXIT_INCOMPLETE == 1, res.output
    assert "stopped: left the line" in res.output and "0 of 3 laps driven" in res.output, res.output
    assert [p.name for p in (work / "results").iterdir()] == ["drive-______pwned.png"]
    assert not list(tmp_path.glob("*.png")) and not list((tmp_path / "a").glob("*.png"))


@pytest.mark.parametrize("args, message", [
    (["--track", "builtin:roboracer-l", "--duration", "-5"], "--duration must be > 0"),
    (["--track", "builtin:roboracer-l", "--key", ""], "--key '' is not a valid zenoh key"),
    (["--track", "builtin:roboracer-l", "--zenoh-config", "no/such.json5"], "zenoh config file 'no/such.json5': not found"),
])
def test_stream_refuses_bad_options_in_one_line(args, message):
    res = CliRunner().invoke(main, ["stream", *args])
    assert res.exit_code == 2 and message in res.output and "Traceback" not in res.output, res.output


def test_drive_refuses_a_bad_zenoh_config_file(tmp_path):
    bad = tmp_path / "car.json5"
    bad.write_text("{ mode: 7 }")
    res = CliRunner().invoke(main, ["drive", "--zenoh-config", str(bad), "--timeout", "1"])
    assert res.exit_code == 2 and f"error: zenoh config file '{bad}':" in res.output, res.output


@pytest.fixture
def run_folder(tmp_path, roboracer):
    track = BuiltinTracks().load("roboracer-l", 2.0)
    store = ResultStore(tmp_path / "run")
    for key, init, scale in (("aaa", "cl", 1.0), ("bbb", "mc", 1.2)):
        line = solve_qss(Raceline(track, np.zeros(track.n_points)), roboracer)
        line = line.with_speed(line.v_mps * scale, line.ax_mps2 * scale**2)
        store.write_run(RunRecord(run_key=key, run_name="r", track=track.name, vehicle="roboracer", initializer=init,
                                  solver="qss", status=Status.OK, step_m=2.0, lap_time_s=line.lap_time_s), line)
    store.write_run(RunRecord(run_key="ccc", run_name="r", track=track.name, vehicle="roboracer", initializer="x",
                              solver="qss", status=Status.FAILED, step_m=2.0))
    return store.root


def test_line_from_a_run_folder(run_folder):
    reg = load_registry()
    fastest = line_from_run(reg, run_folder, track="builtin:roboracer-l", vehicle="roboracer")
    assert fastest.meta.run_key == "bbb" and fastest.meta.initializer == "mc"
    chosen = line_from_run(reg, run_folder, run_key="aaa")
    assert chosen.meta.run_key == "aaa" and chosen.meta.lap_time_s > fastest.meta.lap_time_s
    with pytest.raises(Exception, match="no ok run"):
        pick_row(ResultStore(run_folder).rows(), init="nope")


def test_compute_line_passes_typed_options():
    from racebench.plugins.commands.bridge import compute_line

    reg = load_registry()
    msg = compute_line(reg, "builtin:roboracer-l", "auto", "cl", "mincurv", 2.0, {"mincurv.margin_m": "0.1"})
    assert msg.meta.vehicle == "roboracer" and msg.meta.solver == "mincurv" and msg.meta.lap_time_s > 0
    with pytest.raises(Exception, match="nope"):
        compute_line(reg, "builtin:roboracer-l", "auto", "cl", "qss", 2.0, {"nope": "1"})


def test_stream_errors_are_one_line():
    res = CliRunner().invoke(stream, ["--run-key", "x"])
    assert res.exit_code != 0 and "--run-key needs --from-run" in str(res.exception)


def test_a_line_from_a_run_is_read_only_inside_the_run_folder(run_folder, tmp_path):
    """A row's line_file is input: one that leads out of the folder is refused, naming field and row."""
    from racebench.errors import InputError

    (tmp_path / "outside.parquet").write_bytes((run_folder / "lines" / "bbb.parquet").read_bytes())
    path = run_folder / "runs" / "bbb.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "line_file": "../outside.parquet"}))
    with pytest.raises(InputError) as err:
        line_from_run(load_registry(), run_folder, run_key="bbb")
    assert str(err.value).startswith(f"{path}: field 'line_file' = '../outside.parquet' leaves the run folder")
