"""Options: defaults per vehicle size, pass-through of IPOPT options, one-line errors."""

import math

import pytest

from racebench.errors import InputError
from racebench.mintime.config import parse_options


def test_defaults_depend_on_vehicle_size(tum_racecar, roboracer):
    assert parse_options({}, tum_racecar).step_m == 3.0
    assert parse_options({}, roboracer).step_m == 0.15
    cfg = parse_options({}, tum_racecar)
    assert cfg.seed == "geometry" and cfg.max_time_s == math.inf and cfg.path_points == "all"
    assert parse_options({}, roboracer).v_guess_mps == 5.0


def test_values_and_ipopt_pass_through(tum_racecar):
    cfg = parse_options({"step_m": "6", "seed": "full", "max_iter": "50", "max_time_s": "12.5",
                         "ipopt.mu_strategy": "adaptive", "ipopt.acceptable_iter": "5"}, tum_racecar)
    assert (cfg.step_m, cfg.seed, cfg.max_iter, cfg.max_time_s) == (6.0, "full", 50, 12.5)
    opts = cfg.ipopt_options()
    assert opts["mu_strategy"] == "adaptive" and opts["acceptable_iter"] == 5
    assert opts["max_wall_time"] == 12.5 and opts["linear_solver"] == "mumps"


@pytest.mark.parametrize("options, words", [
    ({"stepm": "3"}, "unknown option 'stepm'"),
    ({"step_m": "abc"}, "'step_m' must be a number"),
    ({"step_m": "-1"}, "'step_m' must be > 0"),
    ({"max_iter": "2.5"}, "'max_iter' must be an integer"),
    ({"seed": "magic"}, "'seed' must be one of geometry, full"),
    ({"verify": "maybe"}, "'verify' must be true or false"),
    ({"coarse_step_m": "2", "step_m": "3"}, "'coarse_step_m' (2.0) must be larger"),
])
def test_bad_options_name_the_option(tum_racecar, options, words):
    with pytest.raises(InputError) as exc:
        parse_options(options, tum_racecar)
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_scoped_keys(tum_racecar):
    cfg = parse_options({"mintime.step_m": "6", "mintime.ipopt.tol": "1e-5", "mincurv.margin_m": "0.2"},
                        tum_racecar)
    assert cfg.step_m == 6.0 and cfg.ipopt_options()["tol"] == 1e-5
    with pytest.raises(InputError, match="unknown option 'stepm'"):
        parse_options({"mintime.stepm": "3"}, tum_racecar)
