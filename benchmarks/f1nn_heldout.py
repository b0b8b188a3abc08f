"""Table I: every F1-NN variant, mc and cl against the expert lines of the 13 dataset tracks.

    RACEBENCH_DATA=../shared/data python benchmarks/f1nn_heldout.py [--variants direct,residual,study]

Each track is predicted by the shipped checkpoint that held it out (``checkpoint=auto``); RMSE
and MAE of d(s) against the expert line [m], the QSS lap [s] of the ``f1`` vehicle on each line
and on the expert line, and the generation time of each variant (one thread, after a warm-up;
the residual variant's includes its mc line). Prints markdown: per track, then mean ± population
std and the number of tracks on which each line is closer than mc.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch

from racebench.f1nn import predict_line
from racebench.f1nn.crossval import line_errors
from racebench.f1nn.data import F1_WIDTH_M, load_expert_tracks
from racebench.qss import solve_qss
from racebench.raceline import Raceline
from racebench.vehicle import load_vehicle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", default="direct,residual,study")
    args = ap.parse_args()
    torch.set_num_threads(1)
    variants = args.variants.split(",")
    vehicle = load_vehicle("racebench/plugins/vehicles/f1.toml")
    rows = []
    for et in load_expert_tracks():
        t = et.track
        lines = {"cl": np.zeros(t.n_points), "mc": et.d_mc_m}
        times = {}
        for v in variants:
            predict_line(t, F1_WIDTH_M, v)  # warm-up: checkpoint load
            t0 = time.perf_counter()
            lines[v] = predict_line(t, F1_WIDTH_M, v).d_m
            times[v] = time.perf_counter() - t0
        row = {"track": et.name, "qss_gt_s": solve_qss(Raceline(t, et.d_expert_m), vehicle).lap_time_s}
        for label, d in lines.items():
            row.update({k.replace("f1nn", label): val for k, val in line_errors(d, et.d_expert_m, "f1nn").items()})
            row[f"{label}_qss_s"] = solve_qss(Raceline(t, d), vehicle).lap_time_s
        row.update({f"{v}_time_s": times[v] for v in variants})
        rows.append(row)
    labels = ["cl", "mc", *variants]
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) at the end\n")
    print("| track | " + " | ".join(f"{lab} RMSE / MAE [m]" for lab in labels) + " | QSS lap gt / "
          + " / ".join(variants) + " [s] |")
    print("|---|" + "---|" * (len(labels) + 1))
    for r in rows:
        cells = [f"{r[f'{lab}_rmse_m']:.2f} / {r[f'{lab}_mae_m']:.2f}" for lab in labels]
        laps = " / ".join(f"{r[k]:.1f}" for k in ["qss_gt_s", *(f"{v}_qss_s" for v in variants)])
        print(f"| {r['track']} | " + " | ".join(cells) + f" | {laps} |")
    print("\n| line | RMSE [m] | MAE [m] | closer than mc (RMSE / MAE) | QSS lap vs expert (mean, max) | "
          "generation median [ms] |")
    print("|---|---|---|---|---|---|")
    for lab in labels:
        rm, ma = (np.array([r[f"{lab}_{m}_m"] for r in rows]) for m in ("rmse", "mae"))
        mc_rm, mc_ma = (np.array([r[f"mc_{m}_m"] for r in rows]) for m in ("rmse", "mae"))
        ratio = np.array([r[f"{lab}_qss_s"] / r["qss_gt_s"] - 1 for r in rows]) * 100
        beat = "–" if lab == "mc" else f"{int(np.sum(rm < mc_rm))} / {int(np.sum(ma < mc_ma))}"
        gen = f"{np.median([r[f'{lab}_time_s'] for r in rows]) * 1e3:.0f}" if lab in variants else "–"
        print(f"| {lab} | {rm.mean():.2f} ± {rm.std():.2f} | {ma.mean():.2f} ± {ma.std():.2f} | {beat} | "
              f"{ratio.mean():+.1f} %, {ratio.max():+.1f} % | {gen} |")


if __name__ == "__main__":
    main()
