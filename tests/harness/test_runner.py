"""The runner: cross product, skip rules, failures recorded, resume after a crash."""

import json

import pandas as pd
import pytest

from racebench import SolverResult, hookimpl
from racebench.errors import InputError
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore
from racebench.harness.planning import RunSpec, TrackResolver, plan_runs
from racebench.harness.runner import run_plan


class Flaky:
    """A test solver: fails on one track, returns a failed status on another, counts calls."""

    name = "flaky"
    description = "test solver"
    options = ()

    def __init__(self):
        self.calls = []
        self.interrupt_after = None

    def skip_reason(self, track, vehicle, initializer):
        return "declines the chicane" if track.name == "builtin:chicane" else None

    def solve(self, seed, vehicle, options):
        self.calls.append(seed.track.name)
        if self.interrupt_after is not None and len(self.calls) > self.interrupt_after:
            raise KeyboardInterrupt
        if seed.track.name == "builtin:hairpin":
            raise RuntimeError("boom")
        if seed.track.name == "builtin:sweepers":
            return SolverResult(raceline=None, status="failed", solver_status="Infeasible", message="no way")
        from racebench.qss import solve_qss

        return SolverResult(raceline=solve_qss(seed, vehicle), iterations=3, timings_s={"build": 0.1},
                            metrics={"answer": 42.0}, history=[{"iteration": 0, "objective": 1.0}])


class FlakyPlugin:
    def __init__(self):
        self.solver = Flaky()

    @hookimpl
    def racebench_solvers(self):
        return [self.solver]


@pytest.fixture
def setup():
    plugin = FlakyPlugin()
    reg = load_registry(extra_plugins={"flaky": plugin})
    return reg, TrackResolver(reg), plugin.solver


BUILTINS = "builtin:roboracer-l,builtin:hairpin,builtin:chicane,builtin:sweepers"


def test_plan_is_the_cross_product(setup):
    reg, resolver, _ = setup
    plan = plan_runs(reg, resolver, tracks=BUILTINS, initializers="cl,gt", solvers="qss,flaky", repetitions=2)
    # gt has no line on builtin tracks and flaky declines the chicane: decided once, not per repetition
    assert len(plan.skipped) == 4 * 2 + 1 and len(plan.specs) == (4 * 2 - 1) * 2
    assert len(set(plan.keys)) == len(plan.keys)
    same = RunSpec("builtin:hairpin", "f1", "cl", "qss")
    assert same.key == RunSpec("builtin:hairpin", "f1", "cl", "qss").key
    assert same.key != RunSpec("builtin:hairpin", "f1", "cl", "qss", solver_options=(("seed", "full"),)).key


def test_a_swept_option_multiplies_only_the_plugins_that_have_it(setup):
    reg, resolver, _ = setup
    plan = plan_runs(reg, resolver, tracks="builtin:hairpin,builtin:sweepers", initializers="cl,mc",
                     solvers="qss,mintime", options={"seed": ["geometry", "full"]})
    modes = [dict(s.solver_options).get("seed") for s in plan.specs]
    # qss has no seed option: one run per track and seed; mintime: one per seed mode
    assert modes.count(None) == 2 * 2 and modes.count("geometry") == modes.count("full") == 2 * 2
    assert len(set(plan.keys)) == len(plan.keys) == 12


def test_bad_names_fail_before_running(setup):
    reg, resolver, _ = setup
    with pytest.raises(InputError, match="unknown track 'Atlantis'"):
        plan_runs(reg, resolver, tracks="Atlantis", initializers="cl", solvers="qss")
    with pytest.raises(InputError, match="unknown solver 'ipopt-magic'"):
        plan_runs(reg, resolver, tracks="builtin:hairpin", initializers="cl", solvers="ipopt-magic")


def test_bare_and_path_track_names(setup, shared_data):
    reg, resolver, _ = setup
    assert resolver.canonical("hairpin") == "builtin:hairpin"
    assert resolver.canonical("Monza") == "tum:Monza"
    path = str(shared_data / "tracks/tum-racetrack-database/tracks/Spa.csv")
    assert resolver.canonical(path) == f"csv:{path}"


