"""Result files: atomic writes, the race-trajectory CSV layout."""

import numpy as np
import pandas as pd
import pytest

from racebench.export import read_trajectory_csv
from racebench.errors import RacebenchError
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
