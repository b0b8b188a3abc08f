"""Minimum-curvature line on every TUM track: wall time, growth with N, and quality vs TUM's line.

    RACEBENCH_DATA=../shared/data python benchmarks/mincurv_speed.py [--write docs/mincurv.md]
        [--tracks Spielberg,Monza] [--step 2.0] [--plot docs/mincurv_spielberg.png --plot-track Spielberg]

Per track (f1 vehicle, its 2.5 m optimization width, the ``mc`` initializer's defaults):
- ``mc`` generation time through the plugin, first call and again (no state is kept between
  calls, so the two differ only by noise), IQP iterations, time in Clarabel; the same QP
  through cvxpy (DPP, compiled once per N: cold compiles, warm reuses) for comparison;
- QSS lap time on the MC line, on TUM's line and on the centre line;
- quality vs TUM's published line, inside TUM's own limits (the smallest clearance that line
  keeps to the borders on our grid): Σκ² on the same grid, ∫κ²ds of each line from its own
  points (grid-independent), RMSE of d(s) and RMS distance between the two lines; the same for
  Heilmeier's frozen-derivative model (``linearization="frozen"``, TUM's model); ∫κ²ds after
  the first QP and at the end (the IQP never lets it rise).
Growth with N: a power law fitted to time(N) over the 21 tracks, and over one track resampled
at several steps. ``--write`` replaces the block between the benchmark markers in the file.
"""

from __future__ import annotations

import argparse
import os
import re
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import Progress
from scipy.spatial import cKDTree

from racebench import mincurv as mc
from racebench.harness.machine import machine_info
from racebench.harness.plugins import load_registry
from racebench.tumdb import database_dir
from racebench.raceline import Raceline
from racebench.track import read_numeric_csv
from racebench.options import resolve

START, END = "<!-- mincurv-benchmark:start -->", "<!-- mincurv-benchmark:end -->"
console = Console(stderr=True)


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def dense_kappa_sq(xy: np.ndarray) -> float:
    """∫κ² ds of the closed chord-length spline through the points, 20 samples per segment."""
    spline, knots = mc.closed_spline(xy)
    u = np.linspace(0.0, knots[-1], 20 * len(xy), endpoint=False)
    d1, d2 = spline(u, 1), spline(u, 2)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
    return float(np.sum(kappa**2 * speed) * (u[1] - u[0]))


def rms_distance(a_xy: np.ndarray, b_xy: np.ndarray) -> float:
    """RMS of the distance from each point of a to the polyline b (densified 10×)."""
    b_next = np.roll(b_xy, -1, axis=0)
    t = np.linspace(0.0, 1.0, 10, endpoint=False)
    dense = (b_xy[:, None, :] * (1 - t)[None, :, None] + b_next[:, None, :] * t[None, :, None]).reshape(-1, 2)
    dist, _ = cKDTree(dense).query(a_xy)
    return float(np.sqrt(np.mean(dist**2)))


