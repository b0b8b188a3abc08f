"""The simulated driving table: every line of a results run driven N laps by the simulated car.

    RACEBENCH_DATA=../shared/data python benchmarks/drive_table.py [--run results/drive-table]
        [--make-run] [--laps 10] [--scales 1.0,0.8] [--write docs/bridge.md] [--plots docs]

The run folder holds the lines to drive: by default those of
``bench run --init cl,mc,f1nn --solver qss,mintime --track builtin:roboracer-l --vehicle roboracer
--name drive-table`` (``--make-run`` runs it when the folder is missing; mintime takes minutes).
Every ok line is driven ``--laps`` laps with the predictive pure-pursuit controller on the
dynamic single-track model (racebench.bridge) at each speed scale of ``--scales`` (1.0: the
planned speeds). Per line and scale: lap time mean ± std, mean speed, lateral error |e|
mean ± std and max, laps off track, and whether the car spun out (then the laps done before).
Lines with identical content (two seeds that the solver brought to the same optimum) are
marked. ``--write`` replaces the block between the benchmark markers in the markdown file.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.progress import Progress

from racebench.plugins.commands.bridge import line_from_run
from racebench.bridge.controller import ControllerConfig
from racebench.bridge.drive import drive
from racebench.bridge.plot import plot_drive
from racebench.harness.machine import machine_info
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore

START, END = "<!-- drive-table:start -->", "<!-- drive-table:end -->"
RUN_CMD = ["run", "--init", "cl,mc,f1nn", "--solver", "qss,mintime", "--track", "builtin:roboracer-l",
           "--vehicle", "roboracer"]
STUDY = [  # the study's numbers: their track, their car, their simulator
    ("centerline seed (study)", "7.090 ± 0.061", "3.504", "0.165 ± 0.155"),
    ("F1-NN seed (study)", "6.640 ± 0.069", "3.672", "0.109 ± 0.075"),
]
console = Console(stderr=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, default=Path("results/drive-table"))
    ap.add_argument("--make-run", action="store_true", help="run bench run into --run if it has no runs")
    ap.add_argument("--laps", type=int, default=10)
    ap.add_argument("--scales", default="1.0,0.8", help="speed scales, comma-separated")
    ap.add_argument("--write", type=Path, help="replace the drive-table block in this markdown file")
    ap.add_argument("--plots", type=Path, help="folder for one PNG per line (at the first scale)")
    args = ap.parse_args()
    scales = [float(s) for s in args.scales.split(",")]

    store = ResultStore(args.run)
    if not store.rows():
        if not args.make_run:
            raise SystemExit(f"{args.run}: no runs; make them with: bench {' '.join(RUN_CMD)} "
                             f"--out {args.run.parent} --name {args.run.name}   (or pass --make-run)")
        subprocess.run([sys.executable, "-m", "racebench.harness.cli", *RUN_CMD, "--out", str(args.run.parent),
                        "--name", args.run.name], check=True)
    registry = load_registry()
    rows = sorted((r for r in store.rows() if r.get("status") == "ok" and r.get("line_file")),
                  key=lambda r: (r["solver"] != "mintime", r["initializer"]))
    lines = [(r, line_from_run(registry, args.run, run_key=r["run_key"])) for r in rows]
    table, same_as = [], {}
    seen: dict[str, str] = {}
    for r, msg in lines:
        label = f"{r['initializer']} → {r['solver']}"
        # same line and speeds (to 1 µm, 1 µm/s), whatever the metadata says
        sig = tuple(round(float(v), 6) for c in ("d_m", "vx_mps") for v in msg.columns[c])
        same_as[label] = seen.setdefault(str(sig), label)
    with Progress(console=console) as progress:
        task = progress.add_task("driving", total=len(lines) * len(scales))
        for scale in scales:
            for r, msg in lines:
                label = f"{r['initializer']} → {r['solver']}"
                progress.update(task, description=f"{label} at {scale:g}×")
                veh = registry.vehicle(r["vehicle"])
                track = registry.track_providers[r["track"].split(":")[0]].load(r["track"].split(":", 1)[1], 2.0)
                t0 = time.perf_counter()
                result = drive(msg, veh, args.laps, track=track, controller=ControllerConfig(speed_scale=scale))
                wall = time.perf_counter() - t0
                if args.plots and scale == scales[0]:
                    stem = f"drive-{r['initializer']}-{r['solver']}".replace("/", "_")
                    plot_drive(result, args.plots / f"{stem}.png", title=f"{r['track']} · {label} · {scale:g}×",
                               track=track)
                table.append((label, scale, r["lap_time_s"], result, wall, same_as[label]))
                progress.advance(task)
    text = render(table, args.laps, rows[0]["track"] if rows else "", rows[0]["vehicle"] if rows else "")
    print(text)
    if args.write:
        doc = args.write.read_text()
        if START not in doc:
            raise SystemExit(f"{args.write}: no {START} marker")
        block = f"{START}\n{text}\n{END}"
        args.write.write_text(re.sub(re.escape(START) + ".*?" + re.escape(END), lambda _: block, doc, flags=re.S))
        console.print(f"wrote {args.write}")


def render(table, laps: int, track: str, vehicle: str) -> str:
    info = machine_info()
    out = [f"{laps} laps per line on `{track}`, vehicle `{vehicle}`, simulated (racebench.bridge defaults: "
           f"RK4 at 5 ms, control at 50 Hz). Machine: {info['cpu']}, {info['cpu_count']} cores, "
           f"Python {info['python']}.", "",
           "| line | speed scale | planned lap [s] | driven lap [s] | mean speed [m/s] | lateral error \\|e\\| [m] "
           "| max \\|e\\| [m] | laps off track (worst) | done | sim wall [s] |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for label, scale, planned, res, wall, same in table:
        s = res.summary()
        name = label + (f" (= {same})" if same != label else "")
        planned_txt = f"{planned / scale:.3f}" if planned else ""
        if s:
            off = f"{s['off_track_laps']}" + (f" ({s['off_track_max_m']:.2f} m)" if s["off_track_laps"] else "")
            out.append(f"| {name} | {scale:g} | {planned_txt} | {s['lap_time_mean_s']:.3f} ± {s['lap_time_std_s']:.3f} "
                       f"| {s['mean_speed_mps']:.3f} | {s['lat_err_mean_m']:.3f} ± {s['lat_err_std_m']:.3f} "
                       f"| {s['lat_err_max_m']:.3f} | {off} | {s['laps']}/{laps}"
                       f"{' — ' + res.aborted if res.aborted else ''} | {wall:.1f} |")
        else:
            out.append(f"| {name} | {scale:g} | {planned_txt} | | | | | | 0/{laps} — {res.aborted} | {wall:.1f} |")
    for name, lap, speed, err in STUDY:
        out.append(f"| {name} | | | {lap} | {speed} | {err} | | | 10/10 | |")
    return "\n".join(out)


if __name__ == "__main__":
    main()
