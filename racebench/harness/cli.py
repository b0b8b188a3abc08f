"""The ``bench`` command line.

Exit codes: 0 every run ok or skipped; 1 some run failed; 2 bad input (one ``error:`` line, before
anything runs); 130 interrupted (finished runs are kept: ``--resume`` continues).
"""

from __future__ import annotations

import functools
import os
import re
import sys
import warnings
from datetime import datetime
from pathlib import Path

import click
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from racebench.errors import InputError, Notice, RacebenchError
from racebench.harness.planning import (AUTO_VEHICLE, GRID_OPTION, TrackResolver, display_keys, follow_step, parse_vary,
                                        plan_runs, split_names)
from racebench.limits import MAX_NAME_CHARS, MAX_REPEAT, NAME_CHARS, check_run_name
from racebench.harness.presets import PRESETS
from racebench.harness.progress import Steps
from racebench.harness.plugins import load_registry
from racebench.harness.records import Status
from racebench.harness.results import ResultStore
from racebench.harness.runner import run_plan, source_problems
from racebench.text import format_cell
from racebench.track import DEFAULT_STEP_M


def _cell(value, fmt: str) -> str:
    return format_cell(value, fmt, missing="")

console = Console(width=None if sys.stdout.isatty() else 160)
KINDS = ["initializers", "solvers", "tracks", "vehicles", "telemetry_sources", "commands"]
EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 1, 2, 130


@functools.cache
def registry():
    """The plugins of this process, loaded once."""
    return load_registry()


def _show_notice(message, category, filename, lineno, file=None, line=None, _default=warnings.showwarning):
    """racebench's notices as one line; other libraries' warnings as Python shows them."""
    if issubclass(category, Notice):
        console.print(f"[yellow]notice:[/] {escape(str(message))}", highlight=False)
    else:
        _default(message, category, filename, lineno, file, line)


_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")


def printable(text: str) -> str:
    """``text`` with control characters (ANSI escapes, newlines) shown as ``\\xNN``: an error
    about an input stays one line and never drives the terminal."""
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", text)


def error_exit(message: str, code: int) -> None:
    """One ``error:`` line on stderr (control characters shown escaped), then exit ``code``."""
    click.echo(click.style("error:", fg="red", bold=True) + f" {printable(message)}", err=True)
    sys.exit(code)


class BenchGroup(click.Group):
    """Adds the commands of plugins; reports racebench's own errors as one line (exit 2)."""

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(registry().commands))

    def get_command(self, ctx, name):
        return super().get_command(ctx, name) or registry().commands.get(name)

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except RacebenchError as exc:
            error_exit(str(exc), EXIT_USAGE)


@click.group(cls=BenchGroup)
@click.version_option(package_name="racebench")
def main():
    """racebench: benchmark seeds (initializers) and solvers for racing-line optimization.

    \b
    Start here:
      bench list                          what is installed (tracks, vehicles, seeds, solvers)
      bench run --init all --track all    every seed on every track with the qss solver
      bench show track builtin:hairpin    a PNG of a track with its borders and lines
    Results go to results/<run-name>/ (results.parquet: one row per run).
    """
    warnings.showwarning = _show_notice


