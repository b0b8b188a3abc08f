"""``bench stream`` (publish a line on zenoh) and ``bench drive`` (drive it on the simulated car).

A plugin of the ``racebench_commands`` hook over :mod:`racebench.bridge`; it sits above the
library and uses the harness (registry, result folders, planning) to find or compute a line.
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import click
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from racebench.bridge.drive import LapResult, drive as drive_laps
from racebench.bridge.keys import RMW_ATTACHMENT_LAYOUTS, check_key, default_key
from racebench.bridge.lines import raceline_from_columns
from racebench.bridge.message import LineMessage, LineMeta, message_from_raceline
from racebench.bridge.publisher import ROS_FLAVORS, LinePublisher, RosTargets
from racebench.bridge.session import MODES, SessionConfig, open_session
from racebench import hookimpl
from racebench.errors import InputError
from racebench.harness.planning import TrackResolver, plan_runs, plugin_options
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore

console = Console(width=None if sys.stdout.isatty() else 160)
EXIT_INCOMPLETE = 1
"""``bench drive``'s exit status when fewer laps than ``--laps`` were driven (the car left the line,
stopped, or no lap was completed in time)."""


def session_options(fn):
    """--mode, --listen, --connect, --multicast/--no-multicast, --zenoh-config."""
    fn = click.option("--zenoh-config", "zenoh_config", type=click.Path(dir_okay=False, path_type=Path), default=None,
                      help="Zenoh configuration file (JSON5) to start from: access control, TLS/mTLS "
                           "(docs/bridge.md). Options given here override it.")(fn)
    fn = click.option("--multicast/--no-multicast", default=True, show_default=True,
                      help="Multicast scouting (find peers on the LAN).")(fn)
    fn = click.option("--connect", multiple=True, metavar="ENDPOINT",
                      help="Endpoint to connect to, repeatable (e.g. tcp/127.0.0.1:7447).")(fn)
    fn = click.option("--listen", multiple=True, metavar="ENDPOINT",
                      help="Endpoint to listen on, repeatable (peer mode).")(fn)
    fn = click.option("--mode", type=click.Choice(MODES), default="peer", show_default=True,
                      help="Zenoh mode: peer, or client of a router (zenohd).")(fn)
    return fn


def _session_config(mode, listen, connect, multicast, zenoh_config) -> SessionConfig:
    """The session settings; with a config file, --mode / --multicast only where given on the command line.
    The configuration is built once here, so that a bad file or endpoint fails before any work."""
    given = click.get_current_context().get_parameter_source
    if zenoh_config is not None:
        mode = mode if given("mode") != click.core.ParameterSource.DEFAULT else None
        multicast = multicast if given("multicast") != click.core.ParameterSource.DEFAULT else None
    cfg = SessionConfig(mode=mode, listen=tuple(listen), connect=tuple(connect), multicast_scouting=multicast,
                        config_file=None if zenoh_config is None else str(zenoh_config))
    cfg.zenoh_config()
    return cfg


# ---------------------------------------------------------------------------- finding a line
def compute_line(registry, track_spec: str, vehicle_spec: str, init: str, solver: str, step_m: float,
                 option_pairs: dict[str, str] | None = None) -> LineMessage:
    """Compute a line on the spot: initializer, then solver, checked and run as ``bench run`` would."""
    resolver = TrackResolver(registry)
    plan = plan_runs(registry, resolver, tracks=track_spec, initializers=init, solvers=solver,
                     vehicles=vehicle_spec, step_m=step_m, options=option_pairs)
    if plan.skipped:
        raise InputError(f"{init} → {solver} on {plan.skipped[0].spec.track}: {plan.skipped[0].reason}")
    spec = plan.specs[0]
    track, vehicle = resolver.load(spec.track, step_m), registry.vehicle(spec.vehicle)
    initializer, solv = registry.initializers[init], registry.solvers[solver]
    seed = initializer.generate(track, vehicle, plugin_options(initializer, spec.init_options))
    result = solv.solve(seed, vehicle, plugin_options(solv, spec.solver_options))
    if result.status != "ok" or result.raceline is None:
        raise InputError(f"{init} → {solver} on {track.name} failed: {result.message or result.solver_status}")
    line = result.raceline
    return message_from_raceline(line, LineMeta(track=track.name, vehicle=vehicle.name, initializer=init,
                                                solver=solver, lap_time_s=line.lap_time_s))


def _track_or_none(registry, spec: str):
    """The track a line names, for exact borders; None when this installation does not have it."""
    try:
        return TrackResolver(registry).load(TrackResolver(registry).canonical(spec), 2.0) if spec else None
    except Exception:  # an unknown namespace, a file elsewhere, missing data: approximate borders
        return None


def pick_row(rows: list[dict], *, run_key=None, track=None, vehicle=None, init=None, solver=None) -> dict:
    """The row of ``run_key``, or the fastest ok row matching the filters."""
    if run_key:
        found = [r for r in rows if r.get("run_key") == run_key]
        if not found:
            raise InputError(f"--run-key '{run_key}': no such run in the folder")
        return found[0]
    ok = [r for r in rows if r.get("status") == "ok" and r.get("line_file") and r.get("lap_time_s") is not None
          and (track is None or r["track"] == track) and (vehicle in (None, "auto") or r["vehicle"] == vehicle)
          and (init is None or r["initializer"] == init) and (solver is None or r["solver"] == solver)]
    if not ok:
        raise InputError("--from-run: no ok run with a line matches --track/--vehicle/--init/--solver")
    return min(ok, key=lambda r: r["lap_time_s"])


def line_from_run(registry, run_dir: Path, **filters) -> LineMessage:
    store = ResultStore(run_dir)
    rows = store.rows()
    if not rows:
        raise InputError(f"--from-run {run_dir}: no runs recorded there")
    row = pick_row(rows, **filters)
    track = TrackResolver(registry).load(row["track"], float(row.get("step_requested_m") or row.get("step_m") or 2.0))
    import pandas as pd

    frame = pd.read_parquet(store.row_path(row, "line_file"))  # a path read from results stays inside the folder
    line = raceline_from_columns(track, {c: frame[c].to_numpy() for c in frame.columns}, row.get("lap_time_s"))
    return message_from_raceline(line, LineMeta(track=row["track"], vehicle=row["vehicle"],
                                                initializer=row["initializer"], solver=row["solver"],
                                                lap_time_s=row.get("lap_time_s"), run_key=row["run_key"]))


def _pairs(pairs: tuple[str, ...]) -> dict[str, str]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--option: expected key=value (got {pair!r})")
        out[key.strip()] = value.strip()
    return out


# ---------------------------------------------------------------------------- stream
@click.command("stream")
@click.option("--from-run", "run_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="A results run folder to take the line from (results/<run>).")
@click.option("--run-key", default=None, help="The run whose line to publish (with --from-run).")
@click.option("--track", default=None, help="Track (computing: required; from a run: a filter).")
@click.option("--vehicle", default="auto", show_default=True, help="Vehicle name or TOML; 'auto': the track's.")
@click.option("--init", default=None, help="Initializer (computing: default cl; from a run: a filter).")
@click.option("--solver", default=None, help="Solver (computing: default qss; from a run: a filter).")
@click.option("--step", "step_m", type=float, default=2.0, show_default=True, help="Grid step [m] when computing.")
@click.option("--option", "-o", "option_pairs", multiple=True, metavar="KEY=VALUE",
              help="Initializer/solver option when computing, repeatable (e.g. -o mincurv.margin_m=0.2).")
@click.option("--key", default=None, help="Key expression (default: racebench/<vehicle>/raceline).")
@click.option("--ros", type=click.Choice(ROS_FLAVORS), default="none", show_default=True,
              help="Also publish CDR for ROS 2: rmw_zenoh keys, zenoh-bridge-ros2dds topics, or both.")
@click.option("--domain-id", type=int, default=0, show_default=True, help="ROS_DOMAIN_ID (rmw_zenoh keys).")
@click.option("--namespace", default="", help="ROS namespace / bridge namespace of the topics.")
@click.option("--waypoints-topic", default="global_waypoints", show_default=True,
              help="Topic of the f110_msgs/WpntArray.")
@click.option("--path-topic", default="global_path", show_default=True, help="Topic of the nav_msgs/Path ('' for none).")
@click.option("--rmw-attachment", type=click.Choice(RMW_ATTACHMENT_LAYOUTS), default="compact", show_default=True,
              help="rmw_zenoh attachment layout: compact (rmw_zenoh >= 0.2.4) or labelled (0.2.0-0.2.3, early Jazzy).")
@click.option("--period", "period_s", type=float, default=1.0, show_default=True,
              help="Republish the line every PERIOD seconds (0: only once; late joiners still get it).")
@click.option("--duration", "duration_s", type=float, default=None, help="Stop after this many seconds (default: Ctrl-C).")
@session_options
def stream(run_dir, run_key, track, vehicle, init, solver, step_m, option_pairs, key, ros, domain_id, namespace, waypoints_topic,
           path_topic, rmw_attachment, period_s, duration_s, mode, listen, connect, multicast, zenoh_config):
    """Publish a line on zenoh: from a results run, or computed on the spot.

    \b
      bench stream --from-run results/bridge --track builtin:roboracer-l       fastest ok line there
      bench stream --track builtin:roboracer-l --init cl --solver qss            computed now
      bench stream ... --ros both      also CDR f110_msgs/WpntArray + nav_msgs/Path for ROS 2
    """
    if period_s < 0:
        raise InputError(f"--period must be ≥ 0 (got {period_s})")
    if duration_s is not None and not duration_s > 0:
        raise InputError(f"--duration must be > 0 seconds (got {duration_s})")
    if option_pairs and run_dir is not None:
        raise InputError("--option: only when computing a line (without --from-run)")
    cfg = _session_config(mode, listen, connect, multicast, zenoh_config)  # a bad file fails before any work
    targets = RosTargets(flavor=ros, waypoints_topic=waypoints_topic, path_topic=path_topic,
                         domain_id=domain_id, namespace=namespace, rmw_attachment=rmw_attachment)
    targets.keys()
    if key is not None:
        check_key(key, "--key")
    registry = load_registry()
    if run_dir is not None:
        msg = line_from_run(registry, run_dir, run_key=run_key, track=track, vehicle=vehicle, init=init,
                            solver=solver)
    else:
        if run_key:
            raise InputError("--run-key needs --from-run")
        if not track:
            raise InputError("--track: required unless --from-run is given")
        with console.status(f"computing {init or 'cl'} → {solver or 'qss'} on {track}"):
            msg = compute_line(registry, track, vehicle, init or "cl", solver or "qss", step_m,
                               _pairs(option_pairs))
    key = key if key is not None else default_key(msg.meta.vehicle)
    m = msg.meta
    console.print(f"line: {m.track} · {m.vehicle} · {m.initializer} → {m.solver}, lap {m.lap_time_s:.3f} s, "
                  f"{msg.n_points} points, {msg.length_m:.2f} m" + (f", run {m.run_key}" if m.run_key else ""),
                  highlight=False)
    with open_session(cfg) as session, \
            LinePublisher(session, key, ros=targets, republish_period_s=period_s or None) as pub:
        att = pub.publish(msg)
        console.print(f"publishing on {key} (sha256 {att.sha256[:12]}, publisher {pub.publisher_id})", highlight=False)
        for k in pub.ros_keys:
            console.print(f"  ROS 2 CDR on {k}", highlight=False)
        try:
            deadline = None if duration_s is None else time.monotonic() + duration_s
            while deadline is None or time.monotonic() < deadline:
                time.sleep(0.1 if deadline is None else max(min(0.1, deadline - time.monotonic()), 0.0))
        except KeyboardInterrupt:
            pass
        console.print(f"stopped after {pub.sequence} samples")


# ---------------------------------------------------------------------------- drive
def safe_name(name: str) -> str:
    """``name`` as one safe file-name component: characters outside [A-Za-z0-9_-] become ``_``
    (a vehicle TOML's ``name = "../../x"`` must not put the PNG outside results/)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name) or "car"


def lap_table(laps: list[LapResult]) -> Table:
    table = Table(title="laps", title_justify="left")
    for col in ("lap", "time [s]", "mean speed [m/s]", "|e| mean ± std [m]", "|e| max [m]", "off track", "line"):
        table.add_column(col, justify="right" if col not in ("off track", "line") else "left")
    for lap in laps:
        table.add_row(str(lap.lap + 1), f"{lap.lap_time_s:.3f}", f"{lap.mean_speed_mps:.3f}",
                      f"{lap.lat_err_mean_m:.3f} ± {lap.lat_err_std_m:.3f}", f"{lap.lat_err_max_m:.3f}",
                      f"yes ({lap.off_track_max_m:.2f} m)" if lap.off_track else "no", lap.line_hash)
    return table


@click.command("drive")
@click.option("--key", default=None, help="Key expression of the line (default: racebench/<vehicle>/raceline).")
@click.option("--vehicle", default="roboracer", show_default=True,
              help="Vehicle of the simulated car (name or TOML); also names the default key.")
@click.option("--laps", type=click.IntRange(1), default=10, show_default=True,
              help="Laps to drive; fewer driven (the car left the line or stopped) exits 1.")
@click.option("--speed-scale", type=float, default=1.0, show_default=True, help="Multiplies the line's speeds.")
@click.option("--realtime", "realtime_factor", type=float, default=None,
              help="Pace the simulation against the wall clock (1.0: real time); default: as fast as it runs.")
@click.option("--timeout", "timeout_s", type=float, default=30.0, show_default=True,
              help="Seconds to wait for a line.")
@click.option("--png", "png_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="PNG of the driven laps (default: results/drive-<vehicle>.png).")
@session_options
def drive(key, vehicle, laps, speed_scale, realtime_factor, timeout_s, png_path, mode, listen, connect, multicast,
          zenoh_config):
    """Subscribe to a line and drive it with the simulated car (predictive pure pursuit).

    A new line published during the run is taken over at the next start-line crossing. Exit
    status 0 when all ``--laps`` were driven, 1 when fewer were (the car left the line or
    stopped), 2 on bad input.
    """
    from racebench.bridge.controller import ControllerConfig
    from racebench.bridge.model import ModelConfig
    from racebench.bridge.plot import plot_drive
    from racebench.bridge.subscriber import LineSubscriber

    if key is not None:
        check_key(key, "--key")
    registry = load_registry()
    veh = registry.vehicle(vehicle)
    key = key if key is not None else default_key(veh.name)
    cfg = _session_config(mode, listen, connect, multicast, zenoh_config)
    with open_session(cfg) as session, LineSubscriber(session, key) as sub:
        with console.status(f"waiting for a line on {key}"):
            update = sub.wait(timeout_s)
        m = update.message.meta
        console.print(f"line: {m.track} · {m.vehicle} · {m.initializer} → {m.solver}, planned lap "
                      f"{m.lap_time_s or float('nan'):.3f} s, {update.message.n_points} points "
                      f"(sha256 {update.content_hash[:12]})", highlight=False)

        def on_lap(lap: LapResult):
            console.print(f"lap {lap.lap + 1}: {lap.lap_time_s:.3f} s, |e| {lap.lat_err_mean_m:.3f} m"
                          + (", off track" if lap.off_track else ""), highlight=False)

        ctrl, model = ControllerConfig(speed_scale=speed_scale), ModelConfig()
        console.print(f"car: {veh.name}, dynamic single-track model, RK4 at {model.dt_s * 1000:g} ms, control at "
                      f"{1 / ctrl.period_s:g} Hz; steering ±{veh.steer_max_rad:.3f} rad, ≤ {model.steer_rate_max_radps:g} "
                      f"rad/s, lag {veh.t_steer_s:g} s; force {-veh.brake_force_max_n:g}…{veh.drive_force_max_n:g} N, "
                      f"≤ {veh.power_max_w:g} W; speed scale {speed_scale:g}", highlight=False)
        track = _track_or_none(registry, m.track)
        if track is None:
            console.print(f"track '{m.track}' not known here: off-track from the line's border room (approximate)",
                          highlight=False)
        result = drive_laps(update.message, veh, laps, track=track, controller=ctrl, model=model,
                            line_source=lambda: sub.latest.message if sub.latest else None,
                            on_lap=on_lap, realtime_factor=realtime_factor)
        stats = sub.stats
    console.print(lap_table(result.laps))
    s = result.summary()
    if s:
        console.print(f"{s['laps']} laps: {s['lap_time_mean_s']:.3f} ± {s['lap_time_std_s']:.3f} s, "
                      f"{s['mean_speed_mps']:.3f} m/s, |e| {s['lat_err_mean_m']:.3f} ± {s['lat_err_std_m']:.3f} m "
                      f"(max {s['lat_err_max_m']:.3f}), {s['off_track_laps']} lap(s) off track; "
                      f"{len(result.lines)} line(s) driven", highlight=False)
    if result.aborted:
        console.print(f"[red]stopped:[/] {result.aborted}", highlight=False)
    console.print(f"link: {stats.received} samples, {stats.gaps} gap(s), {stats.restarts} restart(s), "
                  f"{stats.corrupt} corrupt, {stats.conflicts} conflict(s)", highlight=False)
    for event in [e for e in stats.events if e.startswith(("corrupt", "conflict"))][-5:]:
        console.print(f"  [yellow]{escape(event)}[/]", highlight=False)
    png_path = png_path or Path("results") / f"drive-{safe_name(veh.name)}.png"
    plot_drive(result, png_path, title=f"{m.track} · {m.initializer} → {m.solver} · {veh.name}", track=track)
    console.print(f"plot → {png_path}", highlight=False)
    if len(result.laps) < laps:
        console.print(f"[red]incomplete:[/] {len(result.laps)} of {laps} laps driven (exit {EXIT_INCOMPLETE})",
                      highlight=False)
        click.get_current_context().exit(EXIT_INCOMPLETE)


@hookimpl
def racebench_commands():
    return [stream, drive]
