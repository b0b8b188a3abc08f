"""F1-NN generation time per lap on one CPU core (Spa, ~7 km, 3500 samples at 2.0 m).

    RACEBENCH_DATA=../shared/data python benchmarks/f1nn_speed.py [--track Spa] [--repeat 20]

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
    args = ap.parse_args()
    torch.set_num_threads(1)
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


if __name__ == "__main__":
    main()
