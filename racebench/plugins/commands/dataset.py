"""``bench dataset``: build the expert-raceline dataset from telemetry and look at it.

The options' choices come from :mod:`racebench.dataset.choices`; the pipeline (scipy, pandas) is
imported when a command runs, so ``bench --help`` does not load it.
"""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from racebench import hookimpl
from racebench.data import dataset_dir
from racebench.dataset.choices import KEEP_MODES, LOSS_CHOICES, SCALE_MODES
from racebench.dataset.files import read_dataset
from racebench.dataset.quality import STUDY_TABLE_I, TABLE_COLUMNS, markdown_table, summary_stats
from racebench.text import format_cell
from racebench.dataset.sources import resolve_source
from racebench.errors import RacebenchError
from racebench.harness.plugins import load_registry
from racebench.harness.progress import Steps
from racebench.tumdb import load_track

console = Console()


@click.group("dataset")
def dataset():
    """Build and inspect the Formula 1 expert-raceline dataset (the gt line of TUM tracks)."""


@dataset.command("build")
@click.option("--source", "source_spec", default="f1-race", show_default=True,
              help="telemetry source NAME[:LOCATION] (f1-race, tracinginsights, fastf1, csv, plugins)")
@click.option("--track", "tracks", multiple=True, default=("all",), show_default=True,
              help="TUM track name(s), or 'all' for every track the source has")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="where to write the dataset files (default: $RACEBENCH_DATASET or the user cache)")
@click.option("--driver", default=None, help="use this driver (default: best driver/stint by the rules)")
@click.option("--session", default="Race", show_default=True, help="session name for multi-session sources")
@click.option("--keep", type=click.Choice(KEEP_MODES), default="raw", show_default=True,
              help="raw: raw position fixes only; all: also interpolated points")
@click.option("--scale", type=click.Choice(SCALE_MODES), default="free", show_default=True,
              help="free: estimate the scale; fixed: use the source's units (0.1 m for FastF1)")
@click.option("--loss", type=click.Choice(LOSS_CHOICES), default="auto", show_default=True,
              help="registration loss; auto keeps the one with the smaller border residual")
@click.option("--max-laps", default=15, show_default=True, type=click.IntRange(1),
              help="most laps averaged into the expert line (those of the chosen stint closest to its pace)")
@click.option("--pace-tolerance", default=0.01, show_default=True, type=click.FloatRange(0, 1),
              help="largest relative deviation of a lap time from the stint's pace")
@click.option("--margin", "margin_m", default=0.0, show_default=True, type=click.FloatRange(0),
              help="keep the expert line this many metres inside the borders")
@click.option("--smooth", "smooth_m", default=40.0, show_default=True, type=click.FloatRange(1),
              help="smoothing cutoff (m): shorter waves of d(s) are sampling artefacts")
@click.option("--step", "step_m", default=2.0, show_default=True, type=click.FloatRange(0.1),
              help="arc-length step of the expert line's grid [m]")
@click.option("--report", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="also write the quality table as Markdown to this file")
def build_cmd(source_spec, tracks, out_dir, driver, session, keep, scale, loss, max_laps, pace_tolerance,
              margin_m, smooth_m, step_m, report):
    """Build dataset files (one per track) and print the quality table."""
    from racebench.dataset.build import BuildOptions, build_and_write
    from racebench.dataset.selection import SelectionRules

    registry = load_registry()
    source, location = resolve_source(source_spec, registry.telemetry_sources)
    names = list(tracks)
    if "all" in names:
        names = source.tracks(location)
        if not names:
            raise RacebenchError(f"source {source.name} has no tracks at {location}")
    f1 = registry.vehicles.get("f1")
    options = BuildOptions(keep=keep, scale=scale, loss=loss, step_m=step_m, margin_m=margin_m, smooth_m=smooth_m,
                           rules=SelectionRules(pace_tolerance=pace_tolerance, max_laps=max_laps),
                           driver=driver, session=session,
                           mc_width_m=f1.optimization_width_m if f1 else None)
    out = out_dir or dataset_dir()
    rows, failed = [], {}
    with Steps(console, len(names), "dataset") as steps:
        for name in names:
            steps.now(name)
            try:
                path, result = build_and_write(name, source, location, options, out,
                                               progress=lambda msg, name=name: steps.show(f"{name}: {msg}"))
                rows.append(result.quality)
                for w in result.warnings:
                    steps.print(f"[yellow]{escape(f'{name}: {w}')}[/yellow]")
                steps.print(escape(f"{name}: {len(result.selection.laps)} laps of {result.selection.driver} → {path}"))
            except RacebenchError as exc:
                failed[name] = str(exc)
                steps.print(f"[red]{escape(f'{name}: {exc}')}[/red]")
            steps.done(name)
    if rows:
        Console(width=max(console.width, 160)).print(quality_table(rows))
    if report and rows:
        report.parent.mkdir(parents=True, exist_ok=True)
        report.write_text(markdown_table(rows) + "\n")
        console.print(f"quality table → {report}")
    if failed:
        raise RacebenchError(f"{len(failed)} of {len(names)} tracks failed: {', '.join(failed)}")


