"""How far a seed can go: the minimum-time solve started from its own optimum, and what a seed gets wrong.

    python benchmarks/seed_floor.py [--tracks Spielberg,Monza,Sakhir] [--step 6] [--floor-only]
                                    [--grip-shares 1.0,0.9,0.8,0.7,0.5,0.3] [--out docs/seed_floor.md]

Per track (``f1`` car, TUM database):
1. **The floor.** Solve from the centerline (geometry seed, IPOPT's default start), then restart
   from that optimum — primal only or with its multipliers, with the default barrier start or
   a small one (``mu_init``, ``bound_push``/``bound_frac``), with ``warm_start_init_point`` —
   and record the iterations: the best any initializer can do in this formulation.
2. **Seeds.** cl, mc, gt and the optimum's own line, each as a geometry and as a full seed
   (IPOPT's default start and a small one): iterations, and each initial point against the
   optimum state by state (RMS) and constraint kind by kind (largest violation).
3. **Grip share** (``--grip-shares``): the full seed's speed profile driven at a share of the
   tyres' grip, on gt and on the optimum's own line.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if "RACEBENCH_DATA" not in os.environ and (REPO.parent / "shared" / "data").is_dir():
    os.environ["RACEBENCH_DATA"] = str(REPO.parent / "shared" / "data")

from racebench.harness.machine import machine_info  # noqa: E402
from racebench.mincurv import min_curvature  # noqa: E402
from racebench.mintime.config import OPTIONS, config_from_values  # noqa: E402
from racebench.mintime.model import CONTROLS, STATES  # noqa: E402
from racebench.mintime.nlp import Transcription  # noqa: E402
from racebench.mintime.seed import full_seed, geometry_seed  # noqa: E402
from racebench.mintime.solve import seed_on, solver_track  # noqa: E402
from racebench.options import defaults  # noqa: E402
from racebench.plugins.tracks.tum import TumTracks  # noqa: E402
from racebench.raceline import Raceline  # noqa: E402
from racebench.vehicle import load_vehicle  # noqa: E402

VEHICLES = REPO / "racebench" / "plugins" / "vehicles"
SMALL = {"mu_init": 1e-5, "bound_push": 1e-6, "bound_frac": 1e-6}
RESTARTS = {  # label → (IPOPT options, with multipliers)
    "primal, default start (mu_init 0.1)": ({}, False),
    "primal, mu_init 1e-3, bound_push/frac 1e-3": ({"mu_init": 1e-3, "bound_push": 1e-3, "bound_frac": 1e-3}, False),
    "primal, mu_init 1e-5, bound_push/frac 1e-6": (SMALL, False),
    "primal + multipliers, mu_init 1e-5, push 1e-6 (IPOPT ignores the multipliers)": (SMALL, True),
    "primal + multipliers, warm_start_init_point": ({"mu_init": 1e-9, "warm_start_init_point": "yes",
                                                     "warm_start_bound_push": 1e-9,
                                                     "warm_start_mult_bound_push": 1e-9}, True),
}


def violations(tr: Transcription, w: np.ndarray) -> dict[str, float]:
    """Largest violation per constraint kind at ``w`` (after clipping to the bounds)."""
    g = np.asarray(tr.g_fn(np.clip(w, tr.lbx, tr.ubx))).ravel()
    viol = np.maximum(tr.lbg - g, 0.0) + np.maximum(g - tr.ubg, 0.0)
    kinds = tr.row_kinds()
    return {k: float(viol[kinds == k].max()) for k in dict.fromkeys(kinds)}


def state_errors(init, opt) -> dict[str, float]:
    """RMS difference of each state and control between an initial point and the optimum."""
    out = {name: float(np.sqrt(np.mean((init.x[:, i] - opt.x[:, i]) ** 2))) for i, name in enumerate(STATES)}
    out.update({name: float(np.sqrt(np.mean((init.u[:, i] - opt.u[:, i]) ** 2))) for i, name in enumerate(CONTROLS)})
    return out


def timed(tr, w0, **kw):
    t0 = time.perf_counter()
    sol = tr.solve(w0, **kw)
    return sol, time.perf_counter() - t0


def table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return out + ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tracks", default="Spielberg,Monza,Sakhir")
    ap.add_argument("--step", type=float, default=6.0)
    ap.add_argument("--vehicle", default="f1")
    ap.add_argument("--floor-only", action="store_true", help="only part 1, the restarts from the optimum")
    ap.add_argument("--grip-shares", default="", help="part 3: comma-separated grip shares of the full seed")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    veh = load_vehicle(VEHICLES / f"{args.vehicle}.toml")
    info = machine_info()
    text = [f"Machine: {info['cpu']}, {info['cpu_count']} cores, CasADi {info['version_casadi']}; "
            f"vehicle {args.vehicle}, step {args.step:g} m; load at the start {os.getloadavg()[0]:.2f}.", ""]
    floor, seeds, errors, viols, shares = [], [], [], [], []
    for name in args.tracks.split(","):
        track0 = TumTracks().load(name, 2.0)
        track = solver_track(track0, args.step)
        cfg = config_from_values({**defaults(OPTIONS), "step_m": args.step}, veh)
        tr = Transcription(track, veh, cfg)
        cl = Raceline(track, np.zeros(track.n_points))
        init = geometry_seed(tr.grid, cl, veh, cfg.v_guess_mps)
        opt, wall = timed(tr, tr.pack(init.x, init.u, init.xc))
        floor.append([name, "centerline, geometry seed, default start", opt.iterations, f"{wall:.1f}", f"{opt.lap_time_s:.3f}"])
        print(floor[-1], flush=True)
        for label, (ipopt, mult) in RESTARTS.items():
            kw = {"lam_x0": opt.lam_x, "lam_g0": opt.lam_g} if mult else {}
            sol, wall = timed(tr, opt.w, ipopt=ipopt, **kw)
            floor.append([name, "the optimum: " + label, sol.iterations, f"{wall:.1f}", f"{sol.lap_time_s:.3f}"])
            print(floor[-1], flush=True)
        if args.floor_only:
            continue
        lines = {"cl": cl, "mc": seed_on(track, Raceline(track0, min_curvature(track0, veh.optimization_width_m).d_m)),
                 "optimum's line": Raceline(track, opt.x[:, 3].copy())}
        if "gt" in track0.lines:
            lines["gt"] = seed_on(track, Raceline(track0, track0.lines["gt"]))
        for seed_name, line in lines.items():
            for mode in ("geometry", "full"):
                ip = (geometry_seed(tr.grid, line, veh, cfg.v_guess_mps) if mode == "geometry"
                      else full_seed(tr.grid, line, veh))
                w0 = tr.pack(ip.x, ip.u, ip.xc, ip.gamma_c)
                errors.append([name, seed_name, mode, state_errors(ip, opt)])
                viols.append([name, seed_name, mode, violations(tr, w0)])
                for start, ipopt in (("default", None), ("mu_init 1e-5, push 1e-6", SMALL)):
                    sol, wall = timed(tr, w0, ipopt=ipopt)
                    seeds.append([name, seed_name, mode, start, sol.iterations, f"{wall:.1f}", f"{sol.lap_time_s:.3f}",
                                  sol.return_status])
                    print(seeds[-1], flush=True)
        for share in [float(x) for x in args.grip_shares.split(",") if x]:
            for seed_name in [n for n in ("gt", "optimum's line") if n in lines]:
                ip = full_seed(tr.grid, lines[seed_name], veh, grip_share=share)
                w0 = tr.pack(ip.x, ip.u, ip.xc, ip.gamma_c)
                dv = ip.x[:, 0] - opt.x[:, 0]
                sol, wall = timed(tr, w0)
                shares.append([name, seed_name, f"{share:g}", sol.iterations, f"{wall:.1f}", f"{np.sqrt(np.mean(dv**2)):.2f}",
                               f"{dv.max():+.1f}", f"{tr.violation(w0):.2f}"])
                print(shares[-1], flush=True)
    text += ["## The floor: restarts from the optimum", ""]
    text += table(["track", "initial point", "IPOPT iterations", "IPOPT s", "lap s"], floor)
    if seeds:
        text += ["", "## Seeds: iterations by seed mode and IPOPT start", ""]
        text += table(["track", "seed", "mode", "IPOPT start", "iterations", "IPOPT s", "lap s", "status"], seeds)
        names = list(errors[0][3])
        text += ["", "## Initial point against the optimum (RMS per state and control)", ""]
        text += table(["track", "seed", "mode"] + names, [r[:3] + [f"{r[3][k]:.3g}" for k in names] for r in errors])
        kinds = list(viols[0][3])
        text += ["", "## Largest constraint violation of the initial point, per kind (scaled rows)", ""]
        text += table(["track", "seed", "mode"] + kinds, [r[:3] + [f"{r[3][k]:.2g}" for k in kinds] for r in viols])
    if shares:
        text += ["", "## Full seed: grip share of the speed profile (IPOPT's default start)", ""]
        text += table(["track", "line", "grip share", "iterations", "IPOPT s", "v RMS vs optimum [m/s]",
                       "largest overspeed [m/s]", "largest violation"], shares)
    out = "\n".join(text) + "\n"
    print(out)
    if args.out:
        args.out.write_text(out)


if __name__ == "__main__":
    main()
