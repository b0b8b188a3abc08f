"""Dataset files: round trip, other grids, errors, and the tum plugin serving ``gt``."""

import json

import numpy as np
import pytest

from racebench.dataset.files import LINE_COLUMNS, load_expert_line, read_dataset, write_dataset
from racebench.errors import InputError


def _columns(track, d):
    x, y = track.to_cartesian(track.s_m, d)
    return {"s_m": track.s_m, "x_m": track.x_m, "y_m": track.y_m, "kappa_radpm": track.kappa_radpm,
            "w_left_m": track.w_left_m, "w_right_m": track.w_right_m, "d_m": d,
            "d_spread_m": np.full_like(d, 0.1), "n_laps": np.full_like(d, 5), "measured": np.ones_like(d),
            "x_race_m": x, "y_race_m": y}


def _laps():
    return {"lap": np.array([1, 1]), "x_m": np.array([0.0, 1.0]), "y_m": np.array([0.0, 1.0]),
            "s_m": np.array([0.0, 1.0]), "d_m": np.array([0.1, 0.2])}


@pytest.fixture
def stored(sweepers, tmp_path):
    d = 3.0 * np.sin(2 * np.pi * 4 * sweepers.s_m / sweepers.length_m)
    write_dataset("Sweep", _columns(sweepers, d), {"track_length_m": sweepers.length_m, "driver": "X"},
                  _laps(), tmp_path)
    return d, tmp_path


def test_round_trip(stored):
    d, root = stored
    ds = read_dataset("Sweep", root)
    assert tuple(ds.columns) == LINE_COLUMNS
    np.testing.assert_allclose(ds.columns["d_m"], d, atol=1e-8)
    assert ds.meta["format"] == "racebench-expert-line" and ds.meta["driver"] == "X"
    assert ds.laps["lap"].tolist() == [1, 1]
    header = (root / "Sweep.csv").read_text().splitlines()[1]
    assert header == "# " + ",".join(LINE_COLUMNS)


def test_same_grid_and_other_grids(sweepers, stored):
    d, root = stored
    np.testing.assert_allclose(load_expert_line(sweepers, "Sweep", root), d, atol=1e-8)
    fine = sweepers.resampled(1.0)
    d_fine = load_expert_line(fine, "Sweep", root)
    expected = 3.0 * np.sin(2 * np.pi * 4 * fine.s_m / fine.length_m)
    np.testing.assert_allclose(d_fine, expected, atol=0.01)


def test_missing_dataset_is_none(sweepers, tmp_path):
    assert load_expert_line(sweepers, "Nowhere", tmp_path) is None


def test_another_reference_line_is_refused(chicane, stored):
    _, root = stored
    with pytest.raises(InputError, match=r"Sweep.csv: built on a reference line .* rebuild"):
        load_expert_line(chicane, "Sweep", root)


def test_unreadable_files_name_themselves(stored):
    _, root = stored
    (root / "Sweep.json").write_text("{")
    with pytest.raises(InputError, match="Sweep.json: not valid JSON"):
        read_dataset("Sweep", root)
    (root / "Bad.csv").write_text("# title\n# a,b\n1,2\n")
    with pytest.raises(InputError, match="Bad.csv: expected columns s_m,x_m"):
        read_dataset("Bad", root)


def test_tum_tracks_serve_the_expert_line_as_gt(syn, tmp_path, monkeypatch):
    if not syn.has_data("tracks/tum-racetrack-database"):
        pytest.skip("needs the TUM racetrack database")
    from racebench.plugins.tracks.tum import TumTracks

    monkeypatch.setenv("RACEBENCH_DATA", str(syn.DATA))
    monkeypatch.setenv("RACEBENCH_DATASET", str(tmp_path))
    plain = TumTracks().load("Spielberg", 2.0)
    assert "gt" not in plain.lines
    d = np.clip(plain.lines["tum-raceline"], -plain.w_right_m, plain.w_left_m)
    write_dataset("Spielberg", _columns(plain, d), {"track_length_m": plain.length_m}, _laps(), tmp_path)
    with_gt = TumTracks().load("Spielberg", 2.0)
    np.testing.assert_allclose(with_gt.lines["gt"], d, atol=1e-8)
    coarse = TumTracks().load("Spielberg", 4.0)
    assert len(coarse.lines["gt"]) == coarse.n_points
    json.loads((tmp_path / "Spielberg.json").read_text())
