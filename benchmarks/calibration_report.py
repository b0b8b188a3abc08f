"""Tables and the speed-trace plot of docs/vehicles.md from calibration_mintime.py's output.

    python benchmarks/calibration_report.py RUNS.jsonl [--held Monza,Spielberg,Silverstone]
        [--vehicle f1] [--trace RUNS_2026.jsonl --trace-vehicle f1-2026] [--png docs/x.png]

Prints the predicted-against-real table (qss-type calibration profile on the mc line and the
mintime optimum) and, for a trace run on Sakhir, the lap/top/apex comparison.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from racebench.calibration.compare import compare_traces, speed_at_real_samples
from racebench.qss_axles import lap_time_s, lateral_limit_g
from racebench.calibration.plot import plot_traces
from racebench.calibration.targets import race_target, trace_target
from racebench.harness.plugins import load_registry


def lap_table(rows: list[dict], vehicle, held: set[str]) -> str:
    out = ["| track | set | real race lap s | calibration profile s | ratio | mintime s | mintime / real | iterations | status | v max km/h | v min km/h |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    ratios = []
    for r in sorted(rows, key=lambda r: r["track"]):
        prof = lap_time_s(race_target(r["track"], vehicle.optimization_width_m).line, vehicle)
        ratios.append(r["ratio"])
        out.append(f"| {r['track']} | {'held out' if r['track'] in held else 'fit'} | {r['real_s']:.3f} | {prof:.3f} | "
                   f"{prof / r['real_s']:.3f} | {r['lap_s']:.3f} | **{r['ratio']:.3f}** | {r['iterations']} | "
                   f"{r['solver_status']} | {r['vmax_kmh']:.0f} | {r['vmin_kmh']:.0f} |")
    inside = sum(0.88 <= x <= 1.0 for x in ratios)
    out.append("")
    out.append(f"mintime / real: median {np.median(ratios):.3f}, within 0.88–1.00 on {inside} of {len(ratios)} circuits; "
               f"lateral limit of the profile's axle model: "
               + ", ".join(f"{lateral_limit_g(vehicle, v / 3.6):.2f} g at {v} km/h" for v in (80, 150, 250, 300)))
    return "\n".join(out)


def trace_table(npz: Path, vehicle) -> tuple[str, tuple]:
    t = trace_target("Sakhir", vehicle.optimization_width_m)
    data = np.load(npz)
    s, v = data["s"], data["v"]
    length = s[-1] + (s[-1] - s[-2])
    v_model = speed_at_real_samples(s, v, length, t.distance_m)
    runs = npz.with_name(npz.stem.rsplit("_", 1)[0] + ".jsonl")  # the solver's own lap time, if recorded
    laps = [json.loads(x)["lap_s"] for x in runs.read_text().splitlines() if x.strip() and '"Sakhir"' in x] \
        if runs.is_file() else []
    lap = laps[-1] if laps else float(np.sum(2 * np.diff(np.append(s, length)) / (v + np.roll(v, -1))))
    c = compare_traces(t.distance_m, t.v_mps, v_model, t.lap_time_s, lap)
    rows = [f"lap {c.real_lap_s:.3f} s real, {c.model_lap_s:.3f} s mintime ({c.lap_error:+.1%}); top speed "
            f"{c.real_top_kmh:.0f} km/h real, {c.model_top_kmh:.0f} km/h ({c.top_error:+.1%})", "",
            "| apex at m | kind | real km/h | mintime km/h | error |", "|---|---|---|---|---|"]
    rows += [f"| {a.distance_m:.0f} | {a.kind} | {a.real_kmh:.0f} | {a.model_kmh:.0f} | {a.error:+.1%} |" for a in c.apexes]
    return "\n".join(rows), (t.distance_m, v_model, t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", type=Path)
    ap.add_argument("--held", default="Monza,Spielberg,Silverstone")
    ap.add_argument("--vehicle", default="f1")
    ap.add_argument("--trace", type=Path, default=None, help="npz of a mintime Sakhir run of the trace vehicle")
    ap.add_argument("--trace-vehicle", default="f1-2026")
    ap.add_argument("--lap-npz", type=Path, default=None, help="npz of the lap vehicle's mintime Sakhir run")
    ap.add_argument("--png", type=Path, default=None)
    a = ap.parse_args()
    reg = load_registry()
    veh = reg.vehicle(a.vehicle)
    rows = [json.loads(x) for x in a.runs.read_text().splitlines() if x.strip()]
    rows = [r for r in rows if r.get("lap_s")]
    print(lap_table(rows, veh, set(a.held.split(","))))
    if a.trace:
        veh26 = reg.vehicle(a.trace_vehicle)
        text, (d, v26, t) = trace_table(a.trace, veh26)
        print("\n" + text)
        if a.png:
            traces = {f"real: {t.source}": (t.distance_m, t.v_mps), f"{veh26.name} mintime": (d, v26)}
            if a.lap_npz:
                text_f1, (_, v_f1, _) = trace_table(a.lap_npz, veh)
                print(f"\n{veh.name} on the 2026 test trace:\n" + text_f1)
                traces[f"{veh.name} mintime (2025 car)"] = (d, v_f1)
            print(plot_traces(a.png, traces, "Sakhir: mintime optimum against the fastest 2026 test lap"))


if __name__ == "__main__":
    main()
