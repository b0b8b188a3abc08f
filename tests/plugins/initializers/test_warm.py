"""The ``warm`` initializer through ``bench run``: its sources, a sweep's chain, a resume after a kill."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from racebench.harness.cli import main
from racebench.harness.planning import TrackResolver, plan_runs
from racebench.harness.plugins import load_registry

TRACK = ["--track", "builtin:figure-eight", "--step", "14", "--solver", "mintime", "-o", "mintime.verify=false"]
"""The smallest full-size problem a mintime run here has (102 intervals)."""
REPO = Path(__file__).resolve().parents[3]


def bench(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def rows(folder: Path) -> list[dict]:
    return sorted((json.loads(p.read_text()) for p in (folder / "runs").glob("*.json")), key=lambda r: r["vehicle"])


def one_error_line(res, words):
    lines = res.output.strip().splitlines()
    assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error:") and words in lines[0], res.output


def test_warm_runs_only_when_named_and_a_missing_source_is_one_line_before_any_run(tmp_path):
    reg = load_registry()
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:figure-eight", initializers="all", solvers="qss", step_m=14)
    assert "warm" in reg.initializers and "warm" not in {s.initializer for s in plan.specs}  # it needs earlier results
    one_error_line(bench("run", "--init", "warm", *TRACK, "--out", str(tmp_path), "--name", "w"),
                   "initializer warm: no stored mintime solution of track builtin:figure-eight in")
    one_error_line(bench("run", "--init", "warm", *TRACK, "-o", "warm.from=0123456789abcdef", "--out", str(tmp_path),
                         "--name", "w"), "option warm.from=0123456789abcdef: no run 0123456789abcdef with a stored solution")
    one_error_line(bench("run", "--init", "warm", *TRACK, "-o", "warm.from=no/such", "--out", str(tmp_path),
                         "--name", "w"), "option warm.from='no/such': neither a results folder nor a run key")
    assert not (tmp_path / "w" / "runs").exists()


def test_a_sweep_runs_as_a_chain_and_a_resume_after_a_kill_finishes_only_the_rest_in_chain_order(tmp_path):
    cmd = [sys.executable, "-m", "racebench.harness.cli", "run", "--init", "warm", "-o", "warm.fallback=cl", *TRACK,
           "--vehicle", "f1", "--vary", "aero.cl_a_m2=5,5.5,6", "--out", str(tmp_path), "--name", "sweep"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    runs = tmp_path / "sweep" / "runs"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (runs.is_dir() and any(runs.glob("*.json"))) and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)  # killed after the chain's head: no row for what was running
    proc.communicate(timeout=60)
    head = rows(tmp_path / "sweep")
    assert [r["vehicle"] for r in head] == ["f1@aero.cl_a_m2=5"] and head[0]["seed_source"] == "cl"
    res = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "1 resumed" in res.stdout and "2 ok" in res.stdout
    chain = rows(tmp_path / "sweep")
    assert [r["vehicle"] for r in chain] == ["f1@aero.cl_a_m2=5", "f1@aero.cl_a_m2=5.5", "f1@aero.cl_a_m2=6"]
    assert chain[0]["run_key"] == head[0]["run_key"] and chain[0]["timestamp"] == head[0]["timestamp"]
    # each point from its finished neighbour, warm-started with the neighbour's multipliers
    assert [r["seed_source"] for r in chain[1:]] == [chain[0]["run_key"], chain[1]["run_key"]]
    assert all(r["metric_warm_start"] == 1.0 and r["iterations"] < chain[0]["iterations"] for r in chain[1:])
    assert [r["lap_time_s"] for r in chain] == sorted((r["lap_time_s"] for r in chain), reverse=True)  # more downforce
    for r in chain:
        assert (tmp_path / "sweep" / r["solution_file"]).stat().st_size > 10_000
    # another run folder starts from a run key of this one (found beside it), the same car: at once
    res = bench("run", "--init", "warm", "-o", f"warm.from={chain[1]['run_key']}", *TRACK,
                "--vehicle", "f1@aero.cl_a_m2=5.5", "--out", str(tmp_path), "--name", "again")
    assert res.exit_code == 0, res.output
    again = rows(tmp_path / "again")[0]
    assert again["seed_source"] == chain[1]["run_key"] and again["iterations"] <= 10
    assert again["lap_time_s"] == pytest.approx(chain[1]["lap_time_s"], abs=1e-4)


def test_warm_outside_bench_run_needs_a_source():
    """Called directly (a script, a benchmark) without a run folder or ``from``: one clear error."""
    from racebench.errors import InputError
    from racebench.options import defaults

    reg = load_registry()
    warm = reg.initializers["warm"]
    track = TrackResolver(reg).load("builtin:hairpin", 12.0)
    with pytest.raises(InputError, match="needs -o warm.from"):
        warm.generate(track, reg.vehicle("f1"), defaults(warm.options))