# ---------------------------------------------------------------------------- list
@main.command("list")
@click.argument("kind", required=False, type=click.Choice(KINDS))
@click.option("--options", "with_options", is_flag=True, help="Also list each initializer's and solver's options.")
def list_cmd(kind, with_options):
    """List installed plugins: initializers, solvers, tracks, vehicles, telemetry_sources, commands."""
    reg = registry()
    for k in [kind] if kind else KINDS:
        table = Table(title=k, title_justify="left", show_lines=False)
        table.add_column("name", style="bold cyan")
        table.add_column("plugin")
        table.add_column("description")
        if k == "tracks":
            resolver = TrackResolver(reg)
            for name in resolver.all_names():
                ns = name.split(":", 1)[0]
                describe = getattr(reg.track_providers[ns], "describe", None)
                table.add_row(name, reg.origin[("track_providers", ns)],
                              escape(describe(name.split(":", 1)[1])) if describe else "")
            missing = resolver.unavailable()
            for ns in missing:
                table.add_row(f"{ns}:<name>", reg.origin[("track_providers", ns)], "[yellow]not installed[/] (see below)")
            for ns, prov in reg.track_providers.items():
                if hasattr(prov, "accepts"):
                    table.add_row(f"{ns}:<path>", reg.origin[("track_providers", ns)], "any file given by path")
        else:
            for name, obj in getattr(reg, k).items():
                desc = getattr(obj, "help", None) if k == "commands" else getattr(obj, "description", "")
                table.add_row(escape(name), reg.origin[(k, name)], escape(str(desc or "").split("\n")[0]))
        console.print(table)
        if k == "tracks":
            for ns, why in missing.items():
                console.print(f"[yellow]notice:[/] {ns}: {escape(why)}", highlight=False, soft_wrap=True)
        if with_options and k in ("initializers", "solvers"):
            for name, obj in getattr(reg, k).items():
                if getattr(obj, "options", ()):
                    console.print(options_table(name, obj.options))
    for name, why in reg.failed.items():
        console.print(f"[red]plugin '{escape(name)}' failed to load:[/] {escape(why)}", highlight=False)


@main.command("options")
@click.argument("name")
def options_cmd(name):
    """The options of an initializer or solver (``-o NAME.KEY=VALUE``)."""
    reg = registry()
    found = [obj for kind in ("initializers", "solvers") for n, obj in getattr(reg, kind).items() if n == name]
    if not found:
        reg.get("solvers" if name in reg.solvers else "initializers", name)  # raises with a suggestion
    for obj in found:
        if obj.options:
            console.print(options_table(name, obj.options))
            for option in obj.options:
                if option.profiles:
                    console.print(profiles_table(name, option.profiles))
        else:
            console.print(f"{name} takes no options")


def options_table(name: str, options) -> Table:
    table = Table(title=f"{name} options (-o {name}.KEY=VALUE)", title_justify="left")
    for col in ("key", "values", "default", "help"):
        table.add_column(col, overflow="fold")
    for o in options:
        table.add_row(o.name, o.describe(), "(auto)" if o.default is None else str(o.default), escape(o.help))
    return table


def profiles_table(name: str, profiles) -> Table:
    """A plugin's profiles: the option values each one sets, and what it is for."""
    table = Table(title=f"{name} profiles (-o {name}.profile=NAME; options given beside it win)",
                  title_justify="left")
    for col in ("profile", "sets", "help"):
        table.add_column(col, overflow="fold")
    for p in profiles:
        sets = " ".join(f"{k}={v}" for k, v in p.values) or "–"
        table.add_row(p.name, escape(sets), escape(p.help))
    return table


# ---------------------------------------------------------------------------- run
def _parse_options(pairs: tuple[str, ...]) -> dict[str, str]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise click.BadParameter(f"expected key=value, got {pair!r}", param_hint="--option")
        out[key.strip()] = value.strip()
    return out


VERBOSE_EVERY = 10
"""``--verbose``: the display option ``progress`` of every plugin of the run that has one, at
this value (a line every 10 IPOPT iterations in a log; every iteration in place on a terminal)."""

PLAN_ARGS = {"inits": "initializers", "solvers": "solvers", "tracks": "tracks", "vehicles": "vehicles",
             "step_m": "step_m", "repeat": "repeat", "seed_mode": "options", "option_pairs": "options",
             "vary_pairs": "vary"}
"""Options of ``bench run`` that define a plan (a resume must not contradict them)."""


@main.command()
@click.option("--init", "inits", default="all", show_default=True,
              help="Initializers (seed lines), comma-separated, or 'all'.")