def fit_exponent(n, t) -> float:
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def track_row(reg, name: str, step: float, veh) -> dict:
    track = reg.track_providers["tum"].load(name, step)
    init, qss = reg.initializers["mc"], reg.solvers["qss"]
    mc._CACHE.clear()
    seed, t_cold = timed(init.generate, track, veh)
    t_warm = min(timed(init.generate, track, veh)[1] for _ in range(2))  # best of 2: load noise
    res = mc.min_curvature(track, veh.optimization_width_m)  # same solve, for its statistics
    mc._CACHE.clear()
    _, t_cvx_cold = timed(mc.min_curvature, track, veh.optimization_width_m, backend="cvxpy")
    cvx, t_cvx_warm = timed(mc.min_curvature, track, veh.optimization_width_m, backend="cvxpy")
    lap = {k: qss.solve(Raceline(track, d), veh, resolve(qss, {})).raceline.lap_time_s
           for k, d in (("mc", seed.d_m), ("tum", track.lines["tum-raceline"]), ("cl", np.zeros(track.n_points)))}

    # quality inside TUM's own limits
    d_tum = track.lines["tum-raceline"]
    clear = float(min(np.min(track.w_left_m - d_tum), np.min(track.w_right_m + d_tum)))
    limits = (-track.w_right_m + clear, track.w_left_m - clear)
    same = mc.min_curvature(track, 0.0, bounds_m=limits)
    frozen = mc.min_curvature(track, 0.0, bounds_m=limits, linearization="frozen")
    tum_kappa = mc.line_curvature(track, d_tum)
    tum_raw = read_numeric_csv(database_dir() / "racelines" / f"{name}.csv", n_cols=2)
    ours_xy = Raceline(track, same.d_m).xy
    objectives = [h["objective"] for h in same.history]
    # TUM's line goes where ours may not: 1 − d·κ_ref < min_spacing_ratio (mincurv.frame_bounds)
    frame = bool(np.any(1.0 - d_tum * track.kappa_radpm < mc.DEFAULT_MIN_SPACING_RATIO))
    return {
        "track": name, "n": track.n_points, "t_cold": t_cold, "t_warm": t_warm,
        "iters": res.iterations, "converged": res.converged, "t_qp": res.timings_s["qp"],
        "qp_per_iter": res.timings_s["qp"] / res.iterations,
        "ipm_per_qp": sum(h["qp_iterations"] for h in res.history) / res.iterations,
        "t_per_ipm": res.timings_s["qp"] / sum(h["qp_iterations"] for h in res.history),
        "t_cvx_cold": t_cvx_cold, "t_cvx_warm": t_cvx_warm,
        "cvx_diff": float(np.max(np.abs(cvx.d_m - res.d_m))),
        "lap_mc": lap["mc"], "lap_tum": lap["tum"], "lap_cl": lap["cl"],
        "clear": clear, "same_iters": same.iterations, "ks_ours": mc.curvature_cost(same.kappa_radpm),
        "same_converged": same.converged, "obj_first": objectives[1], "obj_final": objectives[-1],
        "monotone": all(b <= a for a, b in zip(objectives, objectives[1:])),
        "ik_frozen": dense_kappa_sq(Raceline(track, frozen.d_m).xy),
        "ks_frozen": mc.curvature_cost(frozen.kappa_radpm),
        "rmse_frozen": float(np.sqrt(np.mean((frozen.d_m - d_tum) ** 2))),
        "lap_same": qss.solve(Raceline(track, same.d_m), veh, {}).raceline.lap_time_s,
        "lap_frozen": qss.solve(Raceline(track, frozen.d_m), veh, {}).raceline.lap_time_s,
        "ks_tum": mc.curvature_cost(tum_kappa), "ik_ours": dense_kappa_sq(ours_xy),
        "ik_tum": dense_kappa_sq(tum_raw), "rmse_d": float(np.sqrt(np.mean((same.d_m - d_tum) ** 2))),
        "rms_dist": rms_distance(ours_xy, tum_raw), "frame": frame, "kmax_ours": float(np.abs(same.kappa_radpm).max()),
    }


def scaling(reg, name: str, steps, veh) -> list[dict]:
    rows = []
    base = reg.track_providers["tum"].load(name, 2.0)
    for step in steps:
        track = base.resampled(step)
        mc._CACHE.clear()
        res, t_cold = timed(mc.min_curvature, track, veh.optimization_width_m)
        t_warm = timed(mc.min_curvature, track, veh.optimization_width_m)[1]
        ipm = sum(h["qp_iterations"] for h in res.history)
        rows.append({"step": step, "n": track.n_points, "t_cold": t_cold, "t_warm": t_warm,
                     "iters": res.iterations, "qp_per_iter": res.timings_s["qp"] / res.iterations,
                     "ipm_per_qp": ipm / res.iterations, "t_per_ipm": res.timings_s["qp"] / ipm})
    return rows


def machine() -> str:
    info = machine_info()
    return (f"{info['cpu_count']} cores ({info['cpu']}), Python {info['python']}, "
            f"clarabel {info['version_clarabel']}, cvxpy {info['version_cvxpy']}")


