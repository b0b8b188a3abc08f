"""How much of a seed's iteration count is the seed, and how much is chance: the same seed line
moved by a millimetre or a centimetre, solved again.

    python benchmarks/seed_sensitivity.py [--tracks Catalunya,Spielberg] [--inits cl,mc]
                                          [--amplitudes 0.001,0.01] [--draws 3] [--step 6]

Per track and initializer (``f1`` car, TUM database, ``mintime``'s defaults at ``--step``, the
geometry seed, as in the study preset): the seed line d(s) as the initializer gives it, then
``--draws`` copies d + a·η for each amplitude a, η a smooth random field along s (white noise
low-passed over ~50 m, scaled to max |η| = 1, fixed random seeds so a re-run is identical).
Prints the iterations and laps of each solve and their spread per amplitude. Why: Catalunya's mc
seed went from 152 to 573 IPOPT iterations between two runs of the study whose mc lines differ
by under 1 cm (docs/results.md); a per-track difference between seeds smaller than this spread
is noise.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from mintime_common import VEHICLES, MintimeSolver, Raceline, TumTracks, load_vehicle, machine, resolve

SMOOTH_M = 50.0
"""Correlation length of the perturbation η along the track [m]."""


def smooth_field(n: int, ds_m: float, seed: int) -> np.ndarray:
    """A periodic random field along the lap, low-passed over ~SMOOTH_M, max |η| = 1."""
    from scipy.ndimage import gaussian_filter1d

    eta = gaussian_filter1d(np.random.default_rng(seed).standard_normal(n), SMOOTH_M / ds_m, mode="wrap")
    return eta / np.abs(eta).max()


def seed_line(init: str, track, vehicle) -> np.ndarray:
    """The initializer's line d(s) [m] on the track's grid."""
    if init == "cl":
        return np.zeros(track.n_points)
    from racebench.harness.plugins import load_registry

    plugin = load_registry().get("initializers", init)
    return np.asarray(plugin.generate(track, vehicle, resolve(plugin, {})).d_m, float)


def solve(track, d_m: np.ndarray, vehicle, step_m: float) -> tuple[int, float, float]:
    solver = MintimeSolver()
    t0 = time.perf_counter()
    result = solver.solve(Raceline(track, d_m), vehicle, resolve(solver, {"step_m": f"{step_m:g}"}))
    lap = result.raceline.lap_time_s if result.raceline is not None else float("nan")
    return int(result.iterations or 0), lap, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", default="Catalunya,Spielberg")
    ap.add_argument("--inits", default="cl,mc")
    ap.add_argument("--amplitudes", default="0.001,0.01", help="perturbation amplitudes [m]")
    ap.add_argument("--draws", type=int, default=3)
    ap.add_argument("--step", type=float, default=6.0)
    ap.add_argument("--vehicle", default="f1")
    args = ap.parse_args()
    vehicle = load_vehicle(VEHICLES / f"{args.vehicle}.toml")
    amplitudes = [float(a) for a in args.amplitudes.split(",")]
    print(f"machine: {machine()}; vehicle {args.vehicle}, step {args.step:g} m, load {os.getloadavg()[0]:.1f}\n", flush=True)
    rows = []
    for name in args.tracks.split(","):
        track = TumTracks().load(name, 2.0)
        ds_m = float(np.mean(np.diff(track.s_m)))
        for init in args.inits.split(","):
            d0 = seed_line(init, track, vehicle)
            its, lap, wall = solve(track, d0, vehicle, args.step)
            rows.append((name, init, 0.0, [its], [lap]))
            print(f"{name} {init} as given: {its} it, lap {lap:.6f} s ({wall:.0f} s)", flush=True)
            for a in amplitudes:
                got = [solve(track, d0 + a * smooth_field(track.n_points, ds_m, k), vehicle, args.step) for k in range(args.draws)]
                rows.append((name, init, a, [g[0] for g in got], [g[1] for g in got]))
                print(f"{name} {init} ±{1e3 * a:g} mm: {[g[0] for g in got]} it, laps {[round(g[1], 6) for g in got]}", flush=True)
    print(f"\nload at the end {os.getloadavg()[0]:.1f}\n")
    print("| track | seed | perturbation | iterations | min–max | lap spread s |\n|---|---|---|---|---|---|")
    for name, init, a, its, laps in rows:
        label = "as given" if a == 0 else f"±{1e3 * a:g} mm × {len(its)}"
        print(f"| {name} | {init} | {label} | {', '.join(map(str, its))} | {min(its)}–{max(its)} | {max(laps) - min(laps):.1e} |")


if __name__ == "__main__":
    main()
