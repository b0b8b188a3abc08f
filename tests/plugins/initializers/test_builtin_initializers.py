"""cl, gt and tum-raceline seeds."""

import dataclasses

import numpy as np

from racebench.plugins.initializers.centerline import Centerline
from racebench.plugins.initializers.groundtruth import GroundTruth
from racebench.plugins.initializers.tum_raceline import TumRaceline
from racebench.plugins.tracks.tum import TumTracks
from racebench.options import resolve


def test_centerline_is_zero(circle_track, f1):
    line = Centerline().generate(circle_track, f1, resolve(Centerline()))
    assert np.array_equal(line.d_m, np.zeros(circle_track.n_points))


def test_gt_skips_without_expert_line(circle_track, f1):
    """Only a TUM circuit's expert line can be built; a generated track has no telemetry to build it from."""
    reason = GroundTruth().skip_reason(circle_track, f1)
    assert reason == ("track circle has no expert line: expert lines come from Formula 1 race telemetry "
                      "of real (TUM) circuits, and this track has none")
    reason = GroundTruth().skip_reason(dataclasses.replace(circle_track, name="tum:Circle"), f1)
    assert "no expert line yet" in reason and reason.endswith("bench dataset build)")


def test_gt_uses_the_tracks_expert_line(circle_track, f1):
    circle_track.lines["gt"] = np.full(circle_track.n_points, 1.5)
    assert GroundTruth().skip_reason(circle_track, f1) is None
    assert np.allclose(GroundTruth().generate(circle_track, f1, resolve(GroundTruth())).d_m, 1.5)


def test_tum_raceline_is_its_own_seed(shared_data, f1):
    t = TumTracks().load("Spielberg", 2.0)
    assert TumRaceline().skip_reason(t, f1) is None
    line = TumRaceline().generate(t, f1, resolve(TumRaceline()))
    assert np.array_equal(line.d_m, t.lines["tum-raceline"])
    assert (line.kappa_radpm**2).sum() < (Centerline().generate(t, f1, resolve(Centerline())).kappa_radpm ** 2).sum()
