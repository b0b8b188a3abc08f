"""Why the reference (TUM opt_mintime) needs 600+ IPOPT iterations where we need ~90: each
difference between its NLP and ours as one ``mintime`` option, alone and combined, and the
``profile=reference`` that sets them all, on Spielberg, Monza and Sakhir (tum-racecar, 3 m,
centerline seed).

    python benchmarks/reference_regime.py [--tracks Spielberg,Monza,Sakhir] [--only REGEX]
        [--reference-cmd 'PYTHON benchmarks/reference_driver.py {track} OUTDIR/{track}'] [--reference-log DIR]
    python benchmarks/reference_regime.py --builtin hairpin --step 12    # the quick screen

Every row is a whole run (track import → solve → CSV export) of our transcription with the
row's options. ``--reference-cmd`` runs the reference itself first, per track, in the same
sitting (a command template; ``{track}`` is replaced by the TUM database name): its output must
hold IPOPT's log and the reference's ``INFO: Laptime:`` line, as its ``opt_mintime`` prints
them. ``--reference-log DIR`` reads them from ``DIR/ref_<track>/log.txt`` instead (a run made
earlier in the sitting). docs/mintime.md ('The reference regime') says how the reference was
set up and what the table measured.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import time
from pathlib import Path

from mintime_common import machine, timed_run

REF = {"path_points": "end"}
"""The reference's constraint placement, the base of every single-difference row."""

CONFIGS: list[tuple[str, dict]] = [
    ("ours, default", {}),
    ("path_points=end (the reference's placement)", REF),
    ("end + scaling=tum", {**REF, "scaling": "tum"}),
    ("end + row_scaling=tum", {**REF, "row_scaling": "tum"}),
    ("end + scaling=tum + row_scaling=tum", {**REF, "scaling": "tum", "row_scaling": "tum"}),
    ("end + friction_lower=0", {**REF, "friction_lower": "0"}),
    ("end + omega_max_radps=π/2", {**REF, "omega_max_radps": "1.5707963267948966"}),
    ("end + track_prep=tum", {**REF, "track_prep": "tum"}),
    ("end + penalty_force_n=10000", {**REF, "penalty_force_n": "10000"}),
    ("default + friction_lower=0", {"friction_lower": "0"}),
    ("profile=reference", {"profile": "reference"}),
    ("profile, friction_lower=-inf", {"profile": "reference", "friction_lower": "-inf"}),
    ("profile + track_prep=tum", {"profile": "reference", "track_prep": "tum"}),
    ("profile, row_scaling=limits", {"profile": "reference", "row_scaling": "limits"}),
    ("profile, scaling=vehicle", {"profile": "reference", "scaling": "vehicle"}),
]
"""(label, options): each difference on its own over the reference's placement, then together."""


def reference_figures(out: str) -> dict:
    """Iterations, IPOPT seconds and lap time from the reference's own output."""

    def last(pattern):
        found = re.findall(pattern, out)
        return float(found[-1]) if found else float("nan")

    its = last(r"Number of Iterations\.+:\s*(\d+)")
    return {"iterations": int(its) if its == its else -1,
            "ipopt_s": last(r"Total seconds in IPOPT\s*=\s*([\d.]+)"),
            "lap_time_s": last(r"Laptime:\s*([\d.]+)")}


def run_reference(cmd: str, track: str) -> dict:
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd.format(track=track), shell=True, capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    return {**reference_figures(proc.stdout + proc.stderr), "wall_s": time.perf_counter() - t0,
            "load": 0.5 * (load + os.getloadavg()[0]), "exit": proc.returncode}


