"""The direct F1-NN's post-processing without retraining: low-pass, gain, pull towards lower curvature.

    RACEBENCH_DATA=../shared/data nice -n 5 python benchmarks/f1nn_postprocess.py \
        [--cutoffs 40] [--gains 1] [--corners 200] [--pulls 0,2] [--directory DIR] [--centre-line]

The shipped (or ``--directory``'s) direct fold checkpoints predict every dataset track twice:
held out (the first fold that held it out, 13 tracks) and as validation (each fold's 2
validation tracks, 10 scores: what a choice should be made on). Each line goes through
``predict_track`` with the given low-pass cutoff [m] (0: none), gain on d (d × gain before
the corridor pull-back, against the "too central" lines of a squared-error network) and pull
towards a lower path curvature inside the corridor (corner length [m], weight;
``inference.path_lowpass``). The defaults compare the direct line without the pull and with the
shipped one. ``--centre-line``: the same post-processing of d = 0 instead of the network's line
(the pull alone, no network: what the network adds is the difference). Prints one
markdown row per (cutoff, gain, corner, pull): RMSE/MAE against the expert line, tracks closer than mc, and
the QSS lap of the ``f1`` vehicle on the line against that on the expert line (mean, mean of
|·|, max), for held-out and validation tracks.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np
import torch

from racebench.f1nn.checkpoint import load_checkpoint
from racebench.f1nn.crossval import line_errors
from racebench.f1nn.data import F1_WIDTH_M, load_expert_tracks
from racebench.f1nn.features import SAMPLE_STEP_M, domain_scale, median_width_m
from racebench.f1nn.inference import (CORRIDOR_REACH_M, feature_lap, into_corridor, lap_corridor, path_lowpass,
                                      periodic_interp, predict_track)
from racebench.f1nn.select import shipped
from racebench.qss import solve_qss
from racebench.raceline import Raceline
from racebench.vehicle import load_vehicle


def scored_pairs(directory: Path | None) -> tuple[list, list]:
    """(checkpoint, expert track) pairs: held out (first fold holding the track out), validation."""
    tracks = {et.name: et for et in load_expert_tracks()}
    held, val = {}, []
    for path in shipped("direct", directory)[1]:
        ckpt = load_checkpoint(path, "direct")
        for name in ckpt.meta["held_out"]:
            held.setdefault(name, (ckpt, tracks[name]))
        val += [(ckpt, tracks[name]) for name in ckpt.meta["validated_on"]]
    return [held[n] for n in sorted(held)], val


def pulled_centre_line(ckpt, track, cutoff_m: float, corner_m: float, pull: float) -> np.ndarray:
    """``predict_track``'s post-processing (low-pass, pull inside the corridor, pull-back) of d = 0."""
    sigma = domain_scale(median_width_m(track.w_left_m, track.w_right_m), tuple(ckpt.meta["width_range_m"]))
    s_f, lap = feature_lap(track, sigma)
    line = path_lowpass(np.zeros(lap.n), lap.kappa_radpm, SAMPLE_STEP_M, cutoff_m, corner_m, pull,
                        lap_corridor(lap, F1_WIDTH_M * sigma))
    d = periodic_interp(s_f, line / sigma, track.length_m, track.s_m)
    return into_corridor(track, d, F1_WIDTH_M, CORRIDOR_REACH_M / sigma)


def scores(pairs, vehicle, cutoff_m: float, gain: float, corner_m: float, pull: float,
           centre_line: bool = False) -> dict[str, float]:
    """Mean RMSE/MAE [m], tracks closer than mc, QSS lap vs expert [%] (mean, mean |·|, max)."""
    rows = []
    for ckpt, et in pairs:
        if centre_line:
            d = pulled_centre_line(ckpt, et.track, cutoff_m, corner_m, pull)
        else:
            d = predict_track(ckpt, et.track, F1_WIDTH_M, gain=gain, cutoff_m=cutoff_m,
                              corner_m=corner_m, pull=pull).d_m
        e, mc = line_errors(d, et.d_expert_m, "nn"), line_errors(et.d_mc_m, et.d_expert_m, "mc")
        lap = solve_qss(Raceline(et.track, d), vehicle).lap_time_s
        gt = solve_qss(Raceline(et.track, et.d_expert_m), vehicle).lap_time_s
        rows.append([e["nn_rmse_m"], e["nn_mae_m"], mc["mc_rmse_m"], mc["mc_mae_m"], (lap / gt - 1) * 100])
    r = np.array(rows)
    return {"rmse": r[:, 0].mean(), "mae": r[:, 1].mean(), "beat_rmse": int((r[:, 0] < r[:, 2]).sum()),
            "beat_mae": int((r[:, 1] < r[:, 3]).sum()), "qss": r[:, 4].mean(), "qss_abs": np.abs(r[:, 4]).mean(),
            "qss_max": r[:, 4].max()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cutoffs", default="40")
    ap.add_argument("--gains", default="1")
    ap.add_argument("--corners", default="200", help="corner_m of the path-curvature pull [m]")
    ap.add_argument("--pulls", default="0,2", help="its weight (0: none)")
    ap.add_argument("--directory", type=Path, default=None)
    ap.add_argument("--centre-line", action="store_true", help="post-process d = 0 instead of the network's line")
    args = ap.parse_args()
    torch.set_num_threads(1)
    vehicle = load_vehicle("racebench/plugins/vehicles/f1.toml")
    held, val = scored_pairs(args.directory)
    print("| cutoff [m] | gain | corner [m] | pull | held-out RMSE / MAE [m] | closer than mc | held-out QSS vs expert "
          "(mean, mean abs, max) | val RMSE / MAE [m] | val QSS (mean, mean abs) |")
    print("|---|---|---|---|---|---|---|---|---|")
    grid = [(float(c), float(g), float(k), float(p)) for c in args.cutoffs.split(",") for g in args.gains.split(",")
            for k in args.corners.split(",") for p in args.pulls.split(",")]
    for cutoff, gain, corner, pull in grid:
        h, v = (scores(pairs, vehicle, cutoff, gain, corner, pull, args.centre_line) for pairs in (held, val))
        print(f"| {cutoff:g} | {gain:g} | {corner:g} | {pull:g} | {h['rmse']:.3f} / {h['mae']:.3f} | {h['beat_rmse']} / {h['beat_mae']} | "
              f"{h['qss']:+.2f}, {h['qss_abs']:.2f}, {h['qss_max']:+.2f} % | {v['rmse']:.3f} / {v['mae']:.3f} | "
              f"{v['qss']:+.2f}, {v['qss_abs']:.2f} % |", flush=True)
    print(f"\nload average {os.getloadavg()[0]:.2f} (1 min) at the end")


if __name__ == "__main__":
    main()
