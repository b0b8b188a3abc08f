"""Planning: how the command's arguments become run specs and their keys."""

from racebench.harness.planning import TrackResolver, display_keys, follow_step, plan_runs, plugin_options
from racebench.harness.plugins import load_registry


def solver_keys(reg, **options):
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="qss,mintime",
                     step_m=6.0, options=options)
    return {s.solver: s.key for s in plan.specs}


def test_a_given_step_is_the_grid_of_a_solver_with_its_own_unless_its_option_is_given():
    reg = load_registry()
    assert follow_step(reg, "qss,mintime", 6.0, {}) == {"mintime.step_m": "6.0"}  # qss runs on the seed's grid
    assert follow_step(reg, "all", 6.0, {"mintime.step_m": "12"}) == {"mintime.step_m": "12"}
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
