"""Planning a benchmark: names, tracks, vehicles and options resolved before the first run.

:func:`plan_runs` turns the command's arguments into a :class:`Plan`: every track loaded and
checked, every vehicle resolved (``auto`` → the track's default), every option parsed against
its plugin's schema, and the combinations a plugin declines already decided (skipped once, not
per repetition). Anything wrong is one :class:`InputError` before anything runs.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import warnings
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable

from racebench import limits
from racebench.errors import InputError, RacebenchError
from racebench.harness.plugins import Registry
from racebench.options import defaults, parse_plugin_options, split_options
from racebench.track import DEFAULT_STEP_M, MIN_GRID_POINTS, CrossoverNotice, Track
from racebench.vehicle import Vehicle, numeric_fields, parameter_hash, variant_name

AUTO_VEHICLE = "auto"


@dataclass(frozen=True)
class RunSpec:
    """What defines one run; a worker can execute it from this alone (:func:`run_one`).

    ``vehicle`` is a name or a TOML path, already resolved from ``auto``. The options are the
    *given* ones of this run's initializer and solver (``(key, value)`` pairs, typed values),
    so an option of another plugin never changes this run's key. Display-only options
    (:attr:`racebench.options.Option.display`) travel apart, in ``*_display``: they reach the
    plugin but never the key or the record.
    """

    track: str
    vehicle: str
    initializer: str
    solver: str
    repetition: int = 0
    step_m: float = DEFAULT_STEP_M
    init_options: tuple[tuple[str, Any], ...] = ()
    solver_options: tuple[tuple[str, Any], ...] = ()
    vehicle_digest: str = ""
    init_display: tuple[tuple[str, Any], ...] = ()
    solver_display: tuple[tuple[str, Any], ...] = ()

    @property
    def key(self) -> str:
        payload = json.dumps(
            [self.track, self.vehicle, self.vehicle_digest, self.initializer, self.solver,
             self.repetition, self.step_m, _scoped(self.initializer, self.init_options)
             + _scoped(self.solver, self.solver_options)], default=str,
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    @property
    def options_json(self) -> str:
        return json.dumps(dict(_scoped(self.initializer, self.init_options)
                               + _scoped(self.solver, self.solver_options)), default=str)


def _scoped(plugin: str, pairs) -> list[tuple[str, Any]]:
    return [(f"{plugin}.{k}", v) for k, v in pairs]


@dataclass
class Skip:
    """A combination a plugin declined at planning time, with the reason."""

    spec: RunSpec
    reason: str


@dataclass
class Plan:
    """The runs to do and the combinations declined, in order; ``request`` is what was asked."""

    items: list[RunSpec | Skip] = field(default_factory=list)
    request: dict[str, Any] = field(default_factory=dict)
    notices: list[str] = field(default_factory=list)

    @property
    def specs(self) -> list[RunSpec]:
        return [i for i in self.items if isinstance(i, RunSpec)]

    @property
    def skipped(self) -> list[Skip]:
        return [i for i in self.items if isinstance(i, Skip)]

    @property
    def keys(self) -> list[str]:
        return [(i.spec if isinstance(i, Skip) else i).key for i in self.items]


def split_names(value: str | Iterable[str]) -> list[str]:
    if isinstance(value, str):
        value = value.split(",")
    return [v.strip() for v in value if v.strip()]


def vehicle_digest(vehicle: Vehicle) -> str:
    return parameter_hash(vehicle)


class TrackResolver:
    """Resolves track specs (``tum:Monza``, ``monza``, ``path.csv``, ``all``) and caches loads."""

    def __init__(self, registry: Registry):
        self.registry = registry
        self._cache = registry.loaded_tracks  # shared by every resolver of one registry

    def _scan(self) -> tuple[list[str], dict[str, str]]:
        """Every ``ns:name`` on offer, and namespace → why it offers none now (with the fix)."""
        names, missing = [], {}
        for ns, provider in self.registry.track_providers.items():
            try:
                names += [f"{ns}:{n}" for n in provider.names()]
            except RacebenchError as exc:  # its data is not installed
                missing[ns] = str(exc)
        return names, missing

    def all_names(self) -> list[str]:
        return self._scan()[0]

    def unavailable(self) -> dict[str, str]:
        """Namespace → why it offers no tracks now (its data is not installed), with the fix."""
        return self._scan()[1]

    def expand(self, specs: str | Iterable[str]) -> list[str]:
        out: list[str] = []
        for spec in split_names(specs):
            out += self.all_names() if spec == "all" else [self.canonical(spec)]
        return list(dict.fromkeys(out))

    def canonical(self, spec: str) -> str:
        """``ns:Name`` for a spec; names match case-insensitively where that is unambiguous."""
        providers = self.registry.track_providers
        ns, sep, name = spec.partition(":")
        for ns_, provider in providers.items():
            accepts = getattr(provider, "accepts", None)
            if accepts is not None and accepts(name if sep and ns == ns_ else spec):
                return f"{ns_}:{name if sep and ns == ns_ else spec}"
        known, missing = self._scan()
        if sep and ns in missing:
            raise InputError(f"track '{spec}': {missing[ns]}")
        if sep and ns in providers:
            candidates = [n for n in known if n.startswith(f"{ns}:")]
            matches = [n for n in candidates if n.lower() == spec.lower()]
        else:
            candidates = known
            matches = [n for n in known if n.split(":", 1)[1].lower() == spec.lower() or n.lower() == spec.lower()]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            raise InputError(f"track name '{spec}' is ambiguous: {', '.join(matches)}")
        close = difflib.get_close_matches(spec, candidates + [n.split(':', 1)[1] for n in candidates], n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]}?" if close else ""
        hint += "".join(f"; {ns}: {why}" for ns, why in missing.items())
        raise InputError(f"unknown track '{spec}' (see 'bench list tracks'; namespaces: {', '.join(providers)}){hint}")

    def load(self, spec: str, step_m: float) -> Track:
        if (spec, step_m) not in self._cache:
            ns, _, name = spec.partition(":")
            self._cache[(spec, step_m)] = self.registry.track_providers[ns].load(name, step_m)
        return self._cache[(spec, step_m)]


def quiet_load(resolver: "TrackResolver", spec: str, step_m: float) -> Track:
    """A track for a run, without its crossover notice: the plan tells it once (:attr:`Plan.notices`
    from ``track.crossovers``), however often a run loads the track again (a worker, a re-plan after
    the expert lines were built, a warnings filter reset in between)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CrossoverNotice)
        return resolver.load(spec, step_m)


