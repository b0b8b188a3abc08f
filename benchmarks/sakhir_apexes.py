"""Why the f1-2026 apex speeds at Sakhir stay off: the car's grip, or the line? (docs/vehicles.md)

    python benchmarks/sakhir_apexes.py [--vehicle f1-2026] [--step 6] [--out DIR]

Four measurements against the fastest representative lap of the 2026 Sakhir test, printed as
Markdown:

1. **Grip envelope.** The real car's lateral acceleration by speed (90th percentile of |acc_y|
   over VER's ten fastest laps that cover the circuit) against the model's steady-state lateral
   limit (``racebench.calibration.envelope``, as ``bench calibrate --target trace`` reports it).
2. **Grip sweep on the TUM map.** mintime (seed mc) with μ and c_l·A moved away from the fitted
   values, and with more of the track's width allowed (the optimization width, i.e. how far the
   car's centre stays from the border, down to the 0.5 m beyond the line that track limits
   allow): if the apex errors move together, no such car brings them all inside ±10 % once
   their spread (largest minus smallest error) exceeds 20 points.
3. **The driver's corridor.** mintime confined to ±c m around the driver's own path (the
   session's expert line, built with ``racebench.dataset`` from the same telemetry): with the
   line pinned near the real one, what is left is the car.
4. **Where the driver leaves the map**, per apex, and the TUM map **widened** to where the
   driver went (borders moved out, never in).

14 solves, about 10 minutes on a 2-core machine at a 6 m step.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.ndimage import maximum_filter1d, uniform_filter1d

from racebench.calibration.compare import compare_traces, speed_at_real_samples
from racebench.calibration.envelope import lap_grip_bands
from racebench.calibration.params import lookup, set_values
from racebench.calibration.targets import TESTING_SOURCE, fastest_covering_laps, fit_line, testing_laps, trace_target
from racebench.data import find_data
from racebench.dataset.build import BuildOptions, build_and_write
from racebench.dataset.files import read_dataset
from racebench.dataset.sources import resolve_source
from racebench.dataset.registration import Transform
from racebench.harness.machine import machine_info
from racebench.harness.plugins import load_registry
from racebench.mincurv import min_curvature
from racebench.options import resolve
from racebench.plugins.solvers.mintime import MintimeSolver
from racebench.raceline import Raceline
from racebench.track import Track
from racebench.tumdb import load_track

SWEEP = ("mu=1.5", "", "mu=1.9", "mu=2.1", "cl_m2=6.5", "mu=1.5,cl_m2=6.5")
WIDTHS_M = (1.0, -1.0)
"""optimization widths for the track-limits rows: the car's centre 0.5 m inside the border (wheels on
the line), and 0.5 m beyond it (the most F1 track limits allow: one tyre still on the line)."""
CORRIDORS_M = (0.5, 1.5, 3.0)
WIDENED = ("", "mu=1.6")


def with_changes(vehicle, spec: str):
    for item in filter(None, spec.split(",")):
        name, value = item.split("=")
        vehicle = set_values(vehicle, [lookup(name)], [float(value)])
    return vehicle


def apex_errors(target, line: Raceline):
    v = speed_at_real_samples(line.s_line_m, line.v_mps, line.length_m, target.distance_m)
    return compare_traces(target.distance_m, target.v_mps, v, target.lap_time_s, line.lap_time_s)


def driver_corridor(width_m: float, corridor_m: float, folder: Path) -> Track:
    """A track whose reference is the driver's registered 2026 path, ±corridor_m for the car's centre."""
    if read_dataset("Sakhir", folder) is None:  # as `bench dataset build --source tracinginsights --smooth 20`
        source, location = resolve_source("tracinginsights", load_registry().telemetry_sources)
        build_and_write("Sakhir", source, location, BuildOptions(smooth_m=20.0, driver="VER", session="Practice 1"), folder)
    cols = read_dataset("Sakhir", folder).columns
    w = np.full(len(cols["x_race_m"]), corridor_m + width_m / 2)
    return Track.from_points(cols["x_race_m"], cols["y_race_m"], w, w, name=f"Sakhir driver ±{corridor_m:g} m",
                             step_m=2.0, smoothing_m=20.0)


def outside_map(folder: Path, target, apexes, window_m: float = 150.0) -> list[str]:
    """Per apex: how much of the driver's registered path (all laps of the session's expert line)
    lies outside the TUM map's borders within ±window_m of it. The apex is placed on the map by
    registering the representative lap with the dataset's own transform."""
    ds = read_dataset("Sakhir", folder)
    tr = load_track("Sakhir", 2.0)
    transform = Transform(**{k: ds.meta["registration"]["transform"][k] for k in ("theta_rad", "tx_m", "ty_m", "scale")})
    lap = int(target.source.rsplit(" ", 1)[1])
    tel = json.loads((find_data(TESTING_SOURCE) / "Practice 1" / "VER" / f"{lap}_tel.json").read_text())["tel"]
    xy = transform.apply(np.column_stack([tel["x"], tel["y"]]))
    s_lap, _ = tr.to_frenet(xy[:, 0], xy[:, 1], path=True)
    dist = np.asarray(tel["distance"], float) - tel["distance"][0]
    s, d = ds.laps["s_m"], ds.laps["d_m"]
    beyond = np.maximum(d - tr.interp(tr.w_left_m, s), 0) + np.maximum(-tr.interp(tr.w_right_m, s) - d, 0)
    rows = []
    for a in apexes:
        s_apex = float(s_lap[np.argmin(np.abs(dist - a.distance_m))])
        near = np.abs((s - s_apex + tr.length_m / 2) % tr.length_m - tr.length_m / 2) <= window_m
        out = beyond[near] > 0
        rows.append(f"| {a.distance_m:.0f} | {s_apex:.0f} | {out.mean():.0%} | {beyond[near].max():.2f} |")
    return rows


