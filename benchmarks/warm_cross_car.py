"""Warm from another car's optimum on the same track (issue 25): ``f1-2026`` → ``f1``, 13 study tracks.

    RACEBENCH_DATA=../shared/data python benchmarks/warm_cross_car.py [--out /tmp/crosscar]
        [--step 6] [--tracks Spielberg,Monza] [--workers 1]

Three ``bench run`` commands into ``--out`` (each resumable: a folder that already holds its
plan is finished with ``--resume``, so a killed benchmark picks up where it stopped):

1. ``source``: ``mintime`` from the centerline with the ``f1-2026`` car (the solutions to start from);
2. ``target``: ``mintime`` with the ``f1`` car, once cold from the centerline (``cl``) and once
   from the ``f1-2026`` optimum of the same track (``warm``, ``-o warm.from=<source folder>``).

Prints one markdown table: per track the cold and warm iterations, their ratio, both laps and
their difference, both solve times; then the mean ratio and the machine with its load average.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from racebench.harness.presets import STUDY_TRACKS


def bench(*args: str) -> None:
    cmd = [sys.executable, "-m", "racebench.harness.cli", "run", *args]
    print("$", " ".join(cmd[3:]), flush=True)
    subprocess.run(cmd, check=False)


def run_or_resume(out: Path, name: str, *args: str) -> None:
    folder = out / name
    if (folder / "plan.json").exists():
        bench("--resume", "--out", str(out), "--name", name)
    else:
        bench(*args, "--out", str(out), "--name", name)


def table(out: Path) -> str:
    import pandas as pd

    rows = pd.read_parquet(out / "target" / "results.parquet")
    rows = rows[rows.solver == "mintime"]
    lines = ["| track | cold it | warm it | warm/cold | cold lap s | warm lap s | Δlap s | cold solve s | warm solve s |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    ratios = []
    for track, group in rows.groupby("track"):
        by = {r.initializer: r for r in group.itertuples()}
        cold, warm = by.get("cl"), by.get("warm")
        if cold is None or warm is None or cold.status != "ok" or warm.status != "ok":
            states = {k: (v.status if v is not None else "missing") for k, v in (("cl", cold), ("warm", warm))}
            lines.append(f"| {track} | {states['cl']} | {states['warm']} | | | | | | |")
            continue
        ratio = warm.iterations / cold.iterations
        ratios.append(ratio)
        lines.append(f"| {track} | {cold.iterations} | {warm.iterations} | {ratio:.2f} | {cold.lap_time_s:.4f} | "
                     f"{warm.lap_time_s:.4f} | {warm.lap_time_s - cold.lap_time_s:+.1e} | {cold.solve_time_s:.1f} | "
                     f"{warm.solve_time_s:.1f} |")
    if ratios:
        lines.append(f"\nMean warm/cold iterations over {len(ratios)} tracks: {sum(ratios) / len(ratios):.2f} "
                     f"(max {max(ratios):.2f}).")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/crosscar"))
    ap.add_argument("--step", default="6")
    ap.add_argument("--tracks", default=",".join(STUDY_TRACKS))
    ap.add_argument("--workers", default="1")
    args = ap.parse_args()
    tracks = ",".join(f"tum:{t}" for t in args.tracks.split(","))
    common = ["--solver", "mintime", "--track", tracks, "-o", f"mintime.step_m={args.step}", "--workers", args.workers]
    run_or_resume(args.out, "source", "--init", "cl", "--vehicle", "f1-2026", *common)
    run_or_resume(args.out, "target", "--init", "cl,warm", "--vehicle", "f1", *common,
                  "-o", f"warm.from={args.out / 'source'}")
    print(table(args.out))
    load = os.getloadavg()[0]
    print(f"\nMachine: {os.cpu_count()} cores; load average (1 min) {load:.2f} at the end; step {args.step} m.")


if __name__ == "__main__":
    main()