def check_grid(track: Track, step_requested_m: float) -> None:
    """Refuse a grid too coarse to represent the track (a line that cuts corners is not a run)."""
    r_min = 1.0 / max(float(abs(track.kappa_radpm).max()), 1e-9)
    limit = min(track.length_m / MIN_GRID_POINTS, r_min)
    if track.step_m > limit:
        raise InputError(
            f"--step {step_requested_m:g}: too coarse for track {track.name} ({track.length_m:.0f} m long, "
            f"tightest radius {r_min:.1f} m); use at most {limit:.3g} m"
        )


def parse_vary(pairs: Iterable[str]) -> dict[str, list[float]]:
    """``--vary FIELD=a,b,c`` or ``FIELD=lo:hi:step`` (``hi`` included when on the step) → field →
    values, in the order given; ``FIELD`` is a numeric field of the vehicle TOML, dotted as in
    the file (:func:`racebench.vehicle.numeric_fields`). A bad field, a value that is no number
    or an empty range is one error naming the argument."""
    known = numeric_fields()
    out: dict[str, list[float]] = {}
    for pair in pairs:
        field_name, eq, spec = (p.strip() for p in pair.partition("="))
        where = f"--vary {pair}"
        if not eq or not field_name or not spec:
            raise InputError(f"{where}: expected FIELD=a,b,c or FIELD=lo:hi:step (e.g. aero.drag_coeff_kgpm=0.7:0.9:0.05)")
        if field_name not in known:
            close = difflib.get_close_matches(field_name, known, n=1, cutoff=0.5)
            hint = f"; did you mean {close[0]}?" if close else "; the fields are those of the vehicle TOML (docs/vehicles.md)"
            raise InputError(f"{where}: unknown vehicle field '{field_name}'{hint}")
        if field_name in out:
            raise InputError(f"{where}: field '{field_name}' is varied twice")
        out[field_name] = _vary_values(spec, where)
    return out


