"""Planning: how the command's arguments become run specs and their keys."""

import re

import pytest

from racebench.errors import InputError
from racebench.harness.planning import TrackResolver, display_keys, follow_step, parse_vary, plan_runs, plugin_options
from racebench.harness.plugins import load_registry


def solver_keys(reg, **options):
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="qss,mintime",
                     step_m=6.0, options=options)
    return {s.solver: s.key for s in plan.specs}


def test_a_given_step_is_the_grid_of_a_solver_with_its_own_unless_its_option_is_given():
    reg = load_registry()
    assert follow_step(reg, "qss,mintime", 6.0, {}) == {"mintime.step_m": "6.0"}  # qss runs on the seed's grid
    every = follow_step(reg, "all", 6.0, {"mintime.step_m": "12"})  # installed plugins (tumref) follow the step too
    assert every["mintime.step_m"] == "12" and all(v == "6.0" for k, v in every.items() if k != "mintime.step_m")
    assert follow_step(reg, "mintime", 6.0, {"step_m": "12"}) == {"step_m": "12"}
    followed = solver_keys(reg, **follow_step(reg, "qss,mintime", 6.0, {}))
    assert followed == solver_keys(reg, **{"mintime.step_m": "6"})  # the same run as the explicit option
    assert followed["mintime"] != solver_keys(reg)["mintime"] and followed["qss"] == solver_keys(reg)["qss"]


def test_a_display_option_reaches_the_solver_but_not_the_run_key_or_record():
    reg = load_registry()
    plain = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="mintime",
                      options={"mintime.max_iter": "50"}).specs[0]
    shown = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="mintime",
                      options={"mintime.max_iter": "50", "mintime.progress": "5"}).specs[0]
    assert shown.key == plain.key and shown.options_json == plain.options_json == '{"mintime.max_iter": 50}'
    assert shown.solver_display == (("progress", 5),) and plain.solver_display == ()
    assert plugin_options(reg.solvers["mintime"], shown.solver_options + shown.solver_display)["progress"] == 5
    assert display_keys(reg, {"mintime.progress": "1", "progress": "2", "mintime.max_iter": "3"}) == {
        "mintime.progress", "progress"}


def test_vary_expands_each_vehicle_into_named_variants_that_enter_the_run_keys():
    reg = load_registry()
    vary = parse_vary(["aero.cl_a_m2=5:6:0.5", "powertrain.power_max_w=700000,740000"])
    assert vary == {"aero.cl_a_m2": [5.0, 5.5, 6.0], "powertrain.power_max_w": [700000.0, 740000.0]}
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="qss",
                     vehicles="f1", vary=vary)
    names = [s.vehicle for s in plan.specs]
    assert names[:2] == ["f1@aero.cl_a_m2=5,powertrain.power_max_w=700000",
                         "f1@aero.cl_a_m2=5,powertrain.power_max_w=740000"] and len(names) == 6
    assert len({s.key for s in plan.specs}) == 6 and plan.request["vary"] == vary
    car = reg.vehicle(names[-1])  # c_l·A = 6 m², the f1's balance kept; the power as given
    assert car.lift_coeff_front_kgpm + car.lift_coeff_rear_kgpm == pytest.approx(0.5 * 1.225 * 6.0)
    assert car.lift_coeff_front_kgpm / 0.5 / 1.225 / 6.0 == pytest.approx(1.5125 / (1.5125 + 1.8563), rel=1e-4)
    assert car.power_max_w == 740000.0 and car.name == names[-1]
    assert parse_vary(["tyres.front.B=9.5,10,10.5"]) == {"tyres.front.B": [9.5, 10.0, 10.5]}
    assert parse_vary(["aero.drag_coeff_kgpm=0.7:0.8:0.05"])["aero.drag_coeff_kgpm"] == [0.7, 0.75, 0.8]


@pytest.mark.parametrize("pair, words", [
    ("aero.cl_a=4:6:0.25", "unknown vehicle field 'aero.cl_a'; did you mean aero.cl_a_m2?"),
    ("aero.drag_coeff_kgpm=0.7,fast", "'fast' is not a number"),
    ("aero.drag_coeff_kgpm=0.9:0.7:0.05", "empty range (needs lo ≤ hi and step > 0)"),
    ("aero.drag_coeff_kgpm=0.7:0.9:0", "empty range"),
    ("aero.drag_coeff_kgpm", "expected FIELD=a,b,c or FIELD=lo:hi:step"),
    ("aero.drag_coeff_kgpm=0:1:1e-6", "exceed"),
])
def test_a_bad_vary_is_one_error_naming_it(pair, words):
    with pytest.raises(InputError, match=re.escape(words)) as exc:
        parse_vary([pair])
    assert str(exc.value).startswith(f"--vary {pair}") and "\n" not in str(exc.value)


def test_a_variant_outside_the_plausible_range_is_refused_before_any_run():
    reg = load_registry()
    with pytest.raises(InputError, match=r"f1@aero.drag_coeff_kgpm=500'.*outside the plausible range"):
        plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="qss",
                  vehicles="f1", vary=parse_vary(["aero.drag_coeff_kgpm=500"]))
