"""Generated tracks: deterministic, closed, of the sizes promised."""

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.plugins.tracks.builtin import BuiltinTracks, turtle


def test_roboracer_track_is_an_l_with_both_turn_directions():
    t = BuiltinTracks().load("roboracer-l", 2.0)
    assert t.vehicle == "roboracer"
    assert 20 <= t.length_m <= 40
    width = t.w_left_m + t.w_right_m
    assert np.all((width >= 1.5) & (width <= 2.5))
    assert t.step_m <= 0.101  # never the F1 step on a 1:10 track
    assert t.kappa_radpm.max() > 0.5 and t.kappa_radpm.min() < -0.5  # left and right corners
    assert (np.abs(t.kappa_radpm) < 0.05).mean() > 0.25  # straights


@pytest.mark.parametrize("name", ["hairpin", "chicane", "sweepers"])
def test_full_size_circuits(name):
    t = BuiltinTracks().load(name, 2.0)
    assert t.vehicle == "f1" and 1500 < t.length_m < 6000
    assert np.allclose(np.diff(t.s_m), 2.0, rtol=0.01)


def test_deterministic():
    a, b = BuiltinTracks().load("chicane", 2.0), BuiltinTracks().load("chicane", 2.0)
    assert np.array_equal(a.x_m, b.x_m) and np.array_equal(a.kappa_radpm, b.kappa_radpm)


def test_turtle_closes_and_turns_by_arcs():
    x, y = turtle([("S", 10.0), ("L", 5.0, 180), ("S", 10.0), ("L", 5.0, 180)], step_m=0.1)
    assert np.hypot(x[-1] - x[0], y[-1] - y[0]) < 0.2
    assert y.max() == pytest.approx(10.0, abs=0.01)


def test_unknown_builtin():
    with pytest.raises(InputError, match="unknown builtin track 'nope'"):
        BuiltinTracks().load("nope", 2.0)
