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
    line = seed = history = None
    try:
        track = quiet_load(TrackResolver(registry), spec.track, spec.step_m)
        rec.step_m = track.step_m
        vehicle = registry.vehicle(spec.vehicle)
        init = registry.initializers[spec.initializer]
        solver = registry.solvers[spec.solver]
        t0 = time.perf_counter()
        seed = init.generate(track, vehicle, plugin_options(init, spec.init_options + spec.init_display))
        rec.init_time_s = time.perf_counter() - t0
        rec.seed_info = dict(getattr(seed, "info", {}) or {})
        t0 = time.perf_counter()
        result = solver.solve(seed, vehicle, plugin_options(solver, spec.solver_options + spec.solver_display))
        rec.solve_time_s = time.perf_counter() - t0
        rec.status, rec.message = Status(result.status), result.message
        rec.solver_status, rec.iterations = result.solver_status, result.iterations
        if result.raceline is not None and result.raceline.lap_time_s is not None:
            rec.lap_time_s = result.raceline.lap_time_s
        rec.timings_s, rec.metrics = dict(result.timings_s), dict(result.metrics)
        line, history = result.raceline, result.history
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
    store.write_run(rec, line, history, seed)
    store.release(spec.key)
    return rec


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
        for rec in executor.map(job, longest_first(todo, registry), on_start=on_start,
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
