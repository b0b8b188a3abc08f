"""bench stream in one process, bench drive in another, as a user runs them; picking a run's line."""

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from racebench.harness.records import RunRecord, Status
from racebench.plugins.commands.bridge import drive, line_from_run, pick_row, stream
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore
from racebench.plugins.solvers.qss import solve_qss
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from tests.bridge.helpers import ROOT, env, free_port


def test_plugin_module_offers_both_commands():
    from racebench.plugins.commands.bridge import racebench_commands

    assert {c.name for c in racebench_commands()} == {"stream", "drive"}


def test_stream_then_drive(tmp_path):
    port = free_port()
    cmd = [sys.executable, "-m", "racebench.harness.cli", "stream", "--track", "builtin:roboracer-l", "--init", "cl",
           "--solver", "qss", "--no-multicast", "--listen", f"tcp/127.0.0.1:{port}", "--duration", "40"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env(), cwd=ROOT)
    try:
        png = tmp_path / "drive.png"
        res = CliRunner().invoke(drive, ["--no-multicast", "--connect", f"tcp/127.0.0.1:{port}", "--laps", "1",
                                         "--speed-scale", "0.8", "--timeout", "30", "--png", str(png)],
                                 catch_exceptions=False)
        assert res.exit_code == 0, res.output
        assert "cl → qss" in res.output and "1 laps:" in res.output and "0 gap(s)" in res.output, res.output
        assert png.is_file()
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate(timeout=5)
    assert "publishing on racebench/roboracer/raceline" in out, out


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
