"""Compiled derivatives against CasADi's virtual machine, whole runs on one machine in one sitting.

    python benchmarks/mintime_codegen.py [--track Spielberg] [--step 3] [--vehicle tum-racecar] [--out FILE]

Three whole runs (track import → CSV export; centerline seed): ``compile=off``;
``compile=on`` in an empty cache (the first run on a machine pays the C compile); ``compile=on``
again (the library comes from the cache). Prints a markdown table (pasted into docs/mintime.md)
with the load average, and writes the rows as JSON.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import tempfile
from pathlib import Path

from mintime_common import machine, timed_run

RUNS = (("virtual machine (compile=off)", "off", False),
        ("compiled, first run (empty cache)", "on", True),
        ("compiled, cached library", "on", False))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="Spielberg")
    ap.add_argument("--step", type=float, default=3.0)
    ap.add_argument("--vehicle", default="tum-racecar", help="tum-racecar (reference comparison) or f1 (the study's car)")
    ap.add_argument("--out", type=Path, default=Path("results/bench/mintime_codegen.json"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="racebench-codegen-bench-") as cache:
        os.environ["RACEBENCH_CACHE"] = cache  # empty: the first compiled run builds
        for label, mode, _cold in RUNS:
            row = timed_run(args.track, args.vehicle, {"step_m": args.step, "compile": mode})
            row["config"] = label
            rows.append(row)
            print(f"{label}: {row['iterations']} it, build {row['build_s']:.2f} s (compile {row['compile_s']:.2f} s), "
                  f"IPOPT {row['ipopt_s']:.1f} s (evals {row['evals_s']:.1f} s), whole {row['wall_s']:.1f} s, "
                  f"lap {row['lap_time_s']:.6f} s, load {row['load']:.1f}", flush=True)
    cc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[:1]
    print(f"\n{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {machine()}, {' '.join(cc)}\n")
    base = rows[0]
    print("| config | intervals | iterations | build s | of which compile s | IPOPT s | of which evals s "
          "| whole run s | speed-up | lap time s | load avg |\n|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['config']} | {r['intervals']} | {r['iterations']} | {r['build_s']:.2f} | {r['compile_s']:.2f} | "
              f"{r['ipopt_s']:.1f} | {r['evals_s']:.1f} | {r['wall_s']:.1f} | {base['wall_s'] / r['wall_s']:.2f}× | "
              f"{r['lap_time_s']:.6f} | {r['load']:.1f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1, default=str))


if __name__ == "__main__":
    main()
