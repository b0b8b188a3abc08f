"""Full seeds against the car's steering: does a seed line that turns tighter than the car can
steer cost the solve? Reads a run folder's stored rows and seed lines only (no solving).

    python benchmarks/seed_curvature.py [RUN_DIR] [--vehicle f1]

For every ``seed=full`` run: the seed line's largest curvature (periodic cubic spline through its
points, as ``Raceline.kappa_radpm``), how many of its points turn tighter than the kinematic
limit tan(δ_max)/wheelbase, and the run's IPOPT iterations and status.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from racebench.harness.plugins import load_registry


def curvature(s_m: np.ndarray, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    length = s_m[-1] + (s_m[-1] - s_m[-2])
    pts = np.column_stack([np.append(x_m, x_m[0]), np.append(y_m, y_m[0])])
    spline = CubicSpline(np.append(s_m, length), pts, bc_type="periodic")
    d1, d2 = spline(s_m, 1), spline(s_m, 2)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", nargs="?", type=Path, default=Path("docs/results/study"))
    ap.add_argument("--vehicle", default="f1")
    args = ap.parse_args()
    veh = load_registry().vehicle(args.vehicle)
    limit = veh.max_curvature_radpm
    rows = []
    for path in sorted((args.run_dir / "runs").glob("*.json")):
        run = json.loads(path.read_text())
        if json.loads(run["options"] or "{}").get("mintime.seed") != "full":
            continue
        seed = pd.read_parquet(args.run_dir / "lines" / f"{run['run_key']}.seed.parquet")
        kappa = np.abs(curvature(seed.s_m.to_numpy(), seed.x_m.to_numpy(), seed.y_m.to_numpy()))
        rows.append({"track": run["track"], "init": run["initializer"], "status": run["status"],
                     "iterations": run["iterations"], "max_kappa": kappa.max(), "over": int((kappa > limit).sum())})
    df = pd.DataFrame(rows)
    print(f"{args.vehicle}: steering limit tan({veh.steer_max_rad:g})/{veh.wheelbase_m:g} m = "
          f"{limit:.4f} 1/m (radius {1 / limit:.1f} m); {len(df)} full-seed runs in {args.run_dir}\n")
    print("| seed | runs | runs whose line turns tighter than the car can | iterations: those / the others (median) | failed |")
    print("|---|---|---|---|---|")
    for init, g in df.groupby("init", sort=False):
        tight = g[g.over > 0]
        rest = g[g.over == 0]
        med = lambda part: f"{part.iterations.median():.0f}" if len(part) else "–"
        failed = ", ".join(f"{r.track} ({r.iterations} it)" for r in g.itertuples() if r.status != "ok") or "none"
        print(f"| {init} | {len(g)} | {len(tight)} | {med(tight)} / {med(rest)} | {failed} |")
    tight, rest = df[df.over > 0], df[df.over == 0]
    print(f"\nall seeds: {len(tight)} runs with tight points, median {tight.iterations.median():.0f} iterations; "
          f"{len(rest)} without, median {rest.iterations.median():.0f}")
    print("\n| track | seed | max curvature 1/m | points tighter than the car | iterations | status |\n|---|---|---|---|---|---|")
    for r in df.sort_values(["over", "iterations"], ascending=False).head(12).itertuples():
        print(f"| {r.track} | {r.init} | {r.max_kappa:.3f} | {r.over} | {r.iterations} | {r.status} |")


if __name__ == "__main__":
    main()
