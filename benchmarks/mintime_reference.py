"""The full comparison with the reference implementation (TUM opt_mintime) on Spielberg.

    python benchmarks/mintime_reference.py [--track Spielberg] [--repeat 1]
        [--reference DIR --reference-python PYTHON | --tumref] [--fatrop] [--sqp-hpipm]

With ``--reference``, the reference itself runs first, in the same sitting: DIR is a checkout
of TUMFTM/global_racetrajectory_optimization set up for the track (``main_globaltraj.py`` with
opt_type mintime, plots off), PYTHON the interpreter of its own environment. Its whole run is
the wall time of ``main_globaltraj.py``; iterations, IPOPT time and lap time are read from its
output. With ``--tumref`` the reference runs through the optional ``tumref`` solver
(examples/racebench-tumref: a checkout named by $RACEBENCH_TUMREF_DIR, its own preprocessing,
NLP and IPOPT, the centerline seed with ``tumref.seed=reference``, i.e. the reference's own initial
point); its whole run is the solver's wall time from the track on its grid to the line. Without
either, the reference's figures come from shared/reference/tum-mintime.md.

Our rows, one per backend and lever: the default (IPOPT, derivatives compiled to C; the first
run on a machine also compiles, ``compile s`` says how long), IPOPT in CasADi's virtual machine
(``compile=off``), the reference's formulation (``path_points=end``), TUM's raceline as the
seed, and with ``--fatrop`` the stage-ordered NLP on fatrop (``nlp_solver=fatrop``: its attempt,
capped at ``--fatrop-cap-s``, then IPOPT's answer when it fails; the attempt's time is in the
whole run), and with ``--sqp-hpipm`` the elastic SQP with hpipm (``nlp_solver=sqp-hpipm``, capped
the same way).

Same track (TUM database), same step (3 m), same vehicle (tum-racecar = the reference's
racecar.ini), same centerline seed. The reference's figures on this kind of machine are from
shared/reference/tum-mintime.md: 644 iterations, 242 s in IPOPT, 303 s whole run, 113.213 s.
Rows: our default (path constraints at every collocation point) and the reference's
formulation (``path_points=end``), from the centerline and from TUM's raceline. Whole run =
track import → solve → race-trajectory CSV export.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import time
from pathlib import Path

from mintime_common import machine, markdown, timed_run

REFERENCE = {"Spielberg": {"iterations": 644, "ipopt_s": 242.0, "wall_s": 303.0, "lap_time_s": 113.213},
             "Monza": {"iterations": 638, "ipopt_s": 334.0, "wall_s": 437.0, "lap_time_s": 136.59}}


def run_reference(folder: Path, python: str) -> dict:
    """Run the reference's main_globaltraj.py; its figures from its own output."""
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.run([python, "main_globaltraj.py"], cwd=folder, capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    wall = time.perf_counter() - t0
    out = proc.stdout + proc.stderr

    def number(pattern):
        found = re.findall(pattern, out)
        return float(found[-1]) if found else float("nan")

    its = number(r"Number of Iterations\.+:\s*(\d+)")
    return {"iterations": int(its) if its == its else -1,
            "ipopt_s": number(r"Total seconds in IPOPT\s*=\s*([\d.]+)"), "wall_s": wall,
            "lap_time_s": number(r"Laptime:\s*([\d.]+)"), "load": 0.5 * (load + os.getloadavg()[0]),
            "exit": proc.returncode}


def run_tumref(track_name: str) -> dict:
    """The reference through the ``tumref`` solver (its own initial point): the reference's row."""
    import numpy as np

    try:
        from racebench_tumref.plugin import TumRefSolver
    except ImportError:
        raise SystemExit("--tumref needs the tumref plugin: pip install -e examples/racebench-tumref, "
                         "and $RACEBENCH_TUMREF_DIR at a checkout of the reference")

    from mintime_common import VEHICLES, Raceline, TumTracks, load_vehicle, resolve

    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    track = TumTracks().load(track_name, 2.0)
    solver = TumRefSolver()
    result = solver.solve(Raceline(track, np.zeros(track.n_points)), load_vehicle(VEHICLES / "tum-racecar.toml"),
                          resolve(solver, {"step_m": "3", "seed": "reference"}))
    wall = time.perf_counter() - t0
    return {"iterations": result.iterations if result.iterations is not None else -1,
            "ipopt_s": result.timings_s.get("ipopt", float("nan")), "wall_s": wall,
            "lap_time_s": result.raceline.lap_time_s if result.raceline is not None else float("nan"),
            "load": 0.5 * (load + os.getloadavg()[0]), "status": result.solver_status, "via": "tumref"}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="Spielberg", choices=sorted(REFERENCE))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    ap.add_argument("--reference", type=Path, default=None, help="checkout of the reference, set up for --track")
    ap.add_argument("--reference-python", default="python3", help="the reference environment's interpreter")
    ap.add_argument("--tumref", action="store_true", help="run the reference through the tumref solver ($RACEBENCH_TUMREF_DIR)")
    ap.add_argument("--fatrop", action="store_true", help="also the fatrop backend (its CasADi set-up takes minutes at 3 m)")
    ap.add_argument("--fatrop-cap-s", type=float, default=300.0, help="wall cap of the fatrop (and sqp-hpipm) attempt [s]")
    ap.add_argument("--sqp-hpipm", action="store_true", help="also the elastic SQP with hpipm (nlp_solver=sqp-hpipm, capped like fatrop)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    ref = REFERENCE[args.track]
    print(f"machine: {machine()}\n")
    if args.reference is not None:
        ref = run_reference(args.reference, args.reference_python)
        print(f"reference, measured now: {ref}", flush=True)
    elif args.tumref:
        ref = run_tumref(args.track)
        print(f"reference (tumref), measured now: {ref}", flush=True)
    configs = [("default (IPOPT, compiled)", {}, "cl"), ("IPOPT, virtual machine (compile=off)", {"compile": "off"}, "cl"),
               ("path_points=end (reference formulation)", {"path_points": "end"}, "cl"),
               ("default, TUM raceline seed", {}, "tum-raceline")]
    if args.fatrop:
        configs.append(("nlp_solver=fatrop (then IPOPT if it fails)",
                        {"nlp_solver": "fatrop", "max_time_s": f"{args.fatrop_cap_s:g}"}, "cl"))
    if args.sqp_hpipm:
        configs.append(("nlp_solver=sqp-hpipm (then IPOPT if it fails)",
                        {"nlp_solver": "sqp-hpipm", "max_time_s": f"{args.fatrop_cap_s:g}"}, "cl"))
    rows = []
    for _ in range(args.repeat):
        for label, opts, seed in configs:
            row = timed_run(args.track, "tum-racecar", {"step_m": "3", **opts}, seed=seed, out_dir=args.out)
            row["label"] = label
            row["speedup"] = ref["wall_s"] / row["wall_s"]
            row["lap_vs_reference"] = row["lap_time_s"] / ref["lap_time_s"] - 1
            rows.append(row)
            print(f"{label}: {row['iterations']} it, {row['wall_s']:.1f} s ({row['speedup']:.1f}× faster), "
                  f"lap {row['lap_time_s']:.3f} s ({100 * row['lap_vs_reference']:+.2f} %)", flush=True)
    measured = ("measured in this run" if args.reference is not None else "measured in this run through tumref"
                if args.tumref else "from shared/reference/tum-mintime.md")
    print(f"\nreference (TUM opt_mintime, {measured}): {ref['iterations']} iterations, {ref['ipopt_s']:.0f} s IPOPT, "
          f"{ref['wall_s']:.1f} s whole run, lap {ref['lap_time_s']} s" + (f", load {ref['load']:.2f}" if "load" in ref else "")
          + "\n")
    print(markdown(rows, lambda r: r["label"]))
    print("\n| config | speed-up vs reference (whole run) | lap time vs reference |\n|---|---|---|")
    for r in rows:
        print(f"| {r['label']} | {r['speedup']:.1f}× | {100 * r['lap_vs_reference']:+.2f} % |")
    (args.out / f"mintime_reference_{args.track}.json").write_text(
        json.dumps({"reference": ref, "ours": rows}, indent=1, default=str))


if __name__ == "__main__":
    main()
