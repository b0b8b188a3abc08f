"""Result files: atomic writes, the race-trajectory CSV layout, the run lock, rows read back safely."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from racebench.export import read_trajectory_csv
from racebench.errors import InputError, RacebenchError
from racebench.harness.records import RunRecord, Status
from racebench.harness.results import ResultStore, atomic_write_bytes
from racebench.qss import solve_qss
from racebench.raceline import Raceline


def test_atomic_write_leaves_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "a.json"
    atomic_write_bytes(target, b"old")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr("racebench.harness.results.os.replace", broken_replace)
    with pytest.raises(OSError):
        atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_trajectory_csv_layout(circle_track, f1, tmp_path):
    line = solve_qss(Raceline(circle_track, np.zeros(circle_track.n_points)), f1)
    store = ResultStore(tmp_path)
    store.write_run(record("k"), line)
    rows = read_trajectory_csv(tmp_path / "lines" / "k.csv")  # s, x, y, psi, kappa, v, a; closed
    assert rows[0, 0] == 0 and np.all(np.diff(rows[:, 0]) > 0) and len(rows) == circle_track.n_points + 1
    assert np.allclose(rows[:, 4], 0.01, rtol=1e-3)
    assert np.allclose(rows[:-1, 5], line.v_mps, atol=1e-5)
    assert pd.read_parquet(tmp_path / "lines" / "k.parquet").d_m.abs().max() == 0
    assert store.consolidate().run_key.tolist() == ["k"]


def record(key: str, **fields) -> RunRecord:
    return RunRecord(run_key=key, run_name="r", track="t", vehicle="v", initializer="i", solver="s",
                     status=Status.OK, timestamp="t", **fields)


def test_record_round_trips_through_its_row():
    rec = record("k", iterations=3, lap_time_s=1.5, timings_s={"ipopt": 2.0}, metrics={"objective": 4.0},
                 seed_info={"checkpoint": "fold-1"}, machine={"machine": "host"})
    row = rec.to_row()
    assert row["time_ipopt_s"] == 2.0 and row["metric_objective"] == 4.0 and row["seed_checkpoint"] == "fold-1"
    assert row["status"] == "ok" and row["machine"] == "host"
    assert RunRecord.from_row(row) == rec


def test_files_respect_the_umask(tmp_path):
    import os

    old = os.umask(0o022)
    try:
        ResultStore(tmp_path).write_run(record("k"))
    finally:
        os.umask(old)
    assert (tmp_path / "runs" / "k.json").stat().st_mode & 0o777 == 0o644


def test_two_writers_on_one_folder(tmp_path):
    """A second bench run on a held folder is refused; concurrent consolidations lose no row."""
    import threading

    a, b = ResultStore(tmp_path), ResultStore(tmp_path)
    with a.lock():
        with pytest.raises(RacebenchError, match="in use by another bench run"):
            with b.lock():
                pass
    for i in range(20):
        a.write_run(record(f"k{i:02d}"))
    threads = [threading.Thread(target=store.consolidate) for store in (a, b) * 4]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(pd.read_parquet(a.table_path)) == 20


def test_the_lock_file_goes_with_the_lock_and_a_second_writer_is_still_refused(tmp_path):
    """``bench run`` leaves no .run.lock behind; while another process holds the folder, a second
    ``bench run`` is refused with its pid, and once it lets go the folder is free again."""
    import subprocess
    import sys

    from click.testing import CliRunner

    from racebench.harness.cli import main

    args = ["run", "--init", "cl", "--track", "builtin:roboracer-l", "--solver", "qss", "--out", str(tmp_path)]
    res = CliRunner().invoke(main, [*args, "--name", "done"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert (tmp_path / "done" / "runs").is_dir() and not (tmp_path / "done" / ".run.lock").exists()

    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from racebench.harness.results import ResultStore\n"
         f"with ResultStore({str(tmp_path / 'busy')!r}).lock():\n print('held', flush=True); sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        res = CliRunner().invoke(main, [*args, "--name", "busy"])
        assert res.exit_code == 2 and f"in use by another bench run (pid {holder.pid})" in res.output
        assert not (tmp_path / "busy" / "runs").exists()
    finally:
        holder.communicate("", timeout=30)
    assert holder.returncode == 0 and not (tmp_path / "busy" / ".run.lock").exists()
    with ResultStore(tmp_path / "busy").lock():
        assert (tmp_path / "busy" / ".run.lock").read_text() == f"pid {__import__('os').getpid()}"


def test_a_lock_won_on_a_removed_lock_file_holds_nothing(tmp_path):
    """A waiter that opened .run.lock just before its holder removed it gets an flock on a file that
    is no longer in the folder: that lock must neither count as holding the folder nor block it."""
    import fcntl

    store = ResultStore(tmp_path)
    with store.lock():
        stale = open(tmp_path / ".run.lock", "a+")  # opened while held ...
    fcntl.flock(stale, fcntl.LOCK_EX | fcntl.LOCK_NB)  # ... and won after the release: the inode is gone
    try:
        with store.lock():  # the path is locked anew, and that lock excludes others as before
            with pytest.raises(RacebenchError, match="in use by another bench run"):
                with ResultStore(tmp_path).lock():
                    pass
    finally:
        stale.close()


def write_row(store: ResultStore, key: str, **fields) -> Path:
    row = {**record(key).to_row(), **fields}
    path = store.run_path(key)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(row))
    return path


@pytest.mark.parametrize("field, value, message", [
    ("lap_time_s", "fast", "field 'lap_time_s' must be a number or null (got \"fast\")"),
    ("iterations", [1, 2], "field 'iterations' must be an integer or null (got [1, 2])"),
    ("iterations", True, "field 'iterations' must be an integer or null (got true)"),
    ("status", "great", "field 'status' must be one of ok, failed, skipped (got 'great')"),
    ("line_file", 3, "field 'line_file' must be a text or null (got 3)"),
])
def test_a_row_of_the_wrong_type_is_refused_naming_its_file_and_field(tmp_path, field, value, message):
    store = ResultStore(tmp_path)
    write_row(store, "good", iterations=12, lap_time_s=80)  # an integer is a number
    path = write_row(store, "bad", **{field: value})
    with pytest.raises(InputError) as err:
        store.rows()
    assert str(err.value) == f"{path}: {message}; fix or delete the file"


def test_a_file_that_is_no_json_is_skipped(tmp_path):
    store = ResultStore(tmp_path)
    write_row(store, "good")
    (tmp_path / "runs" / "notes.json").write_text("not json")
    assert [r["run_key"] for r in store.rows()] == ["good"]


def test_row_paths_stay_inside_the_run_folder(tmp_path):
    run = tmp_path / "run"
    store = ResultStore(run)
    (run / "lines").mkdir(parents=True)
    (run / "lines" / "k.parquet").write_bytes(b"x")
    (tmp_path / "outside.parquet").write_bytes(b"x")
    (run / "lines" / "link.parquet").symlink_to(tmp_path / "outside.parquet")
    assert store.row_path({"run_key": "k", "line_file": "lines/k.parquet"}, "line_file") == (run / "lines" / "k.parquet").resolve()
    where = f"{run / 'runs' / 'k.json'}: field 'line_file'"
    for value in (str(tmp_path / "outside.parquet"), "../outside.parquet", "lines/../../outside.parquet",
                  "lines/link.parquet"):
        with pytest.raises(InputError) as err:
            store.row_path({"run_key": "k", "line_file": value}, "line_file")
        assert str(err.value) == f"{where} = {value!r} leaves the run folder {run} (only files inside it are read)"
    with pytest.raises(InputError, match=r"field 'line_file' = 'lines/gone.parquet': no such file in"):
        store.row_path({"run_key": "k", "line_file": "lines/gone.parquet"}, "line_file")
    with pytest.raises(InputError, match=r"field 'seed_file' must name a file in the run folder \(got None\)"):
        store.row_path({"run_key": "k"}, "seed_file")
