"""Shared by the mintime benchmarks: one timed run from track import to CSV export."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if "RACEBENCH_DATA" not in os.environ and (REPO.parent / "shared" / "data").is_dir():
    os.environ["RACEBENCH_DATA"] = str(REPO.parent / "shared" / "data")

from racebench.export import write_trajectory_csv  # noqa: E402
from racebench.harness.machine import machine_info  # noqa: E402
from racebench.options import resolve  # noqa: E402
from racebench.plugins.solvers.mintime import MintimeSolver  # noqa: E402
from racebench.plugins.tracks.tum import TumTracks  # noqa: E402
from racebench.raceline import Raceline  # noqa: E402
from racebench.vehicle import load_vehicle  # noqa: E402

VEHICLES = REPO / "racebench" / "plugins" / "vehicles"


def machine() -> str:
    info = machine_info()
    return (f"{info['cpu']}, {info['cpu_count']} cores, Python {info['python']}, "
            f"CasADi {info['version_casadi']} (IPOPT 3.14.19, MUMPS)")


def timed_run(track_name: str, vehicle: str, options: dict, seed: str = "cl", out_dir: Path | None = None) -> dict:
    """Import the track, solve, export: the reference's 'whole run'. Returns one table row."""
    load_before = os.getloadavg()[0]
    t0 = time.perf_counter()
    track = TumTracks().load(track_name, 2.0)
    veh = load_vehicle(VEHICLES / f"{vehicle}.toml")
    d = np.zeros(track.n_points) if seed == "cl" else track.lines[seed]
    solver = MintimeSolver()
    result = solver.solve(Raceline(track, d), veh, resolve(solver, {k: str(v) for k, v in options.items()}))
    if out_dir is not None and result.raceline is not None:
        tag = "_".join(f"{k}-{v}" for k, v in sorted(options.items())) or "default"
        write_trajectory_csv(result.raceline, out_dir / f"{track_name}_{seed}_{tag}.csv")
    wall = time.perf_counter() - t0
    t = result.timings_s
    return {
        "track": track_name, "seed": seed, "options": options, "status": result.solver_status,
        "iterations": result.iterations, "intervals": int(result.metrics.get("intervals", 0)),
        "variables": int(result.metrics.get("nlp_variables", 0)),
        "build_s": t.get("build", np.nan), "compile_s": t.get("compile", np.nan),
        "compiled": bool(result.metrics.get("compiled", 0)), "ipopt_s": t.get("ipopt", np.nan),
        "evals_s": t.get("function_evals", np.nan), "wall_s": wall,
        "lap_time_s": result.raceline.lap_time_s if result.raceline is not None else np.nan,
        "kamm_max": result.metrics.get("verify_kamm_max", np.nan),
        "load": 0.5 * (load_before + os.getloadavg()[0]),
        "answer_by": answer_by(result.metrics), "message": result.message or "",
    }


def answer_by(metrics: dict) -> str:
    """Whose answer a run's row is: a structured backend's own, or IPOPT's (also after a fallback)."""
    return next((name for name in ("fatrop", "sqp-hpipm") if metrics.get(f"nlp_solver_{name.replace('-', '_')}")), "ipopt")


def markdown(rows: list[dict], label) -> str:
    head = ("| config | intervals | iterations | build s | of which compile s | IPOPT s | of which evals s | whole run s "
            "| lap time s | max friction use (fine grid) | load avg | status |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|")
    body = [
        f"| {label(r)} | {r['intervals']} | {r['iterations']} | {r['build_s']:.2f} | {r.get('compile_s', float('nan')):.2f} | {r['ipopt_s']:.1f} | "
        f"{r['evals_s']:.1f} | {r['wall_s']:.1f} | {r['lap_time_s']:.3f} | {r['kamm_max']:.3f} | "
        f"{r['load']:.1f} | {r['status']} |"
        for r in rows
    ]
    notes = [f"- {label(r)}: {r['message']}" for r in rows if r.get("message")]
    return "\n".join([head, *body, *([""] + notes if notes else [])])