@click.option("--solver", "solvers", default="qss", show_default=True, help="Solvers, comma-separated, or 'all'.")
@click.option("--track", "tracks", default="all", show_default=True,
              help="Tracks: 'tum:Monza', a bare name, a CSV path, comma-separated, or 'all'.")
@click.option("--vehicle", "vehicles", default=AUTO_VEHICLE, show_default=True,
              help="Vehicles by name or TOML path, comma-separated; 'auto' = each track's default.")
@click.option("--step", "step_m", type=float, default=DEFAULT_STEP_M, show_default=True,
              help="Arc-length step of the run's grid [m]: the seed's, and mintime's collocation step when given "
                   "(else mintime's own 3 m; -o mintime.step_m=X sets it apart). RoboRacer tracks use ≤ 0.1 m.")
@click.option("--repeat", type=click.IntRange(1), default=1, show_default=True,
              help=f"Repetitions of each run (at most {MAX_REPEAT}).")
@click.option("--seed", "seed_mode", default=None,
              help="How a solver uses the seed (mintime: geometry|full); a comma list runs each mode.")
@click.option("--preset", type=click.Choice(sorted(PRESETS)), default=None,
              help="A named set of the arguments above (study = the paper's benchmark, docs/results.md); "
                   "arguments given as well override it.")
@click.option("--option", "-o", "option_pairs", multiple=True, metavar="[PLUGIN.]KEY=VALUE",
              help="Plugin option, repeatable (e.g. -o mintime.max_iter=500); 'bench options NAME' lists them.")
@click.option("--vary", "vary_pairs", multiple=True, metavar="FIELD=a,b,c|lo:hi:step",
              help="Setup sweep: each vehicle becomes variants with this TOML field at each value (e.g. "
                   "aero.drag_coeff_kgpm=0.7:0.9:0.05); several --vary give the grid. With --init warm the "
                   "variants run as a chain, each from its finished neighbour (docs/seeds.md).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("results"),
              show_default=True, help="Output folder.")
@click.option("--name", "run_name", default=None,
              help=f"Run name (sub-folder of --out): {NAME_CHARS}, at most {MAX_NAME_CHARS}. Default: a timestamp.")
@click.option("--resume", is_flag=True,
              help="Finish a run folder's stored plan (default: the latest run); failed runs are retried.")
@click.option("--workers", type=click.IntRange(1), default=1, show_default=True,
              help="Worker processes on this machine (N > 1: a local dask cluster).")
@click.option("--executor", "executor_name", type=click.Choice(["auto", "sequential", "local", "dask", "slurm"]),
              default="auto", show_default=True,
              help="Where runs execute: auto = sequential, or local with --workers N > 1; dask = --scheduler; "
                   "slurm = dask-jobqueue (docs/distributed.md).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT", help="The dask scheduler of --executor dask.")
@click.option("--slurm", "slurm_pairs", multiple=True, metavar="KEY=VALUE",
              help="SLURM setting of --executor slurm: queue, account, walltime, cores, memory, processes, jobs, ...")
@click.option("--threads-per-worker", type=click.IntRange(1), default=None,
              help="BLAS/OpenMP/torch threads of each worker (default: cores / workers).")
@click.option("--retries", type=click.IntRange(0), default=1, show_default=True,
              help="Times a run is retried when its worker process dies (then it is recorded as failed).")
@click.option("--verbose", "-v", is_flag=True,
              help=f"Show the solvers' iterations as they run (-o mintime.progress={VERBOSE_EVERY}; display only).")
