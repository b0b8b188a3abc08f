"""Measure the expert-raceline pipeline on the shared telemetry: the choices behind its defaults
(raw fixes vs all points, free vs fixed scale, centre-line vs corridor loss), the quality per
track, build times, and the QSS lap time on each expert line.

    RACEBENCH_DATA=../shared/data python benchmarks/dataset_quality.py [--out DIR] [--tracks A,B]

Prints Markdown tables (they go into docs/dataset.md) and writes the datasets of the default
build into --out (default: a temporary folder).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace

import numpy as np

from racebench.dataset.build import BuildOptions, build_track, dataset_payload
from racebench.dataset.cleaning import raw_fix_mask
from racebench.dataset.files import load_expert_line, write_dataset
from racebench.dataset.quality import markdown_table
from racebench.dataset.sources import resolve_source
from racebench.harness.plugins import load_registry
from racebench.qss import solve_qss
from racebench.plugins.tracks.tum import TumTracks
from racebench.raceline import Raceline


def chord_deviation(lap) -> np.ndarray:
    """Distance (m) of each interpolated point from the chord between its neighbouring raw fixes."""
    raw = raw_fix_mask(lap)
    if raw is None:
        return np.zeros(0)
    idx = np.flatnonzero(raw)
    interp = np.flatnonzero(~raw)
    j = np.searchsorted(idx, interp)
    ok = (j > 0) & (j < len(idx))
    interp, j = interp[ok], j[ok]
    a, b = idx[j - 1], idx[j]
    p = np.column_stack([lap.x[interp], lap.y[interp]])
    pa = np.column_stack([lap.x[a], lap.y[a]])
    t = np.column_stack([lap.x[b], lap.y[b]]) - pa
    length = np.linalg.norm(t, axis=1)
    good = length > 0
    cross = np.abs((p - pa)[:, 0] * t[:, 1] - (p - pa)[:, 1] * t[:, 0])
    return 0.1 * cross[good] / length[good]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=None)
    ap.add_argument("--tracks", default="all")
    args = ap.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="expert-dataset-")
    sources = load_registry().telemetry_sources
    src, loc = resolve_source("f1-race", sources)
    names = src.tracks(loc) if args.tracks == "all" else args.tracks.split(",")
    tum = TumTracks()
    reg = load_registry()
    vehicle = reg.vehicles["f1"]
    base = BuildOptions()
    variants = {
        "default (raw, free σ, auto loss)": base,
        "all points (keep=all)": replace(base, keep="all"),
        "fixed σ = 0.1 m/unit": replace(base, scale="fixed"),
        "centre-line loss only": replace(base, loss="centerline"),
        "corridor loss only": replace(base, loss="corridor"),
        "smoothing cutoff 10 m": replace(base, smooth_m=10.0),
        "smoothing cutoff 80 m": replace(base, smooth_m=80.0),
        "clip into the corridor (no displacement)": replace(base, displacement_m=0.0),
    }
    rows: dict[str, list[dict]] = {v: [] for v in variants}
    timings, laptimes, chord = [], [], []
    for name in names:
        track = tum.load(name, 2.0)
        ses = src.session(name, loc)
        for lap in ses.timing["lap"]:
            chord.append(chord_deviation(ses.load_lap(ses.timing["driver"][0], int(lap))))
        for label, opts in variants.items():
            t0 = time.perf_counter()
            b = build_track(ses, track, opts)
            dt = time.perf_counter() - t0
            q = dict(b.quality)
            q["qss_gt_s"] = solve_qss(Raceline(track, b.result.average.d_m), vehicle).lap_time_s
            q["qss_mc_s"] = solve_qss(Raceline(track, np.clip(track.lines["tum-raceline"], -track.w_right_m,
                                                              track.w_left_m)), vehicle).lap_time_s
            q["smooth_change_m"] = float(np.sqrt(np.nanmean((b.result.average.d_m - b.result.average.d_raw_m)[
                b.result.average.measured] ** 2)))
            rows[label].append(q)
            if label.startswith("default"):
                timings.append((name, dt))
                cols, meta, laps = dataset_payload(b, opts)
                write_dataset(name, cols, meta, laps, out)
                gt = Raceline(track, load_expert_line(track, name, out))
                mc = Raceline(track, np.clip(track.lines["tum-raceline"], -track.w_right_m, track.w_left_m))
                laptimes.append((name, solve_qss(gt, vehicle).lap_time_s, solve_qss(mc, vehicle).lap_time_s,
                                 b.quality["share_bridged"], q["smooth_change_m"]))
        print(f"{name}: done", flush=True)

    print("\n## Quality per track (default build)\n")
    print(markdown_table(rows[next(iter(variants))]))
    print("\n## Variants (mean over tracks)\n")
    keys = ["residual_m", "border_residual_m", "share_points_outside", "share_expert_outside", "spread_m",
            "rmse_cl_m", "mae_cl_m", "rmse_mc_m", "mae_mc_m", "smooth_change_m", "qss_gt_s", "qss_mc_s"]
    print("| variant | " + " | ".join(keys) + " |")
    print("|---|" + "---|" * len(keys))
    for label, rs in rows.items():
        print(f"| {label} | " + " | ".join(f"{np.mean([r[k] for r in rs]):.3f}" for k in keys) + " |")
    print("\n## Centre-line vs corridor loss per track (default build's two candidates)\n")
    print("| track | CL: θ° | CL: border resid. | CL: spread | corridor: θ° | corridor: border resid. "
          "| corridor: spread | chosen |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows[next(iter(variants))]:
        c, k = r["losses"]["centerline"], r["losses"]["corridor"]
        print(f"| {r['track']} | {c['theta_deg']:.3f} | {c['border_residual_m']:.3f} | {c['spread_m']:.3f} | "
              f"{k['theta_deg']:.3f} | {k['border_residual_m']:.3f} | {k['spread_m']:.3f} | {r['loss']} |")
    dev = np.concatenate(chord)
    print(f"\nInterpolated points vs chord between raw fixes: median {np.median(dev):.3f} m, "
          f"p90 {np.percentile(dev, 90):.3f} m, p99 {np.percentile(dev, 99):.3f} m, max {dev.max():.2f} m "
          f"({len(dev)} points)")
    print("\n## Build time per track (default build, s)\n")
    print(" ".join(f"{n} {t:.1f}" for n, t in timings), f"| total {sum(t for _, t in timings):.1f}")
    print("\n## QSS lap time (f1 vehicle) on the expert line vs TUM's min-curvature line\n")
    print("| track | gt [s] | tum-raceline [s] | gt / tum | bridged | smoothing change RMS [m] |")
    print("|---|---|---|---|---|---|")
    for n, a, b, br, ch in laptimes:
        print(f"| {n} | {a:.2f} | {b:.2f} | {a / b:.3f} | {br:.1%} | {ch:.3f} |")
    print(f"\ndatasets → {out}")


if __name__ == "__main__":
    main()
