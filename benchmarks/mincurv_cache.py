"""Is ``min_curvature`` reproducible, and what does reusing solver state between calls buy?

    RACEBENCH_DATA=../shared/data python benchmarks/mincurv_cache.py [--tracks Spielberg,Monza] [--repeat 3]

Per track (2 m step, f1 optimization width 2.5 m): the same call three times in one process
after other tracks ran (bit-identical d and objective?), and the best-of-``repeat`` wall time
of a call. Prints one markdown table and the machine with its load average.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from racebench import mincurv as mc
from racebench.harness.machine import machine_info
from racebench.harness.plugins import load_registry


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", default="Spielberg,Monza,Norisring,Austin,BrandsHatch")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--step", type=float, default=2.0)
    args = ap.parse_args()
    reg = load_registry()
    width = reg.vehicle("f1").optimization_width_m
    tracks = [reg.track_providers["tum"].load(n, args.step) for n in args.tracks.split(",")]
    tracks.append(reg.track_providers["builtin"].load("hairpin", args.step))
    load0 = os.getloadavg()[0]
    first = {t.name: mc.min_curvature(t, width) for t in tracks}
    rows = []
    for t in tracks:
        again = [mc.min_curvature(t, width) for _ in range(2)]
        same = all(np.array_equal(r.d_m, first[t.name].d_m) and r.objective == first[t.name].objective
                   for r in again)
        dd = max(float(np.max(np.abs(r.d_m - first[t.name].d_m))) for r in again)
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            res = mc.min_curvature(t, width)
            times.append(time.perf_counter() - t0)
        rows.append((t.name, t.n_points, res.iterations, min(times), float(np.median(times)), same, dd,
                     sum(h["qp_iterations"] for h in res.history)))
    load1 = os.getloadavg()[0]
    info = machine_info()
    print(f"Machine: {info['cpu_count']} cores ({info['cpu']}), clarabel {info['version_clarabel']}; "
          f"load average (1 min) {load0:.2f} before, {load1:.2f} after.")
    print()
    print("| track | N | IQP it | Clarabel it | best s | median s | bit-identical | max abs diff d m |")
    print("|---|---:|---:|---:|---:|---:|---|---:|")
    for name, n, it, best, med, same, dd, ipm in rows:
        print(f"| {name} | {n} | {it} | {ipm} | {best:.3f} | {med:.3f} | {'yes' if same else 'no'} | {dd:.1e} |")
    print(f"\ntotal best {sum(r[3] for r in rows):.3f} s, median {sum(r[4] for r in rows):.3f} s")


if __name__ == "__main__":
    main()
