"""The full comparison with the reference implementation (TUM opt_mintime) on Spielberg.

    python benchmarks/mintime_reference.py [--track Spielberg] [--repeat 1]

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
from pathlib import Path

from mintime_common import machine, markdown, timed_run

REFERENCE = {"Spielberg": {"iterations": 644, "ipopt_s": 242.0, "wall_s": 303.0, "lap_time_s": 113.213},
             "Monza": {"iterations": 638, "ipopt_s": 334.0, "wall_s": 437.0, "lap_time_s": 136.59}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="Spielberg", choices=sorted(REFERENCE))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    ref = REFERENCE[args.track]
    print(f"machine: {machine()}\n")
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
    print(f"\nreference (TUM opt_mintime): {ref['iterations']} iterations, {ref['ipopt_s']:.0f} s IPOPT, "
          f"{ref['wall_s']:.0f} s whole run, lap {ref['lap_time_s']} s\n")
    print(markdown(rows, lambda r: r["label"]))
    print("\n| config | speed-up vs reference (whole run) | lap time vs reference |\n|---|---|---|")
    for r in rows:
        print(f"| {r['label']} | {r['speedup']:.1f}× | {100 * r['lap_vs_reference']:+.2f} % |")
    (args.out / f"mintime_reference_{args.track}.json").write_text(json.dumps(rows, indent=1, default=str))


if __name__ == "__main__":
    main()
