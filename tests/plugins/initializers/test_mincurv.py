"""The ``mc`` initializer: the minimum-curvature line as a seed."""

from __future__ import annotations

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.harness.plugins import load_registry
from racebench.mincurv import min_curvature
from racebench.raceline import Raceline
from racebench.track import Track
from racebench.options import resolve


@pytest.fixture(scope="module")
def registry():
    return load_registry()


def ellipse(half_width_m=6.0) -> Track:
    t = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    w = np.full(200, half_width_m)
    return Track.from_points(80 * np.cos(t), 40 * np.sin(t), w, w, name="ellipse")


def test_mc_seed_is_the_min_curvature_line_for_the_vehicle(registry):
    veh = registry.vehicle("roboracer")
    track = ellipse()
    init = registry.initializers["mc"]
    assert init.skip_reason(track, veh) is None
    seed = init.generate(track, veh, resolve(init))
    assert isinstance(seed, Raceline) and seed.track is track
    assert np.allclose(seed.d_m, min_curvature(track, veh.optimization_width_m).d_m, atol=1e-9)
    assert np.max(np.abs(seed.d_m)) <= 6.0 - veh.optimization_width_m / 2 + 1e-9


def test_qss_on_the_mc_seed_equals_the_mincurv_solver(registry):
    veh = registry.vehicle("f1")
    track = ellipse()
    seed = registry.initializers["mc"].generate(track, veh, resolve(registry.initializers["mc"]))
    via_seed = registry.solvers["qss"].solve(seed, veh, resolve(registry.solvers["qss"], {})).raceline
    direct = registry.solvers["mincurv"].solve(Raceline(track, np.zeros(track.n_points)), veh, resolve(registry.solvers["mincurv"], {})).raceline
    assert via_seed.lap_time_s == pytest.approx(direct.lap_time_s, rel=1e-9)


def test_too_narrow_track_names_track_and_s(registry):
    veh = registry.vehicle("f1")  # 2.5 m optimization width
    with pytest.raises(InputError, match=r"track ellipse: too narrow .* at s = 0.0 m"):
        registry.initializers["mc"].generate(ellipse(half_width_m=1.0), veh, resolve(registry.initializers["mc"]))