def widened_map(folder: Path, half_width_m: float) -> Track:
    """The TUM map with each border moved out, where the driver's registered points went beyond
    it, to the furthest point plus ``half_width_m`` (maximum over ±15 m, then a 30 m moving
    average); a border is never moved in."""
    tr = load_track("Sakhir", 2.0)
    laps = read_dataset("Sakhir", folder).laps
    i = np.round(laps["s_m"] / tr.step_m).astype(int) % tr.n_points
    need_left, need_right = np.zeros(tr.n_points), np.zeros(tr.n_points)
    np.maximum.at(need_left, i, laps["d_m"] + half_width_m)
    np.maximum.at(need_right, i, -laps["d_m"] + half_width_m)
    window = int(round(30.0 / tr.step_m)) | 1
    spread = lambda a: uniform_filter1d(maximum_filter1d(a, window, mode="wrap"), window, mode="wrap")  # noqa: E731
    return Track.from_grid(tr.x_m, tr.y_m, np.maximum(tr.w_right_m, spread(need_right)),
                           np.maximum(tr.w_left_m, spread(need_left)), length_m=tr.length_m, name="Sakhir widened")


def row(label: str, res, cmp) -> str:
    if cmp is None:
        return f"| {label} | {res.status} | | | | |"
    errs = [a.error for a in cmp.apexes if a.kind in ("slow", "medium")]
    inside = sum(abs(e) <= 0.10 for e in errs)
    cells = " | ".join(f"{a.error:+.1%}" for a in cmp.apexes)
    return (f"| {label} | {res.iterations} | {cmp.lap_error:+.1%} | {cmp.top_error:+.1%} | {cells} | "
            f"{inside}/{len(errs)} | {100 * (max(errs) - min(errs)):.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vehicle", default="f1-2026")
    ap.add_argument("--step", default="6")
    ap.add_argument("--out", type=Path, default=None, help="where the driver's expert line is built (default: a temporary folder)")
    args = ap.parse_args()
    reg = load_registry()
    base, f1 = reg.vehicle(args.vehicle), reg.vehicle("f1")
    target = trace_target("Sakhir", base.optimization_width_m)

    print(f"## 1. Lateral grip: the real car against the model\n\n{target.source}; real: 90th percentile of |acc_y| "
          f"over VER's ten fastest laps that cover the circuit.\n")
    print(f"| speed km/h | samples | real p90 g | {base.name} limit g | f1 limit g |\n|---|---|---|---|---|")
    laps = fastest_covering_laps(testing_laps(), target.line.length_m)
    for b, b1 in zip(lap_grip_bands(laps, base), lap_grip_bands(laps, f1)):
        print(f"| {b.low_kmh:.0f}–{b.high_kmh:.0f} | {b.samples} | {b.real_g:.2f} | {b.model_g:.2f} | {b1.model_g:.2f} |")

    solver = MintimeSolver()
    opts = resolve(solver, {"step_m": args.step})
    heads = None

    def table_head(cmp) -> str:
        apexes = " | ".join(f"{a.distance_m:.0f} m ({a.real_kmh:.0f})" for a in cmp.apexes)
        return (f"| case | iterations | lap | top | {apexes} | within 10 % | spread (points) |\n"
                "|---|---|---|---|" + "---|" * len(cmp.apexes) + "---|---|")

    print(f"\n## 2. Grip sweep on the TUM map (mintime, {args.step} m, seed mc)\n")
    print(f"Apex columns: distance on the real lap (real km/h); cells: model/real − 1. {base.name} fitted: "
          f"μ {base.mu:.3f}, c_l·A {lookup('cl_m2').get(base):.2f} m².\n")
    for spec in SWEEP:
        veh = with_changes(base, spec)
        res = solver.solve(fit_line("Sakhir", veh.optimization_width_m, 2.0), veh, opts)
        cmp = apex_errors(target, res.raceline) if res.raceline is not None else None
        if heads is None and cmp is not None:
            heads = table_head(cmp)
            print(heads)
        print(row(spec or f"{base.name} as fitted", res, cmp), flush=True)

    for width in WIDTHS_M:
        veh = replace(base, optimization_width_m=width)
        res = solver.solve(fit_line("Sakhir", max(width, 0.5), 2.0), veh, opts)
        cmp = apex_errors(target, res.raceline) if res.raceline is not None else None
        print(row(f"optimization width {width:g} m (track limits, not {base.optimization_width_m:g} m)", res, cmp), flush=True)

    print(f"\n## 3. In the driver's corridor (mintime, {args.step} m, {base.name} as fitted)\n")
    print("The reference line is the driver's registered path (9-lap expert line of the same session); the "
          "car's centre may deviate ±c from it.\n")
    print(heads)
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.out or Path(tmp)
        for c in CORRIDORS_M:
            track = driver_corridor(base.optimization_width_m, c, folder)
            res = solver.solve(Raceline(track, np.zeros(track.n_points)), base, opts)
            cmp = apex_errors(target, res.raceline) if res.raceline is not None else None
            print(row(f"±{c:g} m", res, cmp), flush=True)
        track = driver_corridor(f1.optimization_width_m, CORRIDORS_M[0], folder)
        res = solver.solve(Raceline(track, np.zeros(track.n_points)), f1, opts)
        cmp = apex_errors(target, res.raceline) if res.raceline is not None else None
        print(row(f"±{CORRIDORS_M[0]:g} m, f1 (grip near the real envelope)", res, cmp), flush=True)
        print("\n## 4. Where the driver's path leaves the TUM map\n\nRegistered points of the session's "
              "expert-line laps within ±150 m of each apex (map position of the apex from the representative lap):\n")
        print("| apex at m | map s m | points outside the borders | furthest beyond m |\n|---|---|---|---|")
        print("\n".join(outside_map(folder, target, cmp.apexes)))

        print(f"\n## 5. The TUM map widened to where the driver went (mintime, {args.step} m, seed mc on the widened map)\n")
        print("Each border moved out to the driver's furthest registered point plus half the optimization width "
              "(over ±15 m, smoothed over 30 m), never in.\n")
        print(heads)
        wide = widened_map(folder, base.optimization_width_m / 2)
        for spec in WIDENED:
            veh = with_changes(base, spec)
            seed = Raceline(wide, min_curvature(wide, veh.optimization_width_m).d_m)
            res = solver.solve(seed, veh, opts)
            cmp5 = apex_errors(target, res.raceline) if res.raceline is not None else None
            print(row(spec or f"{base.name} as fitted", res, cmp5), flush=True)
    info = machine_info()
    print(f"\nMachine: {info['cpu']}, {info['cpu_count']} cores, Python {info['python']}, CasADi {info['version_casadi']}; "
          f"mintime at a {args.step} m step, other options default.")


if __name__ == "__main__":
    main()
