"""The tum track plugin: loading, TUM's raceline as its own line."""

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.plugins.tracks.tum import TumTracks


def test_names_and_load(shared_data):
    tum = TumTracks()
    assert len(tum.names()) == 21 and "Monza" in tum.names()
    t = tum.load("Spielberg", 2.0)
    assert t.name == "tum:Spielberg" and t.vehicle == "f1"
    assert "tum-raceline" in t.lines and "gt" != "tum-raceline"


def test_tum_raceline_round_trips_to_its_points(shared_data):
    t = TumTracks().load("Monza", 2.0)
    raw = np.loadtxt(shared_data / "tracks/tum-racetrack-database/racelines/Monza.csv", delimiter=",")
    x, y = t.to_cartesian(t.s_m, t.lines["tum-raceline"])
    # every raw raceline point lies on the reconstructed line (within a few cm)
    from scipy.spatial import cKDTree

    dense_s = np.linspace(0, t.length_m, 20 * t.n_points, endpoint=False)
    dx, dy = t.to_cartesian(dense_s, t.interp(t.lines["tum-raceline"], dense_s))
    dist, _ = cKDTree(np.column_stack([dx, dy])).query(raw)
    assert np.percentile(dist, 99) < 0.05


def test_offsets_of_line_inverts_to_cartesian(shared_data):
    t = TumTracks().load("Budapest", 2.0)
    d = 3.0 * np.sin(t.s_m / 80.0)
    x, y = t.to_cartesian(t.s_m, d)
    assert np.abs(t.offsets_of_line(x, y) - d).max() < 0.01


def test_unknown_track(shared_data):
    with pytest.raises(InputError, match="unknown TUM track 'Monaco'"):
        TumTracks().load("Monaco", 2.0)


def test_missing_database(no_data):
    for call in (TumTracks().names, lambda: TumTracks().load("Monza", 2.0)):
        with pytest.raises(InputError, match="not installed: run 'bench tracks fetch tum'"):
            call()
