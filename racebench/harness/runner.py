"""The runner: the cross product tracks × vehicles × initializers × solvers × repetitions.

Each combination is a :class:`RunSpec`, keyed by a hash of what defines it. A run that a plugin
declines is recorded as skipped with the reason; a run that raises is recorded as failed with
the error, and the benchmark goes on. Rows are written as soon as each run ends.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import time
import traceback
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Callable, Iterable

from racebench.errors import InputError, RacebenchError, SkipRun
from racebench.harness.machine import code_version, machine_info
from racebench.harness.plugins import Registry
from racebench.harness.results import ResultStore
from racebench.track import DEFAULT_STEP_M, Track
from racebench.vehicle import Vehicle

AUTO_VEHICLE = "auto"


@dataclass(frozen=True)
class RunSpec:
    """What defines one run. ``vehicle`` is a name or a TOML path, already resolved from auto."""

    track: str
    vehicle: str
    initializer: str
    solver: str
    repetition: int = 0
    step_m: float = DEFAULT_STEP_M
    options: tuple[tuple[str, str], ...] = ()
    vehicle_digest: str = ""

    @property
    def key(self) -> str:
        payload = json.dumps(
            [self.track, self.vehicle, self.vehicle_digest, self.initializer, self.solver,
             self.repetition, self.step_m, list(self.options)]
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:16]


@dataclass
class Plan:
    """The runs to do, and what could not even be planned (unknown tracks etc.)."""

    specs: list[RunSpec] = field(default_factory=list)


def split_names(value: str | Iterable[str]) -> list[str]:
    if isinstance(value, str):
        value = value.split(",")
    return [v.strip() for v in value if v.strip()]


class TrackResolver:
    """Resolves track specs (``tum:Monza``, ``Monza``, ``path.csv``, ``all``) and caches loads."""

    def __init__(self, registry: Registry):
        self.registry = registry
        self._cache: dict[tuple[str, float], Track] = {}

    def all_names(self) -> list[str]:
        names = []
        for ns, provider in self.registry.track_providers.items():
            try:
                names += [f"{ns}:{n}" for n in provider.names()]
            except RacebenchError:
                continue
        return names

    def expand(self, specs: str | Iterable[str]) -> list[str]:
        out: list[str] = []
        for spec in split_names(specs):
            if spec == "all":
                out += self.all_names()
            else:
                out.append(self.canonical(spec))
        return list(dict.fromkeys(out))

    def canonical(self, spec: str) -> str:
        providers = self.registry.track_providers
        ns, sep, name = spec.partition(":")
        if sep and ns in providers:
            return spec
        for ns_, provider in providers.items():
            accepts = getattr(provider, "accepts", None)
            if accepts is not None and accepts(spec):
                return f"{ns_}:{spec}"
        matches = [n for n in self.all_names() if n.split(":", 1)[1].lower() == spec.lower()]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            raise InputError(f"track name '{spec}' is ambiguous: {', '.join(matches)}")
        raise InputError(
            f"unknown track '{spec}' (see 'bench list tracks'; namespaces: {', '.join(providers)})"
        )

    def load(self, spec: str, step_m: float) -> Track:
        if (spec, step_m) not in self._cache:
            ns, _, name = spec.partition(":")
            self._cache[(spec, step_m)] = self.registry.track_providers[ns].load(name, step_m)
        return self._cache[(spec, step_m)]


def plan_runs(registry: Registry, resolver: TrackResolver, *, tracks, initializers, solvers,
              vehicles=AUTO_VEHICLE, repetitions: int = 1, step_m: float = DEFAULT_STEP_M,
              options: dict[str, str] | None = None) -> Plan:
    """The cross product; names are checked here so a typo fails before anything runs."""
    track_names = resolver.expand(tracks)
    init_names = list(registry.initializers) if split_names(initializers) == ["all"] else split_names(initializers)
    solver_names = list(registry.solvers) if split_names(solvers) == ["all"] else split_names(solvers)
    for n in init_names:
        registry.get("initializers", n)
    for n in solver_names:
        registry.get("solvers", n)
    vehicle_specs = split_names(vehicles) or [AUTO_VEHICLE]
    digests = {}
    for v in vehicle_specs:
        if v != AUTO_VEHICLE:
            veh = registry.vehicle(v)  # validates name or file now
            digests[v] = hashlib.sha256(repr(veh).encode()).hexdigest()[:12]
    opts = tuple(sorted((options or {}).items()))
    plan = Plan()
    for track, veh, init, solver, rep in itertools.product(
        track_names, vehicle_specs, init_names, solver_names, range(repetitions)
    ):
        plan.specs.append(RunSpec(track=track, vehicle=veh, initializer=init, solver=solver,
                                  repetition=rep, step_m=step_m, options=opts,
                                  vehicle_digest=digests.get(veh, "")))
    return plan


def resolve_vehicle(spec: RunSpec, track: Track, registry: Registry) -> tuple[RunSpec, Vehicle]:
    """Replace ``auto`` with the track's default vehicle."""
    name = track.vehicle if spec.vehicle == AUTO_VEHICLE else spec.vehicle
    veh = registry.vehicle(name)
    if spec.vehicle == AUTO_VEHICLE:
        from dataclasses import replace

        spec = replace(spec, vehicle=name, vehicle_digest=hashlib.sha256(repr(veh).encode()).hexdigest()[:12])
    return spec, veh