@click.pass_context
def run(ctx, inits, solvers, tracks, vehicles, step_m, repeat, seed_mode, preset, option_pairs, vary_pairs, out_dir,
        run_name, resume, workers, executor_name, scheduler, slurm_pairs, threads_per_worker, retries, verbose):
    """Run the cross product tracks × vehicles × initializers × solvers and record every run.

    Exit codes: 0 all ok or skipped, 1 some run failed, 2 bad input, 130 interrupted.
    """
    if preset:
        given = {p for p in PRESETS[preset] if ctx.get_parameter_source(p) == click.core.ParameterSource.COMMANDLINE}
        values = {p: v for p, v in PRESETS[preset].items() if p not in given}
        inits, solvers, tracks = values.get("inits", inits), values.get("solvers", solvers), values.get("tracks", tracks)
        vehicles, seed_mode = values.get("vehicles", vehicles), values.get("seed_mode", seed_mode)
        workers = values.get("workers", workers) if executor_name in ("auto", "local") else workers
    reg = registry()
    preset_options = {}
    if preset:  # the preset's seed modes and options only where a chosen plugin has them
        chosen = [n for kind, names in (("solvers", solvers), ("initializers", inits))
                  for n in (list(getattr(reg, kind)) if names == "all" else split_names(names))]
        preset_options = {k: v for k, v in PRESETS[preset].get("options", {}).items() if k.split(".")[0] in chosen}
        if seed_mode == PRESETS[preset].get("seed_mode") and not any(
                o.name == "seed" for n in chosen if n in reg.solvers for o in getattr(reg.solvers[n], "options", ())):
            seed_mode = None
    for name, why in reg.failed.items():
        console.print(f"[yellow]plugin '{escape(name)}' failed to load and is left out:[/] {escape(why)}", highlight=False)
    step_given = ctx.get_parameter_source("step_m") == click.core.ParameterSource.COMMANDLINE
    if step_given:  # a given --step overrides the preset's solver grid as well
        preset_options = {k: v for k, v in preset_options.items() if k.rpartition(".")[2] != GRID_OPTION}
    options = {**preset_options, **_parse_options(option_pairs)}
    if step_given:  # --step is the run's grid: a solver with a grid of its own follows it
        options = follow_step(reg, solvers, step_m, options)
    args = dict(inits=inits, solvers=solvers, tracks=tracks, vehicles=vehicles, step_m=step_m, repeat=repeat,
                options=options, vary=parse_vary(vary_pairs))
    if seed_mode:
        modes = split_names(seed_mode)
        args["options"]["seed"] = modes if len(modes) > 1 else modes[0]
    if run_name is not None:
        check_run_name(run_name)
    if scheduler is not None:
        from racebench.harness.executors import check_scheduler_address

        check_scheduler_address(scheduler)
    if resume and run_name is None:
        run_name = _latest_run(out_dir)
        if run_name is None:
            raise InputError(f"--resume: {out_dir} holds no run to resume (no <name>/runs folder in it)")
    run_name = run_name or datetime.now().strftime("run-%Y%m%d-%H%M%S")
    store = ResultStore(out_dir / run_name)
    stored = store.read_plan() if resume else None
    if resume and stored is None and not store.rows():
        raise InputError(f"--resume: {store.root} holds no run to resume (no plan.json and no runs)")
    if resume and stored is not None:
        given = [p for p in PLAN_ARGS if ctx.get_parameter_source(p) == click.core.ParameterSource.COMMANDLINE]
        args = _resume_args(stored, args, given, store.root, display_keys(reg, args["options"]))
    if verbose:
        args["options"] = {**_verbose_options(reg, args["solvers"], args["inits"]), **args["options"]}
    resolver = TrackResolver(reg)

    def make_plan():
        return plan_runs(reg, resolver, tracks=args["tracks"], initializers=args["inits"], solvers=args["solvers"],
                         vehicles=args["vehicles"], repetitions=args["repeat"], step_m=args["step_m"],
                         options=args["options"], vary=args.get("vary") or None)

    plan = make_plan()  # every input checked before anything is prepared or run
    changed = reg.pm.hook.racebench_before_runs(tracks=plan.request["tracks"], registry=reg, console=console,
                                                initializers=plan.request["initializers"])
    if any(changed):  # a plugin prepared data the tracks carry (expert lines): load them again
        reg.loaded_tracks.clear()
        plan = make_plan()
    problems = source_problems(plan, reg, store.root)
    if problems:  # a warm start with nothing to start from: one line, before any run
        raise InputError(problems[0] + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""))
    for notice in plan.notices:
        console.print(f"[yellow]notice:[/] {escape(notice)}", highlight=False)
    from racebench.harness.executors import ExecutorStopped

    executor = make_executor(executor_name, reg, workers=workers, scheduler=scheduler, retries=retries,
                             slurm=_parse_options(slurm_pairs), threads_per_worker=threads_per_worker)
    with store.lock():
        if not resume and store.rows():
            raise RacebenchError(f"{store.root} already holds {len(store.rows())} runs: use --resume or another --name")
        if stored is None:
            shown = display_keys(reg, args["options"])  # what is shown is no part of the plan
            command = {**args, "options": {k: v for k, v in args["options"].items() if k not in shown}}
            store.write_plan({"command": command, "keys": plan.keys})
        console.print(f"[bold]{len(plan.items)} runs[/] → {store.root}"
                      + (f" on {executor.workers} {executor.name} workers" if executor.workers > 1 else ""))
        records = []
        try:
            with Steps(console, len(plan.items), "starting") as steps:
                records = run_plan(
                    plan, reg, store, run_name=run_name, resume=resume, executor=executor,
                    on_start=lambda spec: steps.now(_what(spec) if executor.workers == 1
                                                    else f"{executor.workers} workers"),
                    on_done=lambda rec: steps.done(f"{_what(rec)}: {rec.shown_status}", seconds=rec.total_time_s or 0.0),
                )
        except KeyboardInterrupt:
            done = len(store.done_keys())
            console.print(f"[yellow]interrupted:[/] {done} of {len(plan.items)} runs are done and kept in {store.root}; "
                          f"continue with: bench run --resume --out {out_dir} --name {run_name}")
            sys.exit(EXIT_INTERRUPTED)
        except ExecutorStopped as exc:  # no worker left, or the cluster did not start: one line, exit 1
            done = len(store.done_keys())
            error_exit(f"{exc}; {done} of {len(plan.items)} runs are done and kept in {store.root}; "
                       f"continue with: bench run --resume --out {out_dir} --name {run_name}", EXIT_FAILED)
    for warning in reg.warnings:
        console.print(f"[yellow]warning:[/] {escape(warning)}", highlight=False)
    console.print(summary_table(records))
    counts = {s: sum(r.shown_status == s for r in records) for s in ("ok", "failed", "skipped", "resumed")}
    console.print(", ".join(f"{n} {s}" for s, n in counts.items() if n) + f"; results: {store.table_path}")
    if any(r.status == Status.FAILED for r in records):
        sys.exit(EXIT_FAILED)


