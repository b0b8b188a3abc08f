"""Running a plan: :func:`run_one` executes one :class:`RunSpec`, :func:`run_plan` a whole plan.

``run_one`` needs nothing but the spec and the run folder: in a worker process it rebuilds the
registry and loads the track itself (both cached per process), so an executor can send it
anywhere (:mod:`racebench.harness.executors`). A run that a plugin declines is recorded as
skipped with the reason; a run that raises is recorded as failed with the error, and the
benchmark goes on. Each run's files are written as soon as it ends; the table once per batch.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
import traceback
import uuid
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from racebench.errors import RacebenchError, SkipRun
from racebench.harness.executors import Executor, SequentialExecutor
from racebench.harness.machine import code_version, machine_info
from racebench.harness.planning import Plan, RunSpec, Skip, TrackResolver, plugin_options, quiet_load
from racebench.harness.plugins import Registry, load_registry
from racebench.harness.records import RunRecord, Status
from racebench.harness.results import ResultStore
from racebench.types import RESULTS_FOLDER, InitialGuess, seed_line
from racebench.vehicle import split_variant


@functools.cache
def _process_registry() -> Registry:
    return load_registry()



def new_record(spec: RunSpec, run_name: str, status: Status = Status.FAILED, message: str = "") -> RunRecord:
    return RunRecord(
        run_key=spec.key, run_name=run_name, track=spec.track, vehicle=spec.vehicle,
        initializer=spec.initializer, solver=spec.solver, repetition=spec.repetition,
        step_m=spec.step_m, step_requested_m=spec.step_m, options=spec.options_json,
        solver_options=_json_pairs(spec.solver_options), status=status, message=message,
        code_version=code_version(), machine=dict(machine_info()),
        timestamp=datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
    )


def run_one(spec: RunSpec, store_root: str | Path, run_name: str, registry: Registry | None = None,
            context: dict[str, str] | None = None) -> RunRecord:
    """Execute one run and write its files; never raises for a plugin's failure.

    ``context`` (executor, workers, threads per worker) goes into the row beside the machine
    and its load at the start, so timings say under which conditions they were taken.
    """
    registry = registry or _process_registry()
    store = ResultStore(store_root)
    batch = (context or {}).get("batch")
    done = store.record(spec.key)
    if batch and done is not None and done.machine.get("batch") == batch:
        return done  # an executor re-sent a run this invocation already did (its result got lost)
    store.claim(spec.key)
    t_start = time.perf_counter()
    rec = new_record(spec, run_name)
    rec.machine.update({**(context or {}), "load_1min_start": f"{os.getloadavg()[0]:.2f}"})
    line = seed = history = solution = None
    try:
        track = quiet_load(TrackResolver(registry), spec.track, spec.step_m)
        rec.step_m = track.step_m
        vehicle = registry.vehicle(spec.vehicle)
        init = registry.initializers[spec.initializer]
        solver = registry.solvers[spec.solver]
        t0 = time.perf_counter()
        guess = init.generate(track, vehicle, initializer_options(init, spec, store.root))
        rec.init_time_s = time.perf_counter() - t0
        seed = seed_line(guess)
        rec.seed_info = dict(getattr(seed, "info", {}) or {})
        t0 = time.perf_counter()
        given = guess if isinstance(guess, InitialGuess) and getattr(solver, "takes_initial_guess", False) else seed
        result = solver.solve(given, vehicle, plugin_options(solver, spec.solver_options + spec.solver_display))
        rec.solve_time_s = time.perf_counter() - t0
        rec.status, rec.message = Status(result.status), result.message
        rec.solver_status, rec.iterations = result.solver_status, result.iterations
        if result.raceline is not None and result.raceline.lap_time_s is not None:
            rec.lap_time_s = result.raceline.lap_time_s
        rec.timings_s, rec.metrics = dict(result.timings_s), dict(result.metrics)
        line, history = result.raceline, result.history
        solution = getattr(result, "solution", None)
        _refuse_nonfinite_lap(rec)
    except SkipRun as exc:
        rec.status, rec.message = Status.SKIPPED, str(exc)
    except RacebenchError as exc:
        rec.status, rec.message = Status.FAILED, str(exc)
    except Exception as exc:  # a plugin's bug: record it, go on
        rec.status, rec.message = Status.FAILED, f"{type(exc).__name__}: {exc}"
        rec.traceback = traceback.format_exc(limit=8)
    except BaseException:  # Ctrl-C: the run is not done, and nobody is doing it any more
        store.release(spec.key)
        raise
    rec.total_time_s = time.perf_counter() - t_start
    store.write_run(rec, line, history, seed, solution=solution if rec.status == Status.OK else None)
    store.release(spec.key)
    return rec


def initializer_options(init, spec: RunSpec, store_root: Path) -> dict:
    """The initializer's options; one that reads earlier results (``uses_results_folder``) also
    gets the run's folder under the reserved key :data:`racebench.types.RESULTS_FOLDER`."""
    values = plugin_options(init, spec.init_options + spec.init_display)
    if getattr(init, "uses_results_folder", False):
        values[RESULTS_FOLDER] = str(store_root)
    return values


def _refuse_nonfinite_lap(rec: RunRecord) -> None:
    """A lap time of inf or NaN is no result: an ``ok`` run with one is recorded as failed."""
    if rec.status == Status.OK and rec.lap_time_s is not None and not math.isfinite(rec.lap_time_s):
        rec.status = Status.FAILED
        rec.message = (f"lap time is {rec.lap_time_s} (the solver reported ok; check the vehicle's parameters)"
                       + (f"; {rec.message}" if rec.message else ""))