def test_every_outcome_is_recorded_and_the_run_goes_on(setup, tmp_path):
    reg, resolver, solver = setup
    plan = plan_runs(reg, resolver, tracks=BUILTINS, initializers="cl,gt", solvers="flaky")
    store = ResultStore(tmp_path / "r")
    rows = [r.to_row() for r in run_plan(plan, reg, store, run_name="r")]
    by = {(r["track"], r["initializer"]): r for r in rows}
    assert by[("builtin:roboracer-l", "cl")]["status"] == "ok"
    assert by[("builtin:roboracer-l", "cl")]["vehicle"] == "roboracer"  # auto → the track's vehicle
    assert by[("builtin:hairpin", "cl")]["status"] == "failed"
    assert "RuntimeError: boom" in by[("builtin:hairpin", "cl")]["message"]
    assert by[("builtin:sweepers", "cl")]["solver_status"] == "Infeasible"
    assert by[("builtin:chicane", "cl")]["status"] == "skipped"
    assert by[("builtin:chicane", "cl")]["message"] == "declines the chicane"
    assert "no expert line" in by[("builtin:hairpin", "gt")]["message"]
    table = pd.read_parquet(store.table_path)
    assert len(table) == 8
    ok = table[table.status == "ok"].iloc[0]
    assert ok.iterations == 3 and ok.metric_answer == 42.0 and ok.time_build_s == 0.1
    assert ok.lap_time_s > 0 and ok.total_time_s >= ok.solve_time_s
    for col in ("code_version", "machine", "cpu", "version_numpy", "version_casadi", "timestamp"):
        assert ok[col], col
    line = store.line(ok.run_key)
    assert {"s_m", "x_m", "y_m", "d_m", "vx_mps"} <= set(line.columns)
    assert (tmp_path / "r" / "history" / f"{ok.run_key}.parquet").is_file()


def test_too_narrow_track_is_skipped_with_the_place(setup, tmp_path):
    reg, resolver, _ = setup
    plan = plan_runs(reg, resolver, tracks="builtin:roboracer-l", initializers="cl", solvers="qss", vehicles="f1")
    (rec,) = run_plan(plan, reg, ResultStore(tmp_path / "n"), run_name="n")
    assert rec.status == "skipped" and "too narrow" in rec.message and "s = " in rec.message


def test_interrupt_keeps_finished_runs_and_resume_skips_them(setup, tmp_path):
    reg, resolver, solver = setup
    plan = plan_runs(reg, resolver, tracks="builtin:roboracer-l", initializers="cl", solvers="flaky",
                     repetitions=4)
    store = ResultStore(tmp_path / "c")
    solver.interrupt_after = 2
    with pytest.raises(KeyboardInterrupt):
        run_plan(plan, reg, store, run_name="c")
    assert len(store.rows()) == 2 and len(pd.read_parquet(store.table_path)) == 2
    before = {p.name: p.read_bytes() for p in (tmp_path / "c" / "runs").iterdir()}
    assert not list((tmp_path / "c").rglob("*.tmp"))
    solver.interrupt_after = None
    solver.calls.clear()
    rows = run_plan(plan, reg, store, run_name="c", resume=True)
    assert [r.shown_status for r in rows] == ["resumed", "resumed", "ok", "ok"]
    assert len(solver.calls) == 2
    for name, data in before.items():  # finished rows are never rewritten
        assert (tmp_path / "c" / "runs" / name).read_bytes() == data
    assert len(pd.read_parquet(store.table_path)) == 4


def test_damaged_row_file_is_ignored_not_fatal(setup, tmp_path):
    reg, resolver, _ = setup
    store = ResultStore(tmp_path / "d")
    (tmp_path / "d" / "runs").mkdir(parents=True)
    (tmp_path / "d" / "runs" / "junk.json").write_text("{not json")
    plan = plan_runs(reg, resolver, tracks="builtin:hairpin", initializers="cl", solvers="qss")
    (rec,) = run_plan(plan, reg, store, run_name="d")
    assert rec.status == "ok" and [r["run_key"] for r in store.rows()] == [rec.run_key]
    assert (tmp_path / "d" / "runs" / "junk.json").read_text() == "{not json"
    assert json.loads(store.run_path(rec.run_key).read_text())["lap_time_s"] == rec.lap_time_s


