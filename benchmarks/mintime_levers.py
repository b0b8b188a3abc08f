"""Speed levers of the ``mintime`` solver, one at a time, and solve-time growth with N.

    python benchmarks/mintime_levers.py [--track Spielberg] [--step 3] [--only NAME ...]
    python benchmarks/mintime_levers.py --growth  [--steps 12 8 6 4.5 3]

Each lever changes ONE option against the default configuration (tum-racecar, centerline seed,
``--seed geometry``); every row is a whole run (track import → CSV export) on this machine.
``--growth`` solves the default on several steps and fits t ∝ N^p (IPOPT time and iterations).
Prints markdown tables (pasted into docs/mintime.md) and writes JSON next to ``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mintime_common import machine, markdown, timed_run

LEVERS: dict[str, dict] = {
    "default": {},
    # how the NLP and its derivatives are built
    "build=sx (expand whole NLP)": {"build": "sx"},
    "build=mx (no expansion)": {"build": "mx"},
    # variable scaling
    "scaling=tum (reference constants)": {"scaling": "tum"},
    "scaling=none": {"scaling": "none"},
    # IPOPT options
    "mu_strategy=adaptive": {"mu_strategy": "adaptive"},
    "tol=1e-6": {"tol": "1e-6"},
    "nlp_scaling_method=none": {"ipopt.nlp_scaling_method": "none"},
    "MUMPS ordering METIS": {"ipopt.mumps_pivot_order": "5"},
    "MUMPS ordering AMF": {"ipopt.mumps_pivot_order": "2"},
    "MUMPS pivtol 1e-4": {"ipopt.mumps_pivtol": "1e-4"},
    "MUMPS no permuting scaling": {"ipopt.mumps_permuting_scaling": "0", "ipopt.mumps_scaling": "0"},
    # warm start from a coarse grid
    "coarse-to-fine from 6 m": {"coarse_step_m": "6"},
    "coarse-to-fine from 9 m": {"coarse_step_m": "9"},
    # the formulation: path constraints only at interval ends (the reference's choice)
    "path_points=end (reference formulation)": {"path_points": "end"},
}


def run_levers(args) -> list[dict]:
    rows = []
    names = args.only or list(LEVERS)
    for name in names:
        opts = {"step_m": str(args.step), "max_time_s": str(args.cap_s), **LEVERS[name]}
        row = timed_run(args.track, "tum-racecar", opts)
        row["lever"] = name
        rows.append(row)
        print(f"{name}: {row['iterations']} it, {row['wall_s']:.1f} s, lap {row['lap_time_s']:.3f} s", flush=True)
    return rows


def run_growth(args) -> tuple[list[dict], dict]:
    rows = []
    for step in args.steps:
        row = timed_run(args.track, "tum-racecar", {"step_m": str(step)})
        row["lever"] = f"step {step} m"
        rows.append(row)
        print(f"step {step}: N={row['intervals']} {row['iterations']} it, IPOPT {row['ipopt_s']:.1f} s", flush=True)
    n = np.array([r["intervals"] for r in rows], float)
    fit = {}
    for key in ("ipopt_s", "iterations", "per_iteration_s"):
        y = np.array([r["ipopt_s"] / r["iterations"] if key == "per_iteration_s" else r[key] for r in rows], float)
        p, c = np.polyfit(np.log(n), np.log(y), 1)
        fit[key] = {"exponent": float(p), "coefficient": float(np.exp(c))}
    return rows, fit


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="Spielberg")
    ap.add_argument("--step", type=float, default=3.0)
    ap.add_argument("--only", nargs="*", help="lever names (default: all)")
    ap.add_argument("--cap-s", type=float, default=300.0,
                    help="IPOPT wall-time cap per lever run [s] (a capped row shows its status)")
    ap.add_argument("--growth", action="store_true", help="solve-time growth with the number of intervals")
    ap.add_argument("--steps", nargs="*", type=float, default=[12, 8, 6, 4.5, 3])
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"machine: {machine()}\n")
    if args.growth:
        rows, fit = run_growth(args)
        print("\n" + markdown(rows, lambda r: r["lever"]))
        for key, f in fit.items():
            print(f"\n{key} ∝ N^{f['exponent']:.2f}")
        (args.out / "mintime_growth.json").write_text(json.dumps({"rows": rows, "fit": fit}, indent=1, default=str))
    else:
        rows = run_levers(args)
        print("\n" + markdown(rows, lambda r: r["lever"]))
        (args.out / "mintime_levers.json").write_text(json.dumps(rows, indent=1, default=str))


if __name__ == "__main__":
    main()
