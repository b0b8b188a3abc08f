"""The ``bench`` command line."""

from __future__ import annotations

import sys
from datetime import datetime
from pathlib import Path

import click
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from racebench.errors import RacebenchError
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore
from racebench.harness.runner import AUTO_VEHICLE, TrackResolver, plan_runs, run_plan
from racebench.track import DEFAULT_STEP_M

console = Console(width=None if sys.stdout.isatty() else 160)
KINDS = ["initializers", "solvers", "tracks", "vehicles", "telemetry_sources"]


class BenchGroup(click.Group):
    """Reports racebench's own errors as one line instead of a traceback."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except RacebenchError as exc:
            click.echo(click.style("error:", fg="red", bold=True) + f" {exc}", err=True)
            sys.exit(2)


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


# ---------------------------------------------------------------------------- list
@main.command("list")
@click.argument("kind", required=False, type=click.Choice(KINDS))
def list_cmd(kind):
    """List installed plugins: initializers, solvers, tracks, vehicles or telemetry_sources (default: all)."""
    reg = load_registry()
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
            for ns, prov in reg.track_providers.items():
                if hasattr(prov, "accepts"):
                    table.add_row(f"{ns}:<path>", reg.origin[("track_providers", ns)], "any file given by path")
        else:
            table_src = getattr(reg, k)
            for name, obj in table_src.items():
                desc = escape(str(getattr(obj, "description", "")))  # plugin text, not markup
                table.add_row(escape(name), reg.origin[(k, name)], desc)
        console.print(table)
    for name, why in reg.failed.items():
        console.print(f"[red]plugin '{name}' failed to load:[/] {why}", highlight=False)


# ---------------------------------------------------------------------------- run
def _parse_options(pairs: tuple[str, ...]) -> dict[str, str]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise click.BadParameter(f"expected key=value, got {pair!r}", param_hint="--option")
        out[key.strip()] = value.strip()
    return out


@main.command()
@click.option("--init", "inits", default="all", show_default=True,
              help="Initializers (seed lines), comma-separated, or 'all'.")
@click.option("--solver", "solvers", default="qss", show_default=True, help="Solvers, comma-separated, or 'all'.")
@click.option("--track", "tracks", default="all", show_default=True,
              help="Tracks: 'tum:Monza', a bare name, a CSV path, comma-separated, or 'all'.")
@click.option("--vehicle", "vehicles", default=AUTO_VEHICLE, show_default=True,
              help="Vehicles by name or TOML path, comma-separated; 'auto' = each track's default.")
@click.option("--step", "step_m", type=float, default=DEFAULT_STEP_M, show_default=True,
              help="Arc-length step of the track grid [m] (RoboRacer tracks use ≤ 0.1 m).")
@click.option("--repeat", type=click.IntRange(1), default=1, show_default=True, help="Repetitions of each run.")
@click.option("--seed", "seed_mode", default=None, help="How a solver uses the seed (mintime: geometry|full).")
@click.option("--option", "-o", "option_pairs", multiple=True, metavar="KEY=VALUE",
              help="Solver option, repeatable (e.g. -o max_iter=500).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("results"),
              show_default=True, help="Output folder.")
@click.option("--name", "run_name", default=None, help="Run name (sub-folder of --out). Default: a timestamp.")
@click.option("--resume", is_flag=True, help="Continue a run: skip runs already done (default: latest run).")
def run(inits, solvers, tracks, vehicles, step_m, repeat, seed_mode, option_pairs, out_dir, run_name, resume):
    """Run the cross product tracks × vehicles × initializers × solvers and record every run."""
    reg = load_registry()
    for name, why in reg.failed.items():
        console.print(f"[yellow]plugin '{name}' failed to load and is left out:[/] {why}", highlight=False)
    options = _parse_options(option_pairs)
    if seed_mode:
        options["seed"] = seed_mode
    resolver = TrackResolver(reg)
    plan = plan_runs(reg, resolver, tracks=tracks, initializers=inits, solvers=solvers, vehicles=vehicles,
                     repetitions=repeat, step_m=step_m, options=options)
    run_name = run_name or (_latest_run(out_dir) if resume else None) or datetime.now().strftime("run-%Y%m%d-%H%M%S")
    store = ResultStore(out_dir / run_name)
    if not resume and store.rows():
        raise RacebenchError(f"{store.root} already holds {len(store.rows())} runs: use --resume or another --name")
    console.print(f"[bold]{len(plan.specs)} runs[/] → {store.root}")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, transient=False) as progress:
        task = progress.add_task("starting", total=len(plan.specs))

        def on_progress(spec, row):
            if row is None:
                progress.update(task, description=f"{spec.track} · {spec.initializer} → {spec.solver}")
            else:
                progress.advance(task)

        rows = run_plan(plan, reg, store, run_name=run_name, resume=resume, resolver=resolver,
                        on_progress=on_progress)
    console.print(summary_table(rows))
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "skipped", "resumed")}
    console.print(", ".join(f"{n} {s}" for s, n in counts.items() if n) + f"; results: {store.table_path}")


def _latest_run(out_dir: Path) -> str | None:
    runs = sorted((p for p in out_dir.glob("*/runs") if p.is_dir()), key=lambda p: p.stat().st_mtime)
    return runs[-1].parent.name if runs else None


def _fmt(value, fmt: str) -> str:
    return "" if value is None or value != value else format(value, fmt)


def summary_table(rows: list[dict]) -> Table:
    """One line per run; the reasons of skipped and failed runs go in the caption."""
    table = Table(title="summary", title_justify="left", caption_justify="left")
    for col, justify in [("track", "left"), ("vehicle", "left"), ("init", "left"), ("solver", "left"),
                         ("status", "left"), ("iter", "right"), ("init [s]", "right"), ("solve [s]", "right"),
                         ("lap [s]", "right")]:
        table.add_column(col, justify=justify, no_wrap=True)
    style = {"ok": "green", "failed": "red", "skipped": "yellow", "resumed": "dim"}
    notes = []
    for r in rows:
        table.add_row(
            r["track"], r["vehicle"], r["initializer"], r["solver"],
            f"[{style.get(r['status'], '')}]{r['status']}[/]", _fmt(r.get("iterations"), "d"),
            _fmt(r.get("init_time_s"), ".3f"), _fmt(r.get("solve_time_s"), ".3f"),
            _fmt(r.get("lap_time_s"), ".3f"),
        )
        if r["status"] in ("failed", "skipped") and r.get("message"):
            notes.append(escape(f"{r['status']}: {r['track']} · {r['initializer']} → {r['solver']}: {r['message']}"))
    if notes:
        table.caption = "\n".join(dict.fromkeys(notes))
    return table


# ---------------------------------------------------------------------------- report
@main.command()
@click.argument("run_dir", required=False, type=click.Path(file_okay=False, path_type=Path))
@click.option("--baseline", default="cl", show_default=True, help="Initializer the others are compared with.")
@click.option("--plots/--no-plots", default=True, show_default=True, help="Write speed and convergence PNGs.")
def report(run_dir, baseline, plots):
    """Statistics of a run: mean ± std per seed and solver, paired tests against the baseline seed.

    RUN_DIR defaults to the latest run under results/. PNGs go into RUN_DIR/plots/.
    """
    import pandas as pd

    from racebench.harness.stats import paired_tests, summarize

    run_dir = run_dir or (Path("results") / (_latest_run(Path("results")) or ""))
    store = ResultStore(run_dir)
    frame = pd.DataFrame(store.rows())
    if frame.empty:
        raise RacebenchError(f"{run_dir}: no runs recorded")
    summary = summarize(frame)
    table = Table(title=f"{run_dir}: mean ± std over ok runs", title_justify="left")
    for col in ["solver", "vehicle", "init", "ok", "failed", "skipped", "iterations", "solve [s]", "lap [s]"]:
        table.add_column(col, no_wrap=True)
    for _, r in summary.iterrows():
        def pm(metric, fmt):
            m, s = r.get(f"{metric}_mean"), r.get(f"{metric}_std")
            return "" if m is None or m != m else f"{m:{fmt}} ± {0 if s != s else s:{fmt}}"
        table.add_row(r.solver, r.vehicle, r.initializer, *(str(int(r.get(k, 0) or 0)) for k in ("ok", "failed", "skipped")),
                      pm("iterations", ".1f"), pm("solve_time_s", ".3f"), pm("lap_time_s", ".3f"))
    console.print(table)
    for metric in ("iterations", "solve_time_s", "lap_time_s"):
        tests = paired_tests(frame, metric, baseline)
        if tests.empty:
            continue
        t = Table(title=f"{metric}: paired against '{baseline}' (one pair per track)", title_justify="left")
        for col in ["solver", "init", "pairs", baseline, "init mean", "change", "p (Wilcoxon)", "p (t-test)"]:
            t.add_column(col, no_wrap=True)
        for _, r in tests.iterrows():
            t.add_row(r.solver, r.initializer, str(r.pairs), f"{r.mean_baseline:.4g}", f"{r['mean']:.4g}",
                      f"{100 * r.rel_change:+.1f} %", _fmt(r.p_wilcoxon, ".3g"), _fmt(r.p_ttest, ".3g"))
        console.print(t)
    if plots:
        written = write_run_plots(store, frame)
        console.print(f"{len(written)} plots → {run_dir / 'plots'}")


def write_run_plots(store: ResultStore, frame) -> list[Path]:
    """Per track and solver: speed profiles of every seed, and IPOPT convergence where recorded."""
    import pandas as pd

    from racebench.harness.plots import plot_convergence, plot_speed_profiles

    out = []
    ok = frame[(frame.status == "ok")]
    for (track, solver, vehicle), block in ok.groupby(["track", "solver", "vehicle"]):
        stem = f"{track}-{solver}-{vehicle}".replace(":", "-").replace("/", "_")
        profiles, histories = {}, {}
        for _, r in block.drop_duplicates("initializer").iterrows():
            line = store.line(r.run_key)
            if "vx_mps" in line:
                profiles[f"{r.initializer} ({r.lap_time_s:.3f} s)"] = (line.s_m, line.vx_mps)
            hist = r.get("history_file")
            if isinstance(hist, str):
                histories[r.initializer] = pd.read_parquet(store.root / hist)
        if profiles:
            out.append(plot_speed_profiles(profiles, store.root / "plots" / f"speed-{stem}.png",
                                           title=f"{track} · {solver} · {vehicle}"))
        if histories:
            out.append(plot_convergence(histories, store.root / "plots" / f"convergence-{stem}.png",
                                        title=f"{track} · {solver} · {vehicle}"))
    return out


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

    reg = load_registry()
    resolver = TrackResolver(reg)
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
    from racebench.plugins.tracks.tum import TUM_ARCHIVE_URL, fetch_database

    with console.status(f"fetching {source or TUM_ARCHIVE_URL}"):
        folder = fetch_database(source or TUM_ARCHIVE_URL, dest)
    n = len(list((folder / "tracks").glob("*.csv")))
    console.print(f"{n} tracks → {folder}")


# ---------------------------------------------------------------------------- dataset
from racebench.dataset.cli import dataset  # noqa: E402  (a command group of its own module)

main.add_command(dataset)

from racebench.f1nn.cli import train  # noqa: E402  (until the CLI takes commands from racebench_commands)

main.add_command(train)


if __name__ == "__main__":
    main()