@pytest.mark.slow
def test_same_key_same_numbers_alone_after_others_and_in_reverse_order(tmp_path):
    """Bit-identical rows and lines whatever ran before in the process, in any batch order."""
    from dataclasses import replace

    reg = load_registry()
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin,builtin:chicane", initializers="cl,mc",
                     solvers="qss,mincurv")
    numbers = ("lap_time_s", "iterations", "metrics")

    def results(items, name):
        store = ResultStore(tmp_path / name)
        recs = run_plan(replace(plan, items=items), reg, store, run_name="x")
        return {r.run_key: ([getattr(r, k) for k in numbers], store.line(r.run_key)) for r in recs}

    forward = results(plan.items, "forward")
    backward = results(plan.items[::-1], "backward")
    last = plan.items[-1]
    alone = results([last], "alone")
    assert forward.keys() == backward.keys()
    for key, (nums, line) in forward.items():
        assert backward[key][0] == nums
        pd.testing.assert_frame_equal(backward[key][1], line, check_exact=True)
    assert alone[last.key][0] == forward[last.key][0]
    pd.testing.assert_frame_equal(alone[last.key][1], forward[last.key][1], check_exact=True)


class Tagged:
    """A test initializer that says what made its line."""

    name = "tagged"
    description = "centre line with an info tag"
    options = ()

    def skip_reason(self, track, vehicle):
        return None

    def generate(self, track, vehicle, options):
        import numpy as np

        from racebench import Raceline

        return Raceline(track, np.zeros(track.n_points), info={"checkpoint": "fold-2", "variant": "study"})


class TaggedPlugin:
    @hookimpl
    def racebench_initializers(self):
        return [Tagged()]


def test_what_a_seed_says_about_itself_is_recorded(tmp_path):
    reg = load_registry(extra_plugins={"tagged": TaggedPlugin()})
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="tagged", solvers="qss")
    (rec,) = run_plan(plan, reg, ResultStore(tmp_path / "t"), run_name="t")
    row = pd.read_parquet(tmp_path / "t" / "results.parquet").iloc[0]
    assert rec.seed_info == {"checkpoint": "fold-2", "variant": "study"}
    assert (row.seed_checkpoint, row.seed_variant) == ("fold-2", "study")
    assert (tmp_path / "t" / row.seed_file).is_file()


class Listener:
    def __init__(self):
        self.seen = []

    @hookimpl
    def racebench_run_finished(self, record, store_root):
        self.seen.append((record.run_key, record.status, (store_root / "runs" / f"{record.run_key}.json").is_file()))
        if len(self.seen) == 1:
            raise RuntimeError("a listener's bug")


def test_run_finished_event_after_the_files_and_a_listeners_error_is_not_fatal(tmp_path):
    listener = Listener()
    reg = load_registry(extra_plugins={"listener": listener})
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin,builtin:chicane", initializers="cl,gt",
                     solvers="qss")
    records = run_plan(plan, reg, ResultStore(tmp_path / "e"), run_name="e")
    assert len(listener.seen) == len(records) == 4 and all(written for _, _, written in listener.seen)
    assert {status for _, status, _ in listener.seen} == {"ok", "skipped"}
    assert any("a listener's bug" in w for w in reg.warnings)


def test_an_ok_lap_of_inf_is_recorded_as_failed_with_the_reason(tmp_path):
    from tests.conftest import VEHICLES

    car = tmp_path / "heavy.toml"  # a plausible-range override lets the absurd mass through
    car.write_text('allow_outside_range = ["chassis.mass_kg"]\n'
                   + (VEHICLES / "f1.toml").read_text().replace("mass_kg = 800.0", "mass_kg = 1e308", 1))
    reg = load_registry()
    plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl", solvers="qss",
                     vehicles=str(car))
    (rec,) = run_plan(plan, reg, ResultStore(tmp_path / "r"), run_name="r")
    assert rec.status == "failed" and rec.lap_time_s == float("inf")
    assert rec.message.startswith("lap time is inf (the solver reported ok")
