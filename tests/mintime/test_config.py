"""Options: defaults per vehicle size, pass-through of IPOPT options, one-line errors."""

import math

import pytest

from racebench.errors import InputError
from racebench.mintime.config import parse_options


def test_defaults_depend_on_vehicle_size(tum_racecar, roboracer):
    assert parse_options({}, tum_racecar).step_m == 3.0
    assert parse_options({}, roboracer).step_m == 0.3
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
    ({"stepm": "3"}, "unknown option 'mintime.stepm' (did you mean 'step_m'?)"),
    ({"step_m": "abc"}, "mintime.step_m='abc': must be a number"),
    ({"step_m": "-1"}, "mintime.step_m='-1': must be > 0"),
    ({"max_iter": "2.5"}, "mintime.max_iter='2.5': must be a whole number"),
    ({"seed": "magic"}, "mintime.seed='magic': must be one of geometry, full"),
    ({"verify": "maybe"}, "mintime.verify='maybe': must be true or false"),
    ({"coarse_step_m": "2", "step_m": "3"}, "mintime.coarse_step_m=2: must be larger than step_m (3)"),
    ({"tol": "inf"}, "mintime.tol='inf': must be a finite number"),
    ({"ipopt.foo": "bar"}, "option mintime.ipopt.foo: IPOPT has no option 'foo'"),
    ({"ipopt.linear_solvr": "mumps"}, "IPOPT has no option 'linear_solvr' (its options: "),
    ({"ipopt.linear_solvr": "mumps"}, "did you mean 'linear_solver'?"),
    ({"ipopt.tol": "-1"}, "option mintime.ipopt.tol=-1: IPOPT's tol must be in (0, inf)"),
    ({"ipopt.tol": "inf"}, "option mintime.ipopt.tol=inf: must be a finite number"),
    ({"ipopt.acceptable_tol": "nan"}, "option mintime.ipopt.acceptable_tol=nan: must be a finite number"),
    ({"ipopt.bound_frac": "0.7"}, "IPOPT's bound_frac must be in (0, 0.5]"),
    ({"ipopt.max_iter": "fast"}, "mintime.ipopt.max_iter='fast': IPOPT's max_iter is a number"),
    ({"ipopt.mu_strategy": "nope"}, "IPOPT's mu_strategy takes one of monotone, adaptive"),
])
def test_bad_options_name_the_option(tum_racecar, options, words):
    with pytest.raises(InputError) as exc:
        parse_options(options, tum_racecar)
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_every_option_has_help_and_a_default_of_its_type():
    from racebench.mintime.config import OPTIONS

    for o in OPTIONS:
        assert o.help and (o.default is None or o.is_passthrough or isinstance(o.default, o.type)), o.name


def test_inf_is_accepted_where_an_option_documents_it(tum_racecar):
    assert parse_options({"max_time_s": "inf"}, tum_racecar).max_time_s == math.inf


def test_a_profile_sets_its_documented_values_and_an_explicit_option_wins(tum_racecar):
    from racebench.mintime.config import REFERENCE

    documented = dict(REFERENCE.values)
    cfg = parse_options({"profile": "reference"}, tum_racecar)
    assert cfg.profile == "reference"
    assert cfg == parse_options({**documented, "profile": "reference"}, tum_racecar)
    assert (cfg.path_points, cfg.scaling, cfg.row_scaling, cfg.friction_lower, cfg.penalty_force_n) == (
        "end", "tum", "tum", 0.0, 10000.0)
    assert cfg.omega_max_radps == pytest.approx(math.pi / 2) and cfg.max_iter == 2000
    mine = parse_options({"profile": "reference", "path_points": "all", "max_iter": "50"}, tum_racecar)
    assert (mine.path_points, mine.max_iter, mine.scaling, mine.profile) == ("all", 50, "tum", "reference")
    assert parse_options({}, tum_racecar).profile == "default"
    with pytest.raises(InputError, match=r"mintime.profile='paper': must be one of default, reference"):
        parse_options({"profile": "paper"}, tum_racecar)


def test_a_profile_is_in_the_run_key(tum_racecar):
    """The profile is an option: the harness records it and it changes the run key."""
    from racebench.harness.planning import TrackResolver, plan_runs
    from racebench.harness.plugins import load_registry

    reg = load_registry()

    def spec(**options):
        plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl",
                         solvers="mintime", options=options)
        return plan.specs[0]

    plain, profiled = spec(), spec(**{"mintime.profile": "reference"})
    assert plain.key != profiled.key
    assert ("profile", "reference") in profiled.solver_options and ("path_points", "end") in profiled.solver_options