def table(rows: list[dict], tracks: list[str], refs: dict) -> str:
    """One row per config, iterations and lap (vs the reference) per track."""
    head = "| config | " + " | ".join(f"{t} it | {t} lap s" for t in tracks) + " | load |"
    out = [head, "|" + "---|" * (2 * len(tracks) + 2)]
    if refs:
        cells = [f"**{refs[t]['iterations']}** | {refs[t]['lap_time_s']:.3f}" if t in refs else "– | –" for t in tracks]
        out.append("| **reference** (TUM opt_mintime) | " + " | ".join(cells) + " | "
                   + ", ".join(f"{refs[t].get('load', float('nan')):.1f}" for t in tracks if t in refs) + " |")
    labels = list(dict.fromkeys(r["label"] for r in rows))
    for label in labels:
        cells, loads = [], []
        for t in tracks:
            r = next((r for r in rows if r["label"] == label and r["track"] == t), None)
            if r is None:
                cells.append("– | –")
                continue
            it = f"{r['iterations']}" + ("" if r["status"] == "Solve_Succeeded" else f" ({r['status']})")
            lap = f"{r['lap_time_s']:.3f}"
            if t in refs and refs[t]["iterations"] > 0:
                it += f" ({100 * (r['iterations'] / refs[t]['iterations'] - 1):+.0f} %)"
                lap += f" ({100 * (r['lap_time_s'] / refs[t]['lap_time_s'] - 1):+.2f} %)"
            cells.append(f"{it} | {lap}")
            loads.append(f"{r['load']:.1f}")
        out.append(f"| {label} | " + " | ".join(cells) + f" | {', '.join(loads)} |")
    return "\n".join(out)


def builtin_run(name: str, step_m: str, options: dict) -> dict:
    """One solve on a builtin track (tum-racecar, centerline seed): iterations and lap."""
    import numpy as np

    from mintime_common import VEHICLES, MintimeSolver, Raceline, load_vehicle, resolve
    from racebench.plugins.tracks.builtin import BuiltinTracks

    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    track = BuiltinTracks().load(name, float(step_m))
    solver = MintimeSolver()
    res = solver.solve(Raceline(track, np.zeros(track.n_points)), load_vehicle(VEHICLES / "tum-racecar.toml"),
                       resolve(solver, {**options, "step_m": step_m}))
    return {"track": name, "iterations": res.iterations, "status": res.solver_status, "wall_s": time.perf_counter() - t0,
            "lap_time_s": res.raceline.lap_time_s if res.raceline is not None else float("nan"),
            "load": 0.5 * (load + os.getloadavg()[0])}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tracks", default="Spielberg,Monza,Sakhir")
    ap.add_argument("--only", default="", help="run only the configs whose label matches this regex")
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    ap.add_argument("--reference-cmd", default=None, help="command running the reference on {track}")
    ap.add_argument("--reference-log", type=Path, default=None, help="folder with ref_<track>/log.txt")
    ap.add_argument("--max-time-s", default="1800", help="IPOPT wall-time cap of each of our runs")
    ap.add_argument("--builtin", default=None, help="a builtin track instead (no reference), e.g. hairpin")
    ap.add_argument("--step", default="12", help="the collocation step on --builtin [m]")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    tracks = [args.builtin] if args.builtin else args.tracks.split(",")
    print(f"machine: {machine()}\n", flush=True)
    refs = {}
    for t in tracks:
        if args.reference_cmd:
            refs[t] = run_reference(args.reference_cmd, t)
        elif args.reference_log and (args.reference_log / f"ref_{t}" / "log.txt").is_file():
            refs[t] = reference_figures((args.reference_log / f"ref_{t}" / "log.txt").read_text())
        if t in refs:
            print(f"reference {t}: {refs[t]}", flush=True)
    rows = []
    for label, opts in CONFIGS:
        if args.only and not re.search(args.only, label):
            continue
        for t in tracks:
            if args.builtin:
                row = builtin_run(t, args.step, {"max_time_s": args.max_time_s, **opts})
            else:
                row = timed_run(t, "tum-racecar", {"step_m": "3", "max_time_s": args.max_time_s, **opts}, out_dir=args.out)
            row["label"] = label
            rows.append(row)
            print(f"{t} | {label}: {row['iterations']} it, lap {row['lap_time_s']:.3f} s, {row['status']}, "
                  f"{row['wall_s']:.0f} s, load {row['load']:.1f}", flush=True)
    print()
    print(table(rows, tracks, refs))
    (args.out / "reference_regime.json").write_text(json.dumps({"reference": refs, "ours": rows}, indent=1, default=str))


if __name__ == "__main__":
    main()
