"""PNG of the F1-NN line on a track (default: the 1:10 ``builtin:roboracer-l``), beside mc.

    python benchmarks/f1nn_plot.py [--track builtin:roboracer-l] [--out docs/f1nn_roboracer-l.png]
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from racebench.f1nn import VARIANTS, predict_line  # noqa: E402
from racebench.harness.plugins import load_registry  # noqa: E402
from racebench.harness.runner import TrackResolver  # noqa: E402
from racebench.mincurv import min_curvature  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="builtin:roboracer-l")
    ap.add_argument("--out", default="docs/f1nn_roboracer-l.png")
    ap.add_argument("--step", type=float, default=None, help="grid step [m] (default: 2.0 m/10 for 1:10)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    reg = load_registry()
    resolver = TrackResolver(reg)
    spec = resolver.canonical(args.track)
    probe = resolver.load(spec, 2.0)
    vehicle = reg.vehicle(probe.vehicle)
    step = args.step or (0.1 if probe.vehicle == "roboracer" else 2.0)
    track = resolver.load(spec, step)
    width = vehicle.optimization_width_m
    left, right = track.borders()
    fig, ax = plt.subplots(figsize=(8, 6))
    ax.plot(*np.vstack([left, left[:1]]).T, "k-", lw=0.8)
    ax.plot(*np.vstack([right, right[:1]]).T, "k-", lw=0.8)
    ax.plot(track.x_m, track.y_m, color="0.7", ls=":", lw=0.8, label="centre line (cl)")
    mc = min_curvature(track, width).d_m
    closed = (lambda d: np.vstack([np.column_stack(track.to_cartesian(track.s_m, d))] * 2)[: track.n_points + 1].T)
    ax.plot(*closed(mc), color="C0", lw=1.2, label="mc")
    for i, variant in enumerate(VARIANTS):
        line = predict_line(track, width, variant)
        ax.plot(*closed(line.d_m), color=f"C{i + 1}", lw=1.4,
                label=f"f1nn {variant} ({line.checkpoint}, σ = {line.scale:.2f})")
    ax.set_aspect("equal")
    ax.set_title(f"F1-NN on {track.name} ({track.length_m:.1f} m, vehicle {vehicle.name}, width {width} m)")
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(args.out)


if __name__ == "__main__":
    main()
