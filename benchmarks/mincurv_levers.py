"""Issue 26's levers for the minimum-curvature line, interleaved in one process, per TUM track.

    RACEBENCH_DATA=../shared/data python benchmarks/mincurv_levers.py [--rounds 2] [--tracks Spielberg,Monza]

Variants (``min_curvature(track, 2.5)``, ``mc``'s defaults, 2 m step): today's default, one
Clarabel solver per call reused through ``update`` (``reuse_solver``; the fraction of extra bound
rows it may carry, ``REUSE_ROWS_RATIO``, 0.3 and unlimited), the equality-QP guess from the last
exact answer's active bounds (``active_guess``), and both. Each track runs every variant in turn,
``rounds`` times; per variant: CPU time (``time.process_time``, best per track over the rounds)
median, max and sum over the tracks, Clarabel iterations, QPs and solvers built, and the largest
distance of the line and relative objective difference from the default's. Prints a markdown
table with the machine's load average.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

VARIANTS = {
    "default": ({}, None),
    "reuse_solver (ratio 0.3)": ({"reuse_solver": True}, 0.3),
    "reuse_solver (unlimited rows)": ({"reuse_solver": True}, 1e9),
    "active_guess": ({"active_guess": True}, None),
    "both (ratio 0.3)": ({"reuse_solver": True, "active_guess": True}, 0.3),
}


def main() -> None:
    from racebench import mincurv as mc
    from racebench.harness.machine import machine_info
    from racebench.harness.plugins import load_registry
    import racebench.mincurv.qp as qp

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", default=None, help="comma-separated TUM names (default: all 21)")
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    reg = load_registry()
    width = reg.vehicle("f1").optimization_width_m
    names = args.tracks.split(",") if args.tracks else reg.track_providers["tum"].names()
    tracks = {n: reg.track_providers["tum"].load(n, 2.0) for n in names}
    ratio0 = qp.REUSE_ROWS_RATIO
    cpu = {v: {} for v in VARIANTS}
    res = {v: {} for v in VARIANTS}
    load0 = os.getloadavg()[0]
    for _ in range(args.rounds):
        for name, track in tracks.items():
            for v, (kw, ratio) in VARIANTS.items():
                qp.REUSE_ROWS_RATIO = ratio0 if ratio is None else ratio
                c0 = time.process_time()
                res[v][name] = mc.min_curvature(track, width, **kw)
                cpu[v][name] = min(cpu[v].get(name, np.inf), time.process_time() - c0)
    qp.REUSE_ROWS_RATIO = ratio0
    load1 = os.getloadavg()[0]
    info = machine_info()
    print(f"Machine: {info['cpu_count']} cores ({info['cpu']}), clarabel {info['version_clarabel']}; load average "
          f"(1 min) {load0:.2f} before, {load1:.2f} after; best CPU time of {args.rounds} interleaved rounds.\n")
    print("| variant | CPU median s | CPU max s | CPU sum s | Clarabel it | QPs | solvers built | max Δd m (track) | max rel Δobjective |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    base = res["default"]
    for v in VARIANTS:
        c = np.array([cpu[v][n] for n in names])
        hist = [h for n in names for h in res[v][n].history[1:]]
        dd = {n: float(np.max(np.abs(res[v][n].d_m - base[n].d_m))) for n in names}
        worst = max(names, key=dd.get)
        dobj = max(abs(res[v][n].objective / base[n].objective - 1) for n in names)
        print(f"| {v} | {np.median(c):.3f} | {c.max():.3f} | {c.sum():.2f} | {sum(h['qp_iterations'] for h in hist)} | "
              f"{len(hist)} | {sum(h['qp_builds'] for h in hist)} | {dd[worst]:.1e} ({worst}) | {dobj:.1e} |")


if __name__ == "__main__":
    main()
