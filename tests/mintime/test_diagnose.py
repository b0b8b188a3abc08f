"""Failure sentences name the cap or the physical reason."""

from dataclasses import replace

from racebench.mintime.config import parse_options
from racebench.mintime.diagnose import failure_message, narrow_sentence, turning_sentence
from tests.mintime.helpers import circle


def test_caps_are_named(tum_racecar):
    track = circle(50.0, 6.0, 5.0)
    cfg = parse_options({"max_iter": "7", "max_time_s": "2"}, tum_racecar)
    assert "iteration cap (max_iter = 7)" in failure_message("Maximum_Iterations_Exceeded", track, tum_racecar, cfg, 7)
    assert "time cap (max_time_s = 2)" in failure_message("Maximum_WallTime_Exceeded", track, tum_racecar, cfg, 3)


def test_physical_reasons(tum_racecar):
    track = circle(30.0, 5.0, 5.0)
    assert narrow_sentence(track, tum_racecar) is None and turning_sentence(track, tum_racecar) is None
    stiff = replace(tum_racecar, steer_max_rad=0.02)
    text = turning_sentence(track, stiff)
    assert "cannot turn the tightest corner" in text and "150.0 m" in text
    wide = replace(tum_racecar, width_m=9.0, optimization_width_m=11.0)
    assert "narrower than the vehicle's optimization width (11.00 m): 10.00 m" in narrow_sentence(track, wide)
    cfg = parse_options({}, stiff)
    msg = failure_message("Infeasible_Problem_Detected", track, stiff, cfg, 40)
    assert msg.startswith("no feasible lap (IPOPT: Infeasible_Problem_Detected): the vehicle cannot turn")


def test_the_advice_names_the_other_seed_mode(tum_racecar):
    track = circle(30.0, 5.0, 5.0)
    for mode, other in (("geometry", "full"), ("full", "geometry")):
        cfg = parse_options({"seed": mode}, tum_racecar)
        assert f"try seed={other}" in failure_message("Infeasible_Problem_Detected", track, tum_racecar, cfg, 40)