def _what(run) -> str:
    """A run (spec or record) in a few words: track · seed → solver."""
    return f"{run.track} · {run.initializer} → {run.solver}"


def make_executor(name: str, registry, *, workers: int = 1, scheduler: str | None = None, retries: int = 1,
                  slurm: dict | None = None, threads_per_worker: int | None = None):
    """The executor the command line asks for (see racebench.harness.executors)."""
    from racebench.harness import executors

    if name == "auto":
        name = "local" if workers > 1 else "sequential"
    if name != "dask" and scheduler:
        raise InputError("--scheduler goes with --executor dask")
    if name != "slurm" and slurm:
        raise InputError("--slurm goes with --executor slurm")
    threads = threads_per_worker or max(1, (os.cpu_count() or 1) // workers)
    if name == "sequential":
        if workers > 1:
            raise InputError("--executor sequential runs one worker: leave out --workers")
        return executors.SequentialExecutor(registry)
    if name == "local":
        return executors.local_dask(workers, threads, retries)
    if name == "dask":
        if not scheduler:
            raise InputError("--executor dask needs --scheduler tcp://HOST:PORT")
        return executors.remote_dask(scheduler, threads_per_worker or 1)
    return executors.slurm_dask(slurm or {}, threads_per_worker or 1)


def _verbose_options(registry, solvers, inits) -> dict[str, str]:
    """``--verbose``: ``<plugin>.progress`` for each plugin of the run with that display option."""
    out = {}
    for kind, names in (("solvers", solvers), ("initializers", inits)):
        names = list(getattr(registry, kind)) if split_names(names) == ["all"] else split_names(names)
        for n in names:
            plugin = getattr(registry, kind).get(n)
            if any(o.name == "progress" and o.display for o in getattr(plugin, "options", ())):
                out[f"{n}.progress"] = str(VERBOSE_EVERY)
    return out


def _resume_args(stored: dict, args: dict, given: list[str], root: Path, shown: set[str] = frozenset()) -> dict:
    """The stored plan's arguments; a given argument that contradicts it is refused. Given
    display-only options (``shown``) are no part of a plan: they are kept, never compared."""
    plan = dict(stored["command"])
    for param in given:
        key = {"option_pairs": "options", "seed_mode": "options", "vary_pairs": "vary"}.get(param, param)
        mine, theirs = args[key], plan.get(key)
        if key == "options":
            mine = {k: str(v) for k, v in mine.items() if k not in shown}
            theirs = {k: str(v) for k, v in (theirs or {}).items()}
            if not mine and param == "option_pairs":  # only display options given: no plan restated
                continue
        if mine != theirs:
            raise InputError(f"--resume: {root} holds the plan {key}={theirs!r}, not {mine!r} "
                             f"(leave the argument out to finish the stored plan, or use another --name)")
    plan["options"] = {**plan.get("options", {}), **{k: v for k, v in args["options"].items() if k in shown}}
    return plan


def _latest_run(out_dir: Path) -> str | None:
    runs = sorted((p for p in out_dir.glob("*/runs") if p.is_dir()), key=lambda p: p.stat().st_mtime)
    return runs[-1].parent.name if runs else None


def grid_cell(rec) -> str:
    """The grids of a run [m]: the seed's, then the solver's where it has its own (``2→6``)."""
    seed_m, solver_m = rec.step_m, rec.metrics.get(GRID_OPTION)
    if solver_m is None or abs(solver_m - seed_m) <= 1e-6 * seed_m:
        return f"{seed_m:.3g}"
    return f"{seed_m:.3g}→{solver_m:.3g}"


def summary_table(records) -> Table:
    """One line per run, with the grids it used; the reasons of skipped and failed runs go in the caption."""
    table = Table(title="summary", title_justify="left", caption_justify="left")
    for col, justify in [("track", "left"), ("vehicle", "left"), ("init", "left"), ("solver", "left"),
                         ("rep", "right"), ("grid [m]", "right"), ("status", "left"), ("iter", "right"),
                         ("init [s]", "right"),
                         ("solve [s]", "right"), ("lap [s]", "right")]:
        table.add_column(col, justify=justify, no_wrap=True)
    style = {"ok": "green", "failed": "red", "skipped": "yellow", "resumed": "dim"}
    notes = []
    for r in records:
        status = r.shown_status
        table.add_row(
            r.track, r.vehicle, r.initializer, r.solver, str(r.repetition), grid_cell(r),
            f"[{style.get(status, '')}]{status}[/]", _cell(r.iterations, "d"),
            _cell(r.init_time_s, ".3f"), _cell(r.solve_time_s, ".3f"), _cell(r.lap_time_s, ".3f"),
        )
        if r.status in (Status.FAILED, Status.SKIPPED) and r.message:
            notes.append(escape(f"{r.status}: {r.track} · {r.initializer} → {r.solver}: {r.message}"))
    if notes:
        table.caption = "\n".join(dict.fromkeys(notes))
    return table


# ---------------------------------------------------------------------------- report
@main.command()
@click.argument("run_dir", required=False, type=click.Path(file_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Report folder (default: RUN_DIR/report/).")
@click.option("--baseline", default="cl", show_default=True,
              help="Initializer the others are compared with (its geometry seed is the reference row).")
@click.option("--pack", "pack_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Also write a slim copy of what the report reads (rows, histories, line columns) to this folder.")
@click.option("--pack-solutions", is_flag=True,
              help="With --pack: also copy the stored solver states (lines/*.solution.npz) that --init warm starts from.")
@click.option("--plots/--no-plots", default=True, show_default=True,
              help="Write the PNGs (convergence, box plots, lines with speed, speed profiles).")
def report(run_dir, out_dir, baseline, plots, pack_dir, pack_solutions):
    """The study's tables from a run's stored results: Table II (iterations, times, lap time, success,
    worst case, paired tests against CL and MC), Table I (seed lines against the expert line), PNGs,
    report.md and tables.tex. Nothing is solved again; the same files give the same report.

    RUN_DIR defaults to the latest run under results/; the report goes to RUN_DIR/report/.
    """
    from racebench.harness.report import build_report, pack, rich_tables, write_report

    run_dir = run_dir or (Path("results") / (_latest_run(Path("results")) or ""))
    rows = ResultStore(run_dir).rows()
    if not rows:
        raise RacebenchError(f"{run_dir}: no runs recorded")
    counts = {}
    for r in rows:
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    if not counts.get("ok", 0):
        console.print(f"{run_dir}: " + ", ".join(f"{n} {s}" for s, n in counts.items())
                      + "; no ok runs, so nothing to compare")
        return
    with console.status("reading the run and drawing the figures" if plots else "reading the run"):
        rep = build_report(run_dir, out_dir, baseline=baseline, plots=plots)
    for warning in rep.warnings:
        console.print(f"[yellow]warning:[/] {escape(warning)}", highlight=False)
    for table in rich_tables(rep):
        console.print(table)
    written = write_report(rep)
    console.print(f"report → {written[0]}, {written[1].name}" + (f"; {len(rep.plots)} plots → {rep.out / 'plots'}"
                                                                 if rep.plots else ""))
    if pack_dir is not None:
        size = pack(run_dir, pack_dir, solutions=pack_solutions)
        console.print(f"packed → {pack_dir} ({size / 1e6:.1f} MB): bench report {pack_dir} gives the same tables")


# ---------------------------------------------------------------------------- show
@main.group()
def show():
    """Plot things to PNG."""


@show.command("track")
@click.argument("name")
@click.option("--step", "step_m", type=float, default=DEFAULT_STEP_M, show_default=True, help="Grid step [m].")
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="PNG file (default: results/track-<name>.png).")
def show_track(name, step_m, out_path):
    """A track with its borders, reference line and the lines that come with it."""
    from racebench.harness.plots import plot_track

    resolver = TrackResolver(registry())
    spec = resolver.canonical(name)
    track = resolver.load(spec, step_m)
    out_path = out_path or Path("results") / f"track-{spec.replace(':', '-').replace('/', '_')}.png"
    plot_track(track, out_path)
    console.print(f"{track!r}: lines {', '.join(track.lines) or 'none'} → {out_path}")


# ---------------------------------------------------------------------------- tracks
@main.group()
def tracks():
    """Manage track data."""


@tracks.command("fetch")
@click.argument("database", type=click.Choice(["tum"]))
@click.option("--source", default=None, help="URL or local path of the database zip archive.")
@click.option("--dest", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Target folder (default: the user cache, where the tum plugin looks).")
def tracks_fetch(database, source, dest):
    """Download the TUM racetrack database (from its public GitHub repository)."""
    from racebench.tumdb import TUM_ARCHIVE_URL, fetch_database

    with console.status(f"fetching {source or TUM_ARCHIVE_URL}"):
        folder = fetch_database(source or TUM_ARCHIVE_URL, dest)
    n = len(list((folder / "tracks").glob("*.csv")))
    console.print(f"{n} tracks → {folder}")


if __name__ == "__main__":
    main()
