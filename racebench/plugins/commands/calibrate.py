"""``bench calibrate``: fit vehicle parameters to real lap times or a speed trace, write a TOML.

A thin adapter over :mod:`racebench.calibration`: parses the request, shows a progress bar over
the least-squares evaluations, prints predicted against real laps (fitted and held-out circuits)
and writes the calibrated vehicle with its fit record in comments.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import click
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from racebench import hookimpl
from racebench.calibration.envelope import envelope_notes, grip_warning, lap_grip_bands
from racebench.calibration.fit import RACE_TO_QUALIFYING, calibrate
from racebench.calibration.params import check_specs, lookup, parse_fit, set_values
from racebench.calibration.targets import (fastest_covering_laps, race_lap_time_s, race_target, race_tracks,
                                           testing_laps, trace_target)
from racebench.calibration.writer import check_vehicle, write_calibrated
from racebench.errors import InputError
from racebench.harness.plugins import load_registry
from racebench.harness.progress import Steps

console = Console()


def _names(values: tuple[str, ...]) -> list[str]:
    out = [n.strip() for v in values for n in v.split(",") if n.strip()]
    return [n.removeprefix("tum:") for n in out]


def _fixed(texts: tuple[str, ...]):
    """``--set NAME=VALUE`` → (parameters, values), applied before the fit."""
    params, values = [], []
    for text in texts:
        name, eq, value = text.partition("=")
        if not eq:
            raise InputError(f"--set {text}: write NAME=VALUE (for example eps=-0.05)")
        param = lookup(name.strip())
        try:
            values.append(float(value))
        except ValueError:
            raise InputError(f"--set {text}: value of '{name.strip()}' must be a number") from None
        params.append(param)
    return params, values


def _check_bounds(specs, vehicle) -> None:
    """Each ``--fit`` bound gives a vehicle the loader accepts (a fit may end on a bound), checked
    before any line is computed."""
    for s in specs:
        for label, x in (("lower", s.low), ("upper", s.high)):
            check_vehicle(s.parameter.set(vehicle, x), f"--fit {s.name}={s.low:g}:{s.high:g} at the {label} bound")


@click.command("calibrate")
@click.option("--vehicle", "vehicle_spec", default="f1", show_default=True, help="vehicle name or TOML path to start from")
@click.option("--fit", "fits", multiple=True, required=True,
              help="parameter to fit with bounds, NAME=LOW:HIGH, repeatable (mu, cl_m2, cl_front_m2, cl_rear_m2, "
                   "cd_m2, power_kw, mass_kg, fz0_n, eps)")
@click.option("--set", "sets", multiple=True, help="fix a parameter before fitting, NAME=VALUE, repeatable")
@click.option("--track", "tracks", multiple=True, default=("all",), show_default=True,
              help="circuits to fit on (comma-separated, or 'all' race circuits)")
@click.option("--hold-out", "held", multiple=True, help="circuits left out of the fit, predicted afterwards")
@click.option("--target", type=click.Choice(["laps", "trace"]), default="laps", show_default=True,
              help="laps: 2025 race lap times; trace: the 2026 Sakhir testing speed trace")
@click.option("--factor", default=RACE_TO_QUALIFYING, show_default=True, type=click.FloatRange(0.5, 1.0),
              help="race-to-qualifying factor: model lap fitted to FACTOR x fastest race lap (laps target)")
@click.option("--prior", default=0.0, show_default=True, type=click.FloatRange(0),
              help="weak prior toward the start values (fraction of the bound range; 0 = off)")
@click.option("--loss", type=click.Choice(["linear", "soft_l1"]), default="linear", show_default=True,
              help="least-squares loss; soft_l1 counts residuals beyond 2 % linearly (robust to one odd circuit)")
@click.option("--step", "step_m", default=2.0, show_default=True, type=click.FloatRange(0.5, 10),
              help="arc-length step of the circuits' grid in the fit [m] (finer: slower, closer to the real line)")
@click.option("--max-evals", default=200, show_default=True, type=click.IntRange(5),
              help="most evaluations of the fit's residuals (each: a qss lap on every fitted circuit)")
@click.option("--name", default=None, help="name of the calibrated vehicle (default: the start vehicle's)")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="TOML file to write")
def calibrate_cmd(vehicle_spec, fits, sets, tracks, held, target, factor, prior, loss, step_m, max_evals, name, out_path):
    """Fit vehicle parameters to real telemetry (qss-type speed profile in the loop)."""
    vehicle = load_registry().vehicle(vehicle_spec)
    specs = [parse_fit(f) for f in fits]
    check_specs(specs, vehicle)
    fixed, values = _fixed(sets)
    vehicle = set_values(vehicle, fixed, values)
    if sets:
        check_vehicle(vehicle, f"--set {' '.join(sets)}")
    _check_bounds(specs, vehicle)
    held_names = _names(held)
    names = _names(tracks)
    if target == "trace":
        names = ["Sakhir"] if names == ["all"] else names
        make = lambda t: trace_target(t, vehicle.optimization_width_m, step_m)  # noqa: E731
    else:
        names = [t for t in race_tracks() if t not in held_names] if names == ["all"] else names
        make = lambda t: race_target(t, vehicle.optimization_width_m, step_m)  # noqa: E731
    both = sorted(set(names) & set(held_names))
    if both:
        raise InputError(f"--hold-out {','.join(both)}: also in --track (a held-out circuit is not fitted on)")
    for t in names + held_names:  # every request error before any work, as one line
        if target == "trace":
            if t != "Sakhir":
                trace_target(t, vehicle.optimization_width_m, step_m)
        else:
            race_lap_time_s(t)
    targets, held_targets = [], []
    with Steps(console, len(names) + len(held_names), "lines") as steps:
        for t in names + held_names:
            steps.now(f"line {t}")
            (targets if t in names else held_targets).append(make(t))
            steps.done(f"line {t}")
    with Steps(console, max_evals, "fit", every=max(1, max_evals // 20)) as steps:  # in a log: ~20 lines

        def progress(nfev, cost):
            steps.now(f"fit: cost {cost:.3e}")
            steps.done(f"fit: cost {cost:.3e}", completed=nfev)

        result = calibrate(vehicle, specs, targets, held_targets, race_factor=factor if target == "laps" else 1.0,
                           prior=prior, loss=loss, max_nfev=max_evals, progress=progress)
        if steps.live:
            steps.done(completed=max_evals)
    command = "bench " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    notes, bands = [], []
    if target == "trace":
        laps = fastest_covering_laps(testing_laps(), targets[0].line.length_m)
        bands = lap_grip_bands(laps, result.vehicle)
        notes = envelope_notes(bands, f"p90 over {len(laps)} fastest laps of {laps[0].driver}")
    path = write_calibrated(result, out_path, name=name, command=command, notes=notes)
    console.print(fit_table(result))
    if bands:
        console.print(grip_table(bands))
        warning = grip_warning(bands)
        if warning:
            console.print(f"[yellow]{escape(warning)}[/yellow]")
    for s in result.at_bound:
        console.print(f"[yellow]{s}: fitted value at its bound — widen the bound or check the data[/yellow]")
    console.print(f"calibrated vehicle → {path}")


def fit_table(result) -> Table:
    table = Table(title=f"calibration: {result.status} ({result.nfev} evaluations, cost {result.cost:.3e})")
    for col in ("track", "set", "real [s]", "target [s]", "model [s]", "model/real", "trace rms [m/s]"):
        table.add_column(escape(col), justify="left" if col in ("track", "set") else "right")
    for kind, preds in (("fit", result.predictions), ("held out", result.held_out)):
        for p in preds:
            table.add_row(p.track, kind, f"{p.real_lap_s:.3f}", f"{p.target_lap_s:.3f}", f"{p.model_lap_s:.3f}",
                          f"{p.ratio:.4f}", "" if p.trace_rms_mps is None else f"{p.trace_rms_mps:.2f}")
    table.add_section()
    for s, x0, x in zip(result.specs, result.start, result.values):
        table.add_row(s.name, "param", f"{x0:.4g}", f"[{s.low:g}, {s.high:g}]", f"{x:.4g}", s.parameter.unit, "")
    return table


def grip_table(bands) -> Table:
    table = Table(title="lateral grip: real car (p90 of |acc_y|) against the calibrated car's limit")
    for col in ("speed [km/h]", "samples", "real [g]", "model [g]", "model / real"):
        table.add_column(escape(col), justify="right")
    for b in bands:
        table.add_row(f"{b.low_kmh:.0f}–{b.high_kmh:.0f}", str(b.samples), f"{b.real_g:.2f}", f"{b.model_g:.2f}",
                      f"{b.model_share:.0%}")
    return table


@hookimpl
def racebench_commands():
    return [calibrate_cmd]