TERMINAL_SKIP = ("theta_deg", "scale", "share_points_outside")
SHORT = {"laps": "laps", "residual_m": "resid", "border_residual_m": "border", "share_expert_outside": "out",
         "share_bridged": "bridged", "spread_m": "spread"}
"""Columns left out of the terminal table to fit a screen (they are in --report and the JSON)."""


def quality_table(rows: list[dict]) -> Table:
    table = Table(title="expert-line quality [m] (laps used/rejected; out = expert line beyond the borders "
                        "before fitting it in; θ, σ and more in --report and <TRACK>.json)")
    cols = [(k, h, f) for k, h, f in TABLE_COLUMNS if k not in TERMINAL_SKIP]
    for k, head, _ in cols:
        table.add_column(SHORT.get(k, head.replace(" [m]", "")), justify="left" if k in ("track", "driver", "loss") else "right",
                         no_wrap=True)
    for r in rows:
        table.add_row(*[format_cell(r.get(k), f) for k, _, f in cols])
    study = {"rmse_cl_m": STUDY_TABLE_I["cl"]["rmse_m"], "mae_cl_m": STUDY_TABLE_I["cl"]["mae_m"],
             "rmse_mc_m": STUDY_TABLE_I["mc"]["rmse_m"], "mae_mc_m": STUDY_TABLE_I["mc"]["mae_m"]}
    table.add_section()
    if len(rows) > 1:
        table.add_row(*[f"mean±std ({len(rows)})" if k == "track" else
                        ("{:.2f}±{:.2f}".format(*summary_stats(rows, k)) if k in study or k == "residual_m" else "")
                        for k, _, _ in cols])
    table.add_row(*["study Table I" if k == "track" else
                    (f"{study[k][0]:.2f}±{study[k][1]:.2f}" if k in study else "") for k, _, _ in cols])
    return table


@dataset.command("show")
@click.argument("track")
@click.option("--dir", "data_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="dataset folder (default: $RACEBENCH_DATASET or the user cache)")
@click.option("--out", "out_png", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="PNG to write (default: results/dataset-<TRACK>.png, beside bench show track's).")
def show_cmd(track, data_dir, out_png):
    """Plot a track, its registered laps and its expert line to PNG."""
    from racebench.dataset.plot import plot_dataset

    ds = read_dataset(track, data_dir)
    if ds is None:
        where = data_dir or dataset_dir()
        raise RacebenchError(f"no dataset for track '{track}' in {where}: "
                             f"run 'bench dataset build --track {track}'")
    mc = None
    try:
        t = load_track(track, float(ds.meta.get("step_m", 2.0)))
        if t.n_points == len(ds.columns["s_m"]):
            mc = t.lines.get("tum-raceline")
    except RacebenchError:
        pass
    # the dataset folder is a cache that bench reads: a figure goes where the other figures go
    path = plot_dataset(ds, out_png or Path("results") / f"dataset-{track}.png", mc)
    console.print(f"{track} → {path}")


@hookimpl
def racebench_commands():
    return [dataset]
