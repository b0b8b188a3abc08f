"""The race-trajectory CSV: TUM's layout, closed lap, heading convention, round trip."""

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.export import COLUMNS, read_trajectory_csv, trajectory_array, write_trajectory_csv
from racebench.raceline import Raceline
from tests.mintime.helpers import circle


@pytest.fixture
def line():
    track = circle(100.0, 5.0, 2.0)
    return Raceline(track, np.zeros(track.n_points)).with_speed(np.full(track.n_points, 30.0),
                                                                np.zeros(track.n_points))


def test_layout_and_round_trip(line, tmp_path):
    path = write_trajectory_csv(line, tmp_path / "out" / "traj_race_cl.csv")
    text = path.read_text().splitlines()
    assert text[1] == "# s_m; x_m; y_m; psi_rad; kappa_radpm; vx_mps; ax_mps2"
    rows = read_trajectory_csv(path)
    n = line.track.n_points
    assert rows.shape == (n + 1, len(COLUMNS))
    assert rows[-1, 0] == pytest.approx(line.length_m) and np.allclose(rows[-1, 1:], rows[0, 1:])
    assert np.allclose(rows[:-1, 1], line.x_m, atol=1e-6) and np.allclose(rows[:, 5], 30.0)
    assert np.allclose(rows[:, 4], 1.0 / 100.0, rtol=1e-3)
    assert np.all(np.diff(rows[:, 0]) > 0)


def test_heading_conventions(line):
    # counter-clockwise circle starting at (R, 0): the car heads north (+y) there
    north = trajectory_array(line, closed=False)
    east = trajectory_array(line, closed=False, psi_zero="east")
    assert north[0, 3] == pytest.approx(0.0, abs=1e-3)
    assert east[0, 3] == pytest.approx(np.pi / 2, abs=1e-3)
    assert np.all(np.abs(north[:, 3]) <= np.pi)


def test_line_without_speed_exports_nan_and_bad_files_are_named(tmp_path):
    track = circle(50.0, 5.0, 2.0)
    rows = trajectory_array(Raceline(track, np.zeros(track.n_points)))
    assert np.all(np.isnan(rows[:, 5]))
    with pytest.raises(InputError, match="no such file"):
        read_trajectory_csv(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("# x\n1; 2\n")
    with pytest.raises(InputError, match="expected 7 columns"):
        read_trajectory_csv(bad)
    with pytest.raises(InputError, match="psi_zero"):
        trajectory_array(Raceline(track, np.zeros(track.n_points)), psi_zero="west")