def run_plan(plan: Plan, registry: Registry, store: ResultStore, *, run_name: str, resume: bool = False,
             executor: Executor | None = None,
             on_start: Callable[[RunSpec], None] | None = None,
             on_done: Callable[[RunRecord], None] | None = None) -> list[RunRecord]:
    """Run every spec of the plan; return its records in plan order (resumed ones marked)."""
    executor = executor or SequentialExecutor(registry)
    done = store.done_keys() if resume else set()
    stored = {r.run_key: r for r in store.records()} if done else {}
    records: dict[str, RunRecord] = {}

    def finish(rec: RunRecord) -> None:
        records[rec.run_key] = rec
        if not rec.resumed:
            _announce(registry, rec, store.root)
        if on_done:
            on_done(rec)

    try:
        todo = []
        for item in plan.items:
            spec = item.spec if isinstance(item, Skip) else item
            if spec.key in done:
                stored[spec.key].resumed = True
                finish(stored[spec.key])
            elif isinstance(item, Skip):
                finish(store.write_run(new_record(spec, run_name, Status.SKIPPED, item.reason)))
            else:
                todo.append(spec)
        context = {"batch": uuid.uuid4().hex[:12], "executor": executor.name, "workers": str(executor.workers),
                   "threads_per_worker": str(getattr(executor, "threads_per_worker", 0) or "")}
        job = functools.partial(run_one, store_root=str(store.root), run_name=run_name, context=context)
        for wave in waves(todo, registry):
            for rec in executor.map(job, wave, on_start=on_start,
                                    on_lost=functools.partial(_lost_record, store, run_name, context["batch"])):
                finish(rec)
    finally:
        store.consolidate()
    return [records[k] for k in plan.keys if k in records]


SOLVER_COST = {"mintime": 100.0, "mincurv": 3.0}
"""Relative cost per grid point of a solver's run (others: 1), for longest-first ordering."""


def longest_first(specs: list[RunSpec], registry: Registry) -> list[RunSpec]:
    """Expensive runs first (minimum-time solves on long tracks), so a batch does not end on
    one straggler; ties keep the plan order."""
    def cost(spec: RunSpec) -> float:
        track = registry.loaded_tracks.get((spec.track, spec.step_m))
        points = track.n_points if track is not None else 1
        return SOLVER_COST.get(spec.solver, 1.0) * points
    return sorted(specs, key=cost, reverse=True)


def reads_results(spec: RunSpec, registry: Registry) -> bool:
    """Whether the run's initializer starts from earlier results (``uses_results_folder``: ``warm``)."""
    return bool(getattr(registry.initializers.get(spec.initializer), "uses_results_folder", False))


def chain_key(spec: RunSpec) -> tuple:
    """What the runs of one chain share: everything but the variant of the vehicle (the points of
    a ``--vary`` sweep of one base vehicle)."""
    return (spec.track, split_variant(spec.vehicle)[0], spec.initializer, spec.solver, spec.repetition, spec.step_m,
            spec.init_options, spec.solver_options)


def waves(specs: list[RunSpec], registry: Registry) -> list[list[RunSpec]]:
    """The runs in the order their seeds need: first every run that reads no earlier results
    (longest first), then the runs that do, as chains: the i-th wave holds the i-th run of each
    chain (:func:`chain_key`, the plan's order: a sweep's variants in order), so each starts
    after its neighbour has stored its solution and parallel workers each take a chain."""
    first = [s for s in specs if not reads_results(s, registry)]
    chains: dict[tuple, list[RunSpec]] = {}
    for spec in specs:
        if reads_results(spec, registry):
            chains.setdefault(chain_key(spec), []).append(spec)
    depth = max((len(c) for c in chains.values()), default=0)
    later = [[c[i] for c in chains.values() if i < len(c)] for i in range(depth)]
    return [w for w in [longest_first(first, registry)] + later if w]


def source_problems(plan: Plan, registry: Registry, store_root: Path) -> list[str]:
    """Why runs of the plan would find no source to start from (initializers with
    ``source_problem``, as ``warm``), checked before any run; one line each, no repeats."""
    makes = {s.track for s in plan.specs if s.solver == "mintime" and not reads_results(s, registry)}
    out: list[str] = []
    for spec in plan.specs:
        init = registry.initializers[spec.initializer]
        check = getattr(init, "source_problem", None)
        if check is None:
            continue
        problem = check(spec.track, initializer_options(init, spec, store_root), spec.track in makes)
        if problem and problem not in out:
            out.append(problem)
    return out


def _lost_record(store: ResultStore, run_name: str, batch: str, spec: RunSpec, reason: str) -> RunRecord:
    """A run whose worker died: its record if the run had finished (only the result was lost),
    else failed with the reason (never a half-written file)."""
    done = store.record(spec.key)
    if done is not None and done.machine.get("batch") == batch:
        return done
    store.release(spec.key)
    return store.write_run(new_record(spec, run_name, Status.FAILED, reason))


def _announce(registry: Registry, rec: RunRecord, root: Path) -> None:
    """The run-finished hook; a plugin's error there is reported, never fatal."""
    hook = getattr(registry.pm, "hook", None) if registry.pm is not None else None
    if hook is None:
        return
    try:
        hook.racebench_run_finished(record=rec, store_root=root)
    except Exception as exc:  # a listener must not stop the benchmark
        registry.warnings.append(f"racebench_run_finished raised {type(exc).__name__}: {exc}")


def _json_pairs(pairs) -> str:
    return json.dumps(dict(pairs), default=str)