def _vary_values(spec: str, where: str) -> list[float]:
    def number(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise InputError(f"{where}: '{text.strip()}' is not a number") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise InputError(f"{where}: '{text.strip()}' is not a finite number")
        return value

    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise InputError(f"{where}: a range is lo:hi:step")
        lo, hi, step = (number(p) for p in parts)
        if step <= 0 or hi < lo:
            raise InputError(f"{where}: empty range (needs lo ≤ hi and step > 0)")
        count = math.floor((hi - lo) / step + 1e-9) + 1
        limits.check_count(count, limits.MAX_RUNS, f"{where}: values", "MAX_RUNS")
        return [round(lo + i * step, 12) for i in range(count)]
    values = [number(p) for p in spec.split(",") if p.strip()]
    if not values:
        raise InputError(f"{where}: no values")
    return list(dict.fromkeys(values))


def vary_grid(vary: dict[str, list[float]] | None) -> list[dict[str, float]]:
    """Every combination of the varied fields' values (the first field slowest); [{}] for none."""
    if not vary:
        return [{}]
    return [dict(zip(vary, combo)) for combo in itertools.product(*vary.values())]


def plan_runs(registry: Registry, resolver: TrackResolver, *, tracks, initializers, solvers,
              vehicles=AUTO_VEHICLE, repetitions: int = 1, step_m: float = DEFAULT_STEP_M,
              options: dict[str, str] | None = None, vary: dict[str, list[float]] | None = None) -> Plan:
    """The cross product, everything checked: a typo or a bad value fails here, once.

    ``vary`` (``--vary``) turns each vehicle into its variants, one per combination of the
    varied fields (:func:`vary_grid`), named ``<vehicle>@field=value,...``
    (:func:`racebench.vehicle.variant_name`): the name and the parameters enter the run key."""
    if not step_m > 0:
        raise InputError(f"--step must be > 0 (got {step_m:g})")
    limits.check_count(repetitions, limits.MAX_REPEAT, "--repeat", "MAX_REPEAT")
    plan = Plan()
    init_names = _names(registry, "initializers", initializers, plan)
    solver_names = _names(registry, "solvers", solvers, plan)
    track_names = resolver.expand(tracks)
    missing = resolver.unavailable() if "all" in split_names(tracks) else {}
    plan.notices += [f"--track all leaves out {ns}: {why}" for ns, why in missing.items()]
    if not track_names:
        raise InputError("no tracks to run" + "".join(f"; {ns}: {why}" for ns, why in missing.items()))
    vehicle_specs = list(dict.fromkeys(split_names(vehicles) or [AUTO_VEHICLE]))
    sweeps = option_sweeps(options or {})
    parsed = [_parse_options(registry, init_names, solver_names, combo) for combo in sweeps]
    variants = vary_grid(vary)
    limits.check_count(len(track_names) * len(vehicle_specs) * len(variants) * len(init_names) * len(solver_names)
                       * len(parsed) * repetitions, limits.MAX_RUNS, "runs in this plan", "MAX_RUNS")
    plan.request = {"tracks": track_names, "vehicles": vehicle_specs, "initializers": init_names,
                    "solvers": solver_names, "repeat": repetitions, "step_m": step_m,
                    "options": dict(sorted((options or {}).items()))}
    if vary:
        plan.request["vary"] = vary
    loaded = {t: quiet_load(resolver, t, step_m) for t in track_names}
    for track in loaded.values():
        check_grid(track, step_m)
        plan.notices += [c.notice(track.source or track.name) for c in track.crossovers]
    vehicles_by_spec: dict[str, Vehicle] = {}
    for v in vehicle_specs + [t.vehicle for t in loaded.values()] * (AUTO_VEHICLE in vehicle_specs):
        if v != AUTO_VEHICLE and v not in vehicles_by_spec:
            vehicles_by_spec[v] = registry.vehicle(v)
    seen: set[str] = set()
    for tname, vspec, values, init, solver, (init_opts, solver_opts) in itertools.product(
            track_names, vehicle_specs, variants, init_names, solver_names, parsed):
        track = loaded[tname]
        vname = track.vehicle if vspec == AUTO_VEHICLE else vspec
        if values:
            vname = variant_name(vname, values)
            if vname not in vehicles_by_spec:
                vehicles_by_spec[vname] = registry.vehicle(vname)
        vehicle = vehicles_by_spec[vname]
        base = RunSpec(track=tname, vehicle=vname, initializer=init, solver=solver, step_m=step_m,
                       init_options=init_opts[init][0], solver_options=solver_opts[solver][0],
                       init_display=init_opts[init][1], solver_display=solver_opts[solver][1],
                       vehicle_digest=vehicle_digest(vehicle))
        if base.key in seen:  # a swept option this pair does not have
            continue
        seen.add(base.key)
        reason = skip_reason(registry, track, vehicle, init, solver)
        if reason:
            plan.items.append(Skip(base, reason))
            continue
        plan.items += [RunSpec(**{**asdict(base), "repetition": rep}) for rep in range(repetitions)]
    return plan


GRID_OPTION = "step_m"
"""A solver that declares this option collocates on its own grid (``mintime``); others use the seed's."""


def follow_step(registry: Registry, solvers, step_m: float, options: dict[str, str]) -> dict[str, str]:
    """``options`` with ``<solver>.step_m`` set to ``step_m`` for each solver of the run that has
    its own grid and was given none (``-o step_m=`` or ``-o <solver>.step_m=`` wins).

    So a given ``--step`` is the run's grid, the seed's and the solver's alike; as an option of
    its own it enters the run key, as ``-o mintime.step_m=`` does.
    """
    if GRID_OPTION in options:
        return dict(options)
    names = split_names(solvers)
    names = list(registry.solvers) if names == ["all"] else names
    out = dict(options)
    for name in names:
        plugin = registry.solvers.get(name)
        if plugin is not None and any(o.name == GRID_OPTION for o in getattr(plugin, "options", ())):
            out.setdefault(f"{name}.{GRID_OPTION}", str(step_m))
    return out


def display_keys(registry: Registry, options) -> set[str]:
    """The ``-o`` keys of ``options`` that only change what is shown (``plugin.key`` or a plain
    ``key`` of a display-only option): kept out of run keys and stored plans."""
    shown = {(n, o.name) for kind in ("initializers", "solvers") for n, p in getattr(registry, kind).items()
             for o in getattr(p, "options", ()) if o.display}
    names = {o for _, o in shown}
    return {k for k in options if k in names or tuple(k.split(".", 1)) in shown}


def option_sweeps(options: dict) -> list[dict]:
    """One options dict per combination of the swept values (a list value sweeps that key)."""
    keys = [k for k, v in options.items() if isinstance(v, (list, tuple))]
    if not keys:
        return [dict(options)]
    combos = itertools.product(*(options[k] for k in keys))
    return [{**options, **dict(zip(keys, values))} for values in combos]


def skip_reason(registry: Registry, track: Track, vehicle: Vehicle, init: str, solver: str) -> str | None:
    try:
        track.check_fits(vehicle.optimization_width_m)
    except InputError as exc:
        return str(exc)
    return (registry.initializers[init].skip_reason(track, vehicle)
            or registry.solvers[solver].skip_reason(track, vehicle, init))


def _names(registry: Registry, kind: str, value, plan: Plan) -> list[str]:
    names = split_names(value)
    if names == ["all"]:  # an initializer that needs earlier results (warm) runs only when named
        return [n for n, p in getattr(registry, kind).items() if not getattr(p, "uses_results_folder", False)]
    unique = list(dict.fromkeys(names))
    if len(unique) < len(names):
        plan.notices.append(f"{kind}: each name runs once ({', '.join(unique)})")
    for n in unique:
        registry.get(kind, n)
    return unique


def _parse_options(registry: Registry, inits: list[str], solvers: list[str], pairs: dict[str, str]):
    """Route and parse ``-o`` pairs: per plugin, the given options as sorted typed pairs, and
    apart from them its given display-only ones."""
    schemas: dict[str, list] = {}
    for kind, names in (("initializers", inits), ("solvers", solvers)):
        for n in names:
            schemas.setdefault(n, []).extend(getattr(registry.get(kind, n), "options", ()))
    routed = split_options(pairs, schemas)
    parsed = {n: parse_plugin_options(n, schemas[n], routed[n]) for n in schemas}

    def own(kind: str, name: str) -> tuple[tuple, tuple]:
        schema = getattr(registry.get(kind, name), "options", ())
        mine = {o.name.removesuffix(".*") for o in schema}
        shown = {o.name for o in schema if o.display}
        flat = []
        for k, v in parsed[name].items():
            if k in mine:
                flat += [(f"{k}.{sub}", x) for sub, x in v.items()] if isinstance(v, dict) else [(k, v)]
        return (tuple(sorted(p for p in flat if p[0] not in shown)),
                tuple(sorted(p for p in flat if p[0] in shown)))

    return ({n: own("initializers", n) for n in inits}, {n: own("solvers", n) for n in solvers})


def plugin_options(plugin, given: tuple) -> dict[str, Any]:
    """A plugin's options: its defaults, updated with the given ones (``prefix.key`` pairs of
    a pass-through option regrouped into the ``prefix`` dict)."""
    values = defaults(getattr(plugin, "options", ()))
    for key, value in given:
        prefix, dot, sub = key.partition(".")
        if dot and isinstance(values.get(prefix), dict):
            values[prefix] = {**values[prefix], sub: value}
        else:
            values[key] = value
    return values
