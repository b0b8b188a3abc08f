"""The full comparison with the reference implementation (TUM opt_mintime) on Spielberg.

    python benchmarks/mintime_reference.py [--track Spielberg] [--repeat 1]
        [--reference DIR --reference-python PYTHON]

With ``--reference``, the reference itself runs first, in the same sitting: DIR is a checkout
of TUMFTM/global_racetrajectory_optimization set up for the track (``main_globaltraj.py`` with
opt_type mintime, plots off), PYTHON the interpreter of its own environment. Its whole run is
the wall time of ``main_globaltraj.py``; iterations, IPOPT time and lap time are read from its
output. Without it, the reference's figures come from shared/reference/tum-mintime.md.

Same track (TUM database), same step (3 m), same vehicle (tum-racecar = the reference's
racecar.ini), same centerline seed. The reference's figures on this kind of machine are from
shared/reference/tum-mintime.md: 644 iterations, 242 s in IPOPT, 303 s whole run, 113.213 s.
Rows: our default (path constraints at every collocation point) and the reference's
formulation (``path_points=end``), from the centerline and from TUM's raceline. Whole run =
track import → solve → race-trajectory CSV export.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import time
from pathlib import Path

from mintime_common import machine, markdown, timed_run

REFERENCE = {"Spielberg": {"iterations": 644, "ipopt_s": 242.0, "wall_s": 303.0, "lap_time_s": 113.213},
             "Monza": {"iterations": 638, "ipopt_s": 334.0, "wall_s": 437.0, "lap_time_s": 136.59}}


def run_reference(folder: Path, python: str) -> dict:
    """Run the reference's main_globaltraj.py; its figures from its own output."""
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.run([python, "main_globaltraj.py"], cwd=folder, capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    wall = time.perf_counter() - t0
    out = proc.stdout + proc.stderr

    def number(pattern):
        found = re.findall(pattern, out)
        return float(found[-1]) if found else float("nan")

    its = number(r"Number of Iterations\.+:\s*(\d+)")
    return {"iterations": int(its) if its == its else -1,
            "ipopt_s": number(r"Total seconds in IPOPT\s*=\s*([\d.]+)"), "wall_s": wall,
            "lap_time_s": number(r"Laptime:\s*([\d.]+)"), "load": 0.5 * (load + os.getloadavg()[0]),
            "exit": proc.returncode}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="Spielberg", choices=sorted(REFERENCE))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    ap.add_argument("--reference", type=Path, default=None, help="checkout of the reference, set up for --track")
    ap.add_argument("--reference-python", default="python3", help="the reference environment's interpreter")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    ref = REFERENCE[args.track]
    print(f"machine: {machine()}\n")
    if args.reference is not None:
        ref = run_reference(args.reference, args.reference_python)
        print(f"reference, measured now: {ref}", flush=True)
    configs = [("default", {}, "cl"), ("path_points=end (reference formulation)", {"path_points": "end"}, "cl"),
               ("default, TUM raceline seed", {}, "tum-raceline")]
    rows = []
    for _ in range(args.repeat):
        for label, opts, seed in configs:
            row = timed_run(args.track, "tum-racecar", {"step_m": "3", **opts}, seed=seed, out_dir=args.out)
            row["label"] = label
            row["speedup"] = ref["wall_s"] / row["wall_s"]
            row["lap_vs_reference"] = row["lap_time_s"] / ref["lap_time_s"] - 1
            rows.append(row)
            print(f"{label}: {row['iterations']} it, {row['wall_s']:.1f} s ({row['speedup']:.1f}× faster), "
                  f"lap {row['lap_time_s']:.3f} s ({100 * row['lap_vs_reference']:+.2f} %)", flush=True)
    measured = "measured in this run" if args.reference is not None else "from shared/reference/tum-mintime.md"
    print(f"\nreference (TUM opt_mintime, {measured}): {ref['iterations']} iterations, {ref['ipopt_s']:.0f} s IPOPT, "
          f"{ref['wall_s']:.1f} s whole run, lap {ref['lap_time_s']} s" + (f", load {ref['load']:.2f}" if "load" in ref else "")
          + "\n")
    print(markdown(rows, lambda r: r["label"]))
    print("\n| config | speed-up vs reference (whole run) | lap time vs reference |\n|---|---|---|")
    for r in rows:
        print(f"| {r['label']} | {r['speedup']:.1f}× | {100 * r['lap_vs_reference']:+.2f} % |")
    (args.out / f"mintime_reference_{args.track}.json").write_text(
        json.dumps({"reference": ref, "ours": rows}, indent=1, default=str))


if __name__ == "__main__":
    main()
