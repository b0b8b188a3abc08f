"""Seeds that carry the solver's own state (issue 25): coarse-to-fine with multipliers and a setup sweep.

    python benchmarks/warm_starts.py [--track Spielberg] [--step 3] [--coarse 6,12]
                                     [--cla 4.5:6.5:0.25] [--parts coarse,sweep,floor]
                                     [--primal-too]

``f1`` car, TUM database, the solver as ``bench run`` calls it (``solve_mintime``, verify off).
Prints one Markdown table per part, with the machine and the load average beside it:

- **floor**: a cold solve, then the same problem warm-started from its own stored solution
  (mapped through :mod:`racebench.mintime.warm` like any other source);
- **coarse**: a cold fine solve against ``coarse_step_m`` = each of ``--coarse``, the coarse
  solution handed on with its multipliers (``regrid_multipliers``, the default: IPOPT's warm
  start at μ₀ = 1e-4) and, with ``--primal-too``, its primal values only (μ₀ = bound push = 1e-3);
- **sweep**: c_l·A over ``--cla`` (front/rear balance kept): every point cold, then the chain —
  the first point cold, each further one warm-started from its finished neighbour. Each lap is
  compared with its own cold solve.
Timings depend on load; iterations do not.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if "RACEBENCH_DATA" not in os.environ and (REPO.parent / "shared" / "data").is_dir():
    os.environ["RACEBENCH_DATA"] = str(REPO.parent / "shared" / "data")

from racebench.harness.machine import machine_info  # noqa: E402
from racebench.mintime.config import OPTIONS, config_from_values  # noqa: E402
from racebench.mintime.solve import solve_mintime  # noqa: E402
from racebench.mintime.warm import stored_solution  # noqa: E402
from racebench.options import defaults  # noqa: E402
from racebench.plugins.tracks.tum import TumTracks  # noqa: E402
from racebench.raceline import Raceline  # noqa: E402
from racebench.vehicle import load_vehicle, parameter_hash  # noqa: E402

VEHICLES = REPO / "racebench" / "plugins" / "vehicles"
RHO_HALF = 0.5 * 1.225
"""0.5·ρ [kg/m³]: lift coefficient [kg/m] = 0.5·ρ·c_l·A."""


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def config(vehicle, step_m: float, **extra):
    values = {**defaults(OPTIONS), "step_m": step_m, "verify": False, **extra}
    return config_from_values(values, vehicle)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def with_cla(car, cla_m2: float):
    """The car with c_l·A = ``cla_m2``, its front/rear balance kept."""
    total = car.lift_coeff_front_kgpm + car.lift_coeff_rear_kgpm
    front = car.lift_coeff_front_kgpm / total
    lift = RHO_HALF * cla_m2
    return replace(car, name=f"{car.name}[cl_a={cla_m2:g}]", lift_coeff_front_kgpm=front * lift,
                   lift_coeff_rear_kgpm=(1.0 - front) * lift)


def floor(track, car, step_m: float) -> list[str]:
    line = Raceline(track, np.zeros(track.n_points))
    cold, t_cold = timed(lambda: solve_mintime(line, car, config(car, step_m)))
    stored = stored_solution(cold.transcription, cold.solution, parameter_hash(car))
    warm, t_warm = timed(lambda: solve_mintime(line, car, config(car, step_m), guess=stored))
    return ["| start | iterations | wall [s] | lap [s] |", "|---|---|---|---|",
            f"| cold (centerline, geometry seed) | {cold.solution.iterations} | {t_cold:.1f} | {cold.solution.lap_time_s:.4f} |",
            f"| warm from its own stored solution | {warm.solution.iterations} | {t_warm:.1f} | {warm.solution.lap_time_s:.4f} |"]


def coarse_part(track, car, step_m: float, coarse_steps: list[float], primal_too: bool = False) -> list[str]:
    line = Raceline(track, np.zeros(track.n_points))
    cold, t_cold = timed(lambda: solve_mintime(line, car, config(car, step_m)))
    rows = ["| solve | coarse iterations | fine iterations | wall [s] | × cold | lap [s] | θ₀ | μ₀ |",
            "|---|---|---|---|---|---|---|---|",
            f"| cold {step_m:g} m | | {cold.solution.iterations} | {t_cold:.1f} | 1.00 | {cold.solution.lap_time_s:.4f} | "
            f"{cold.initial_violation:.2g} | {cold.start_mu_init:g} |"]
    variants = [("with multipliers", True)] + ([("primal only", False)] if primal_too else [])
    for c, (label, mult) in ((c, v) for c in coarse_steps for v in variants):
        run, t = timed(lambda: solve_mintime(line, car, config(car, step_m, coarse_step_m=c, regrid_multipliers=mult)))
        rows.append(f"| coarse {c:g} m → {step_m:g} m, {label} | {run.coarse.iterations} | "
                    f"{run.solution.iterations} | {t:.1f} | {t / t_cold:.2f} | {run.solution.lap_time_s:.4f} | "
                    f"{run.initial_violation:.2g} | {run.start_mu_init:g} |")
        print(rows[-1], f"({load()})", file=sys.stderr, flush=True)
    return rows


def sweep_part(track, car, step_m: float, values: list[float]) -> list[str]:
    line = Raceline(track, np.zeros(track.n_points))
    cars = [with_cla(car, v) for v in values]
    cold = [timed(lambda c=c: solve_mintime(line, c, config(c, step_m))) for c in cars]
    chain, previous = [], None
    for c in cars:
        run, t = timed(lambda c=c: solve_mintime(line, c, config(c, step_m), guess=previous))
        chain.append((run, t))
        previous = stored_solution(run.transcription, run.solution, parameter_hash(c))
    rows = ["| c_l·A [m²] | cold: iterations | cold: wall [s] | cold: lap [s] | chain: iterations | chain: wall [s] | θ₀ | μ₀ | lap − cold [s] |",
            "|---|---|---|---|---|---|---|---|---|"]
    for v, (cr, ct), (wr, wt) in zip(values, cold, chain):
        rows.append(f"| {v:g} | {cr.solution.iterations} | {ct:.1f} | {cr.solution.lap_time_s:.4f} | "
                    f"{wr.solution.iterations} | {wt:.1f} | {wr.initial_violation:.2g} | {wr.start_mu_init:g} | "
                    f"{wr.solution.lap_time_s - cr.solution.lap_time_s:+.1e} |")
    t_cold = sum(t for _, t in cold)
    t_chain = sum(t for _, t in chain)
    one = np.median([t for _, t in cold])
    rows.append(f"| **total** | {sum(r.solution.iterations for r, _ in cold)} | {t_cold:.1f} | | "
                f"{sum(r.solution.iterations for r, _ in chain)} | {t_chain:.1f} | | | "
                f"max {max(abs(w.solution.lap_time_s - c.solution.lap_time_s) for (c, _), (w, _) in zip(cold, chain)):.1e} |")
    rows.append(f"\nchain: {t_chain / one:.2f}× the median cold solve ({one:.1f} s); 9 cold solves: {t_cold / one:.2f}×")
    return rows


def parse_range(text: str) -> list[float]:
    lo, hi, step = (float(x) for x in text.split(":"))
    return [round(lo + i * step, 10) for i in range(int(round((hi - lo) / step)) + 1)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="Spielberg")
    ap.add_argument("--step", type=float, default=3.0)
    ap.add_argument("--coarse", default="6,12")
    ap.add_argument("--cla", default="4.5:6.5:0.25")
    ap.add_argument("--parts", default="floor,coarse,sweep")
    ap.add_argument("--primal-too", action="store_true", help="coarse: also hand on the primal values only")
    args = ap.parse_args()
    car = load_vehicle(VEHICLES / "f1.toml")
    track = TumTracks().load(args.track, args.step)
    info = machine_info()
    print(f"{args.track}, f1, {args.step:g} m; {info.get('cpu', '')}, CasADi {info.get('version_casadi', '?')}; {load()}\n")
    parts = args.parts.split(",")
    if "floor" in parts:
        print("\n".join(floor(track, car, args.step)), f"\n({load()})\n", flush=True)
    if "coarse" in parts:
        print("\n".join(coarse_part(track, car, args.step, [float(c) for c in args.coarse.split(",")], args.primal_too)),
              f"\n({load()})\n", flush=True)
    if "sweep" in parts:
        print("\n".join(sweep_part(track, car, args.step, parse_range(args.cla))), f"\n({load()})\n", flush=True)


if __name__ == "__main__":
    main()
