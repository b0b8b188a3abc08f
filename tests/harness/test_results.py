"""Result files: atomic writes, the race-trajectory CSV layout."""

import numpy as np
import pandas as pd
import pytest

from racebench.export import read_trajectory_csv
from racebench.harness.results import ResultStore, atomic_write_bytes
from racebench.plugins.solvers.qss import solve_qss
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
    store.write_run({"run_key": "k", "timestamp": "t", "status": "ok"}, line)
    rows = read_trajectory_csv(tmp_path / "lines" / "k.csv")  # s, x, y, psi, kappa, v, a; closed
    assert rows[0, 0] == 0 and np.all(np.diff(rows[:, 0]) > 0) and len(rows) == circle_track.n_points + 1
    assert np.allclose(rows[:, 4], 0.01, rtol=1e-3)
    assert np.allclose(rows[:-1, 5], line.v_mps, atol=1e-5)
    assert pd.read_parquet(tmp_path / "lines" / "k.parquet").d_m.abs().max() == 0
    assert store.consolidate().run_key.tolist() == ["k"]
