"""A figure-eight whose passes cross on a bridge: the crossover is listed, Frenet conversions
stay on their pass, and qss, mincurv and mintime run across it."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from racebench import mincurv as mc
from racebench.plugins.solvers.qss import solve_qss
from racebench.plugins.tracks.builtin import CURVES, BuiltinTracks
from racebench.raceline import Raceline
from racebench.track import CrossoverNotice


def load(step_m: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CrossoverNotice)
        return BuiltinTracks().load("figure-eight", step_m)


@pytest.fixture(scope="module")
def eight():
    return load(2.0)


def circular_gap(a, b, length):
    g = np.abs(np.asarray(a) - np.asarray(b)) % length
    return np.minimum(g, length - g)


def test_the_crossover_is_listed_with_a_notice(eight):
    with pytest.warns(CrossoverNotice, match=r"builtin curve 'figure-eight': crossover at \(-?0\.0, -?0\.0\) m: "
                                             r"s = 4\d\d\.\d m passes s = 11\d\d\.\d m at 53°"):
        BuiltinTracks().load("figure-eight", 2.0)
    (c,) = eight.crossovers
    cur = CURVES["figure-eight"]
    # x = a sin φ, y = b sin 2φ: φ → φ + π mirrors x, so s → s + L/2 maps the curve onto its
    # mirror image: the crossings (φ = π, 2π) are half a lap apart, at 2·atan(2b/a) = 53.13°
    assert c.s_b_m - c.s_a_m == pytest.approx(eight.length_m / 2, abs=0.5)
    assert c.angle_deg == pytest.approx(np.degrees(2 * np.arctan(2 * cur["half_height_m"] / cur["half_length_m"])), abs=0.1)
    assert np.hypot(c.x_m, c.y_m) < 1e-3
    assert c.radius_m > cur["half_width_m"]
    assert len(eight.resampled(5.0).crossovers) == 1


@pytest.mark.parametrize("which", ["s_a_m", "s_b_m"])
def test_frenet_stays_on_the_pass_through_the_crossover(eight, which):
    c = eight.crossovers[0]
    s = getattr(c, which) + np.linspace(-40.0, 40.0, 401)
    d = 5.0 * np.sin(np.linspace(0.0, 3.0, 401))  # weaving across the whole width
    x, y = eight.to_cartesian(s, d)
    s_near, _ = eight.to_frenet(x, y)
    assert circular_gap(s_near, s, eight.length_m).max() > 100  # plain nearness jumps passes
    guess = eight.wrap(s + np.random.default_rng(0).uniform(-3.0, 3.0, len(s)))
    for s2, d2 in (eight.to_frenet(x, y, path=True), eight.to_frenet(x, y, s_guess_m=guess)):
        assert circular_gap(s2, s, eight.length_m).max() < 1e-6
        assert np.abs(d2 - d).max() < 1e-6


def test_offsets_of_a_line_across_the_crossover(eight):
    d = 4.5 * np.sin(2 * np.pi * 3 * eight.s_m / eight.length_m)
    x, y = eight.to_cartesian(eight.s_m, d)
    assert np.abs(eight.offsets_of_line(x, y) - d).max() < 1e-3


def test_mincurv_and_qss_across_the_crossover(eight, f1):
    res = mc.min_curvature(eight, 2.0)
    assert res.converged
    objectives = [h["objective"] for h in res.history]
    assert all(b <= a for a, b in zip(objectives, objectives[1:])) and objectives[-1] < 0.97 * objectives[0]
    half = 6.0 - 1.0
    assert np.all(np.abs(res.d_m) <= half + 1e-9)  # each pass inside its own corridor
    # s → s + L/2 mirrors the curve (x → −x), so left and right swap: d(s + L/2) = −d(s)
    n = eight.n_points
    assert np.allclose(eight.interp(res.d_m, eight.s_m + eight.length_m / 2), -res.d_m, atol=0.05)
    mc_lap = solve_qss(Raceline(eight, res.d_m), f1).lap_time_s
    cl_lap = solve_qss(Raceline(eight, np.zeros(n)), f1).lap_time_s
    assert 0 < mc_lap < cl_lap
    # the line's own points map back to its offsets, through the crossover too
    line = Raceline(eight, res.d_m)
    assert np.abs(eight.offsets_of_line(line.x_m, line.y_m) - res.d_m).max() < 1e-3


@pytest.mark.slow
def test_mintime_across_the_crossover(f1):
    from racebench.mintime.config import parse_options
    from racebench.mintime.solve import solve_mintime

    veh = f1
    track = load(10.0)  # 143 points: seconds
    seed = Raceline(track, mc.min_curvature(track, veh.optimization_width_m).d_m)
    run = solve_mintime(seed, veh, parse_options({"step_m": "10"}, veh))
    assert run.solution.success
    lap_qss = solve_qss(seed, veh).lap_time_s
    assert 0.9 * lap_qss < run.solution.lap_time_s < 1.3 * lap_qss
    assert np.all(np.abs(run.line.d_m) <= 6.0 - 0.5 * veh.optimization_width_m + 1e-3)


def test_a_path_that_starts_inside_the_crossover_zone(eight):
    c = eight.crossovers[0]
    s = c.s_b_m + np.linspace(-2.0, 60.0, 200)  # starts next to the crossing point
    x, y = eight.to_cartesian(s, np.full(len(s), -3.0))
    s2, d2 = eight.to_frenet(x, y, path=True)
    assert circular_gap(s2, s, eight.length_m).max() < 1e-6 and np.allclose(d2, -3.0)