def render(rows, scale, scale_track, step, load_before, load_after) -> str:
    n = np.array([r["n"] for r in rows], float)
    cold = np.array([r["t_cold"] for r in rows])
    warm = np.array([r["t_warm"] for r in rows])
    per_qp = np.array([r["qp_per_iter"] for r in rows])
    per_ipm = np.array([r["t_per_ipm"] for r in rows])
    cvx_w = np.array([r["t_cvx_warm"] for r in rows])
    cvx_c = np.array([r["t_cvx_cold"] for r in rows])
    out = [
        f"Machine: {machine()}. Load average (1 min) {load_before:.2f} before, {load_after:.2f} after "
        f"({'loaded: other jobs were running' if max(load_before, load_after) > 0.5 else 'idle'}). "
        f"Step {step} m, vehicle f1 (2.5 m optimization width), `mc` defaults.",
        "",
        f"**`mc` generation time over {len(rows)} tracks:** first call mean {cold.mean():.3f} s, max "
        f"{cold.max():.3f} s; again (best of 2) mean {warm.mean():.3f} s, max {warm.max():.3f} s. "
        f"IQP iterations mean {np.mean([r['iters'] for r in rows]):.1f}, max {max(r['iters'] for r in rows)}, "
        f"all converged: {all(r['converged'] for r in rows)}. Same QPs through cvxpy: cold (compiles the "
        f"DPP problem for this N) mean {cvx_c.mean():.3f} s ({cvx_c.mean() / cold.mean():.1f}× the direct "
        f"Clarabel API), warm mean {cvx_w.mean():.3f} s ({cvx_w.mean() / warm.mean():.1f}×), "
        f"max |Δd| between the two {max(r['cvx_diff'] for r in rows):.1e} m.",
        "",
        f"**Growth with N:** over the tracks, time ∝ N^{fit_exponent(n, warm):.2f} (warm total, which "
        f"also depends on the IQP iteration count), time per QP ∝ N^{fit_exponent(n, per_qp):.2f}, time per "
        f"Clarabel iteration ∝ N^{fit_exponent(n, per_ipm):.2f}; {scale_track} resampled: time per QP ∝ "
        f"N^{fit_exponent([r['n'] for r in scale], [r['qp_per_iter'] for r in scale]):.2f}, per Clarabel iteration ∝ "
        f"N^{fit_exponent([r['n'] for r in scale], [r['t_per_ipm'] for r in scale]):.2f}, total ∝ "
        f"N^{fit_exponent([r['n'] for r in scale], [r['t_warm'] for r in scale]):.2f}.",
        "",
        "cold: first call for this N; warm: the same again (best of 2; Clarabel keeps nothing between "
        "calls, so the two differ by noise; cvxpy: compiled problem reused, 1 call). "
        "QP s: mean Clarabel time per QP; ipm: Clarabel iterations per QP. Laps: QSS (f1) on the MC line, "
        "on TUM's line and on the centre line.",
        "",
        "| track | N | cold s | warm s | IQP it | QP s | ipm | cvxpy warm s | lap MC s | lap TUM s | lap CL s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        out.append(f"| {r['track']} | {r['n']} | {r['t_cold']:.3f} | {r['t_warm']:.3f} | {r['iters']}"
                   f"{'' if r['converged'] else '*'} | {r['qp_per_iter']:.4f} | {r['ipm_per_qp']:.0f} | {r['t_cvx_warm']:.3f} | "
                   f"{r['lap_mc']:.2f} | {r['lap_tum']:.2f} | {r['lap_cl']:.2f} |")
    out += [
        "",
        f"Scaling on {scale_track} (one track resampled):",
        "",
        "| step m | N | cold s | warm s | IQP it | QP s | ipm | s per ipm it |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in scale:
        out.append(f"| {r['step']} | {r['n']} | {r['t_cold']:.3f} | {r['t_warm']:.3f} | {r['iters']} | "
                   f"{r['qp_per_iter']:.4f} | {r['ipm_per_qp']:.0f} | {r['t_per_ipm']:.2e} |")
    better = sum(r["ks_ours"] <= r["ks_tum"] for r in rows)
    better_i = sum(r["ik_ours"] <= r["ik_tum"] for r in rows)
    better_f = sum(r["ik_ours"] <= r["ik_frozen"] * (1 + 1e-9) for r in rows)
    regular = [r for r in rows if not r["frame"]]
    out += [
        "",
        "Quality inside TUM's own limits (clearance c = the smallest distance TUM's line keeps to a "
        "border on our grid; negative: it leaves our track somewhere). Ours: the default objective "
        "(∫κ²ds, exact linearization); frozen: Heilmeier's model (TUM's). Σκ²: on the track grid, all "
        "lines' curvature from the same chord-length spline. ∫κ²ds: each line from its own points "
        "(ours: our grid points, TUM: its CSV), independent of the grid. 1st QP / final: our objective "
        "(∫κ²ds by Simpson's rule) after the first QP and at the end. † TUM's line goes where ours "
        "may not: closer to the reference line's centre of curvature than 1 − d·κ_ref = 0.5 "
        "(`min_spacing_ratio`, see Formulation), so ours has less room there than TUM's. "
        "Laps: QSS (f1) on each line.",
        "",
        f"∫κ²ds ours ≤ TUM's on {better_i}/{len(rows)} tracks, ≤ frozen's on {better_f}/{len(rows)}; "
        f"Σκ² (grid) ours ≤ TUM's on {better}/{len(rows)}; "
        f"IQP converged on {sum(r['same_converged'] for r in rows)}/{len(rows)}, cost never rose on "
        f"{sum(r['monotone'] for r in rows)}/{len(rows)}, final ≤ 1st QP on "
        f"{sum(r['obj_final'] <= r['obj_first'] for r in rows)}/{len(rows)}; "
        f"RMSE of d vs TUM: ours mean {np.mean([r['rmse_d'] for r in rows]):.2f} m (median "
        f"{np.median([r['rmse_d'] for r in rows]):.2f} m), frozen mean "
        f"{np.mean([r['rmse_frozen'] for r in rows]):.2f} m; on the {len(regular)} tracks without †: ours "
        f"{np.mean([r['rmse_d'] for r in regular]):.2f} m, frozen {np.mean([r['rmse_frozen'] for r in regular]):.2f} m. "
        f"QSS lap ours − frozen: mean {np.mean([r['lap_same'] - r['lap_frozen'] for r in rows]):+.2f} s, "
        f"ours − TUM: mean {np.mean([r['lap_same'] - r['lap_tum'] for r in rows]):+.2f} s.",
        "",
        "| track | c m | IQP it | 1st QP | final | ∫κ²ds ours | frozen | TUM | Σκ² ours | frozen | TUM "
        "| RMSE d m | frozen | RMS dist m | lap ours s | frozen | TUM |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        out.append(f"| {r['track']}{' †' if r['frame'] else ''} | {r['clear']:.2f} | {r['same_iters']}"
                   f"{'' if r['same_converged'] else '*'} | {r['obj_first']:.4f} | {r['obj_final']:.4f} | {r['ik_ours']:.4f} | "
                   f"{r['ik_frozen']:.4f} | {r['ik_tum']:.4f} | {r['ks_ours']:.4f} | {r['ks_frozen']:.4f} | "
                   f"{r['ks_tum']:.4f} | {r['rmse_d']:.2f} | {r['rmse_frozen']:.2f} | {r['rms_dist']:.2f} | "
                   f"{r['lap_same']:.2f} | {r['lap_frozen']:.2f} | {r['lap_tum']:.2f} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=2.0)
    ap.add_argument("--tracks", default="", help="comma-separated TUM names (default: all)")
    ap.add_argument("--scale-track", default="Spa")
    ap.add_argument("--scale-steps", default="4,2,1")
    ap.add_argument("--write", type=Path, help="replace the benchmark block in this markdown file")
    ap.add_argument("--plot", type=Path, help="PNG of --plot-track with the MC and TUM lines")
    ap.add_argument("--plot-track", default="Spielberg")
    ap.add_argument("--plot-zoom", default="1250,1600", help="s0,s1 [m] drawn enlarged too ('' for none)")
    args = ap.parse_args()
    reg = load_registry()
    veh = reg.vehicle("f1")
    names = [t for t in args.tracks.split(",") if t] or reg.track_providers["tum"].names()
    load_before = os.getloadavg()[0]
    rows = []
    with Progress(console=console) as bar:
        task = bar.add_task("mincurv on TUM tracks", total=len(names))
        for name in names:
            rows.append(track_row(reg, name, args.step, veh))
            bar.update(task, advance=1, description=f"{name}: {rows[-1]['t_warm']:.2f} s")
    scale = scaling(reg, args.scale_track, [float(s) for s in args.scale_steps.split(",")], veh)
    load_after = os.getloadavg()[0]
    text = render(rows, scale, args.scale_track, args.step, load_before, load_after)
    print(text)
    if args.write:
        doc = args.write.read_text()
        block = f"{START}\n{text}\n{END}"
        if START not in doc:
            raise SystemExit(f"{args.write}: no {START} marker")
        args.write.write_text(re.sub(re.escape(START) + ".*?" + re.escape(END), lambda _: block, doc, flags=re.S))
        console.print(f"wrote {args.write}")
    if args.plot:
        from racebench.harness.plots import plot_lines

        track = reg.track_providers["tum"].load(args.plot_track, args.step)
        d_mc = reg.initializers["mc"].generate(track, veh).d_m
        plot_lines(track, {"mc (ours)": d_mc, "tum-raceline": track.lines["tum-raceline"]}, args.plot,
                   title=f"{args.plot_track}: minimum-curvature line (f1, 2.5 m) and TUM's published line",
                   zoom_s_m=tuple(float(v) for v in args.plot_zoom.split(",")) if args.plot_zoom else None)
        console.print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