def base_row(spec: RunSpec, run_name: str) -> dict:
    return {
        "run_key": spec.key, "run_name": run_name, "track": spec.track, "vehicle": spec.vehicle,
        "initializer": spec.initializer, "solver": spec.solver, "repetition": spec.repetition,
        "step_m": spec.step_m, "options": json.dumps(dict(spec.options)),
        "status": "", "message": "", "solver_status": "", "iterations": None,
        "init_time_s": None, "solve_time_s": None, "total_time_s": None, "lap_time_s": None,
        "code_version": code_version(), **machine_info(),
        "timestamp": datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
    }


def execute(spec: RunSpec, registry: Registry, resolver: TrackResolver, store: ResultStore,
            run_name: str, done: set[str]) -> dict:
    """Run one spec and write its row. Never raises for a plugin's failure."""
    t_start = time.perf_counter()
    row = base_row(spec, run_name)
    line = None
    history = None
    try:
        track = resolver.load(spec.track, spec.step_m)
        spec, vehicle = resolve_vehicle(spec, track, registry)
        row.update(base_row(spec, run_name))
        if spec.key in done:
            row["status"] = "resumed"
            return row
        try:
            track.check_fits(vehicle.optimization_width_m)
        except InputError as exc:
            raise SkipRun(str(exc)) from None
        init = registry.initializers[spec.initializer]
        solver = registry.solvers[spec.solver]
        reason = init.skip_reason(track, vehicle) or solver.skip_reason(track, vehicle, spec.initializer)
        if reason:
            raise SkipRun(reason)
        t0 = time.perf_counter()
        seed = init.generate(track, vehicle)
        row["init_time_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        result = solver.solve(seed, vehicle, dict(spec.options))
        row["solve_time_s"] = time.perf_counter() - t0
        row.update(status=result.status, message=result.message, solver_status=result.solver_status,
                   iterations=result.iterations)
        if result.raceline is not None and result.raceline.lap_time_s is not None:
            row["lap_time_s"] = result.raceline.lap_time_s
        for phase, seconds in result.timings_s.items():
            row[f"time_{phase}_s"] = seconds
        for name, value in result.metrics.items():
            row[f"metric_{name}"] = value
        line, history = result.raceline, result.history
    except SkipRun as exc:
        row.update(status="skipped", message=str(exc))
    except RacebenchError as exc:
        row.update(status="failed", message=str(exc))
    except Exception as exc:  # a plugin's bug: record it, go on
        row.update(status="failed", message=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=8))
    row["total_time_s"] = time.perf_counter() - t_start
    store.write_run(row, line, history)
    return row


def run_plan(plan: Plan, registry: Registry, store: ResultStore, *, run_name: str, resume: bool = False,
             resolver: TrackResolver | None = None,
             on_progress: Callable[[RunSpec, dict | None], None] | None = None) -> list[dict]:
    """Run every spec; return the rows of this invocation (resumed runs included as such)."""
    resolver = resolver or TrackResolver(registry)
    done = store.done_keys() if resume else set()
    rows: list[dict] = []
    try:
        for spec in plan.specs:
            if on_progress:
                on_progress(spec, None)
            row = execute(spec, registry, resolver, store, run_name, done)
            rows.append(row)
            if row["status"] != "resumed":
                store.consolidate()
            if on_progress:
                on_progress(spec, row)
    finally:
        store.consolidate()
    return rows
