"""F1-NN generation time per lap on one CPU core (Spa, ~7 km, 3500 samples at 2.0 m).

    RACEBENCH_DATA=../shared/data python benchmarks/f1nn_speed.py [--track Spa] [--repeat 20]
    RACEBENCH_DATA=../shared/data python benchmarks/f1nn_speed.py --every-track [--variant direct]

``--every-track``: the whole line (:func:`racebench.f1nn.predict_line`, the vehicle's width) on
each of the 26 builtin and TUM tracks, median of ``--repeat`` calls after a warm-up per track;
prints each track and the median and maximum over the tracks.

For each variant with the shipped checkpoints: wall and CPU (process) time of a whole lap through
:func:`racebench.f1nn.predict_line` (checkpoint choice, features, autoregression, clip), after
one warm-up call; the residual variant's time includes its mc line. Also the study's single
pass (``chains=1``) and the default parallel chains, network part only. ``torch`` runs on one
thread. Prints a markdown table and the machine (``lscpu`` model, load average).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch

from racebench.f1nn import predict_line
from racebench.f1nn.inference import predict_track
from racebench.f1nn.select import choose
from racebench.mincurv import min_curvature
from racebench.plugins.tracks.tum import TumTracks


def timed(fn, repeat: int) -> tuple[float, float, float]:
    """(median wall ms, min wall ms, median CPU ms) over ``repeat`` calls after one warm-up."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return float(np.median(wall) * 1e3), float(np.min(wall) * 1e3), float(np.median(cpu) * 1e3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="Spa")
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--every-track", action="store_true", help="every builtin and TUM track, one variant")
    ap.add_argument("--variant", default="direct", help="with --every-track")
    args = ap.parse_args()
    torch.set_num_threads(1)
    if args.every_track:
        return every_track(args.variant, args.repeat)
    track = TumTracks().load(args.track, 2.0)
    width = 2.5
    rows = []
    for variant in ("study", "residual"):
        ckpt = choose(track, variant)
        d_mc = min_curvature(track, width).d_m if variant == "residual" else None
        rows.append((f"{variant}: whole line (predict_line{', incl. mc' if d_mc is not None else ''})",
                     timed(lambda v=variant: predict_line(track, width, v), args.repeat), ckpt.id))
        for chains in (None, 1):
            pred = predict_track(ckpt, track, width, d_mc, chains=chains)
            label = f"{variant}: network only, {'default chains' if chains is None else 'one pass (study)'}, {pred.steps} steps"
            rows.append((label, timed(lambda c=chains, k=ckpt, m=d_mc: predict_track(k, track, width, m, chains=c),
                                      max(3, args.repeat // 4)), ckpt.id))
    mc = timed(lambda: min_curvature(track, width), max(3, args.repeat // 4))
    rows.append(("mc line alone (min_curvature)", mc, ""))
    print(f"track tum:{args.track}: {track.length_m:.0f} m, {track.n_points} points; torch threads "
          f"{torch.get_num_threads()}; load average {os.getloadavg()[0]:.2f} (1 min)\n")
    print("| what | median wall [ms] | min wall [ms] | median CPU [ms] | checkpoint |")
    print("|---|---|---|---|---|")
    for label, (med, mn, cpu), ck in rows:
        print(f"| {label} | {med:.1f} | {mn:.1f} | {cpu:.1f} | {ck} |")
    try:
        model = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
        print(f"\nmachine: {model}, {os.cpu_count()} CPUs")
    except (OSError, StopIteration):
        pass


def every_track(variant: str, repeat: int) -> None:
    from racebench.plugins.tracks.builtin import BuiltinTracks
    from racebench.vehicle import load_vehicle

    vehicles = {}
    tracks = [BuiltinTracks().load(n, 2.0) for n in BuiltinTracks().names()]
    tracks += [TumTracks().load(n, 2.0) for n in TumTracks().names()]
    print(f"variant {variant}; torch threads {torch.get_num_threads()}; load average "
          f"{os.getloadavg()[0]:.2f} (1 min) at the start\n")
    print("| track | points | median wall [ms] | min wall [ms] | median CPU [ms] |")
    print("|---|---|---|---|---|")
    medians = []
    for track in tracks:
        if track.vehicle not in vehicles:
            vehicles[track.vehicle] = load_vehicle(f"racebench/plugins/vehicles/{track.vehicle}.toml")
        width = vehicles[track.vehicle].optimization_width_m
        med, mn, cpu = timed(lambda t=track, w=width: predict_line(t, w, variant), repeat)
        medians.append(med)
        print(f"| {track.name} | {track.n_points} | {med:.1f} | {mn:.1f} | {cpu:.1f} |")
    print(f"\n{len(tracks)} tracks: median {np.median(medians):.1f} ms, max {np.max(medians):.1f} ms; "
          f"load average {os.getloadavg()[0]:.2f} (1 min) at the end")


if __name__ == "__main__":
    main()
