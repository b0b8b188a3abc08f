"""IPOPT against fatrop and sqp-hpipm (``-o mintime.nlp_solver=...``) on one track, and their growth with N.

    python benchmarks/mintime_backends.py                       # Spielberg, 3 m, tum-racecar
    python benchmarks/mintime_backends.py --steps 12 6 3 1.5    # growth table per backend
    python benchmarks/mintime_backends.py --steps 12 6 3 1.5 --backends ipopt ipopt-vm   # compiled vs VM
    python benchmarks/mintime_backends.py --backends fatrop --steps 6 --stall 60
    python benchmarks/mintime_backends.py --from-optimum --steps 12 6 3 1.5
    python benchmarks/mintime_backends.py --track circle --steps 8 4 2       # where fatrop converges
    python benchmarks/mintime_backends.py --track circle --steps 8 4 2 --backends ipopt sqp-hpipm
    python benchmarks/mintime_backends.py --sqp-iterations 5 --steps 12 6 3 1.5   # sqp-hpipm's time per iteration
    python benchmarks/mintime_backends.py --track builtin:hairpin --vehicle f1 --steps 40 20 --fatrop-max-iter 500

``--track``: a TUM database track by name, ``builtin:NAME`` (racebench's generated tracks) or
``circle`` (radius 40 m, 5 m half width, the test suite's circle). Backends: ``ipopt``,
``fatrop`` and ``sqp-hpipm`` with the default ``compile=auto`` (derivatives compiled to C from
300 intervals), ``ipopt-vm`` / ``fatrop-vm`` / ``sqp-hpipm-vm`` in CasADi's virtual machine
(``compile=off``).

Every case runs in its own Python process (so its peak memory, ``ru_maxrss`` of the process and
of the fatrop child it forks, is that case's alone): track import → solve → CSV export, the
centerline seed, ``--seed geometry``. A fatrop run that fails falls back to IPOPT inside the
run; the table's ``answer by`` column says whose answer it is, ``fallback`` why. Prints a
markdown table (docs/mintime.md) with the load average beside every row.

``--from-optimum`` measures the linear algebra where fatrop does converge: IPOPT solves from the
centerline first, then IPOPT and fatrop each start again from that optimum (small barrier
start, μ = bound push = 1e-6) in the same process; the rows give their iterations, time per
iteration and lap against the first solve.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
MAX_S = 600.0
"""Wall cap of each solve attempt (IPOPT's max_time_s, and the fatrop attempt's)."""


def load_track(name: str, step_m: float):
    """A TUM track (2 m import step), ``builtin:NAME`` at ``step_m``, or the 40 m ``circle``."""
    sys.path.insert(0, str(HERE))
    import numpy as np
    from mintime_common import TumTracks

    if name == "circle":
        from racebench.track import Track

        n = int(round(2 * np.pi * 40.0 / step_m))
        th = np.arange(n) * 2 * np.pi / n
        w = np.full(n, 5.0)
        return Track.from_grid(40.0 * np.cos(th), 40.0 * np.sin(th), w, w.copy(), length_m=2 * np.pi * 40.0, name="circle")
    if name.startswith("builtin:"):
        from racebench.plugins.tracks.builtin import BuiltinTracks

        return BuiltinTracks().load(name.split(":", 1)[1], step_m)
    return TumTracks().load(name, 2.0)


def one_case(track: str, vehicle: str, backend: str, step_m: float, stall_s: float, fatrop_max_iter: int = 0) -> dict:
    """One whole run in this process; the row of the table."""
    sys.path.insert(0, str(HERE))
    import numpy as np
    from mintime_common import VEHICLES, answer_by, load_vehicle, MintimeSolver, Raceline, resolve, write_trajectory_csv

    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    trk = load_track(track, step_m)
    veh = load_vehicle(VEHICLES / f"{vehicle}.toml")
    solver = MintimeSolver()
    opts = {"step_m": f"{step_m:g}", "nlp_solver": backend.removesuffix("-vm"), "verify": "false",
            "fatrop_stall_s": f"{stall_s:g}", "max_time_s": f"{MAX_S:g}", "compile": "off" if backend.endswith("-vm") else "auto"}
    if fatrop_max_iter:
        opts["fatrop.max_iter"] = str(fatrop_max_iter)
    result = solver.solve(Raceline(trk, np.zeros(trk.n_points)), veh, resolve(solver, opts))
    if result.raceline is not None:
        write_trajectory_csv(result.raceline, Path(os.environ.get("TMPDIR", "/tmp")) / f"backends_{backend}_{step_m:g}.csv")
    wall = time.perf_counter() - t0
    t, m = result.timings_s, result.metrics
    tag = backend.removesuffix("-vm").replace("-", "_")
    rss_kb = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    its = result.iterations or 0
    return {
        "backend": backend, "step_m": step_m, "intervals": int(m.get("intervals", 0)), "status": result.solver_status,
        "answer_by": answer_by(m), "fallback": result.message,
        "iterations": its, "solve_s": t.get("ipopt", float("nan")), "per_iteration_ms": 1e3 * t.get("ipopt", float("nan")) / max(its, 1),
        "evals_s": t.get("function_evals", float("nan")), "linear_algebra_s": t.get("linear_algebra", float("nan")),
        "attempt_s": t.get(f"{tag}_attempt_solve", 0.0), "attempt_iterations": int(m.get(f"{tag}_attempt_iterations_solve", 0)),
        "wall_s": wall,
        "lap_time_s": result.raceline.lap_time_s if result.raceline is not None else float("nan"),
        "peak_rss_mb": rss_kb / 1024.0, "load": 0.5 * (load0 + os.getloadavg()[0]),
    }


def centerline_transcription(track: str, vehicle: str, step_m: float, options: dict):
    """The transcription of ``track`` at ``step_m`` with ``options`` and its centerline start vector."""
    sys.path.insert(0, str(HERE))
    import numpy as np
    from mintime_common import VEHICLES, load_vehicle, Raceline
    from racebench.mintime.config import parse_options
    from racebench.mintime.nlp import Transcription
    from racebench.mintime.solve import initial_point, solver_track

    veh = load_vehicle(VEHICLES / f"{vehicle}.toml")
    trk = solver_track(load_track(track, step_m), step_m)
    cfg = parse_options({"step_m": f"{step_m:g}", **options}, veh)
    tr = Transcription(trk, veh, cfg)
    init = initial_point(tr, Raceline(trk, np.zeros(trk.n_points)), cfg)
    return tr, tr.pack(init.x, init.u, init.xc, init.gamma_c)


def from_optimum_case(track: str, vehicle: str, step_m: float, stall_s: float) -> list[dict]:
    """IPOPT from the centerline, then IPOPT and fatrop from its optimum (one process)."""
    load0 = os.getloadavg()[0]
    tr, w0 = centerline_transcription(track, vehicle, step_m, {
        "nlp_solver": "fatrop", "fatrop_stall_s": f"{stall_s:g}", "max_time_s": f"{MAX_S:g}"})
    first = tr.solve_ipopt(w0)
    warm = {"mu_init": 1e-6, "bound_push": 1e-6, "bound_frac": 1e-6}
    rows = []
    for backend in ("ipopt", "fatrop"):
        sol = tr.solve_ipopt(first.w, ipopt=warm) if backend == "ipopt" else tr.solve(first.w, ipopt=warm)
        t = sol.timings_s
        rows.append({
            "backend": backend, "step_m": step_m, "intervals": tr.grid.n, "answer_by": sol.nlp_solver,
            "fallback": sol.fallback_reason, "iterations": sol.iterations, "solve_s": t["ipopt"],
            "per_iteration_ms": 1e3 * t["ipopt"] / max(sol.iterations, 1), "evals_s": t["function_evals"],
            "linear_algebra_s": t.get("linear_algebra", float("nan")),
            "attempt_s": sol.attempt_timings_s.get("wall_s", 0.0), "wall_s": t["ipopt"],
            "lap_time_s": sol.lap_time_s, "lap_vs_first": sol.lap_time_s / first.lap_time_s - 1.0,
            "peak_rss_mb": float("nan"), "load": 0.5 * (load0 + os.getloadavg()[0]), "status": sol.return_status,
            "first_iterations": first.iterations, "first_per_iteration_ms": 1e3 * first.timings_s["ipopt"] / max(first.iterations, 1),
        })
    return rows


def sqp_iterations_case(track: str, vehicle: str, step_m: float, iterations: int) -> dict:
    """The first ``iterations`` SQP iterations of ``nlp_solver=sqp-hpipm`` from the centerline
    (no IPOPT after them): its time per iteration, the share in hpipm, the process's peak memory."""
    import numpy as np
    from racebench.mintime.sqp import ElasticSqp, SqpOptions
    from racebench.mintime.stages import StructuredFailure

    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    tr, w0 = centerline_transcription(track, vehicle, step_m, {"nlp_solver": "sqp-hpipm"})
    w0 = np.clip(tr.stages.to_stages(w0), tr.stages.lbx, tr.stages.ubx)
    sqp = ElasticSqp(tr.stages, SqpOptions(max_iter=iterations))
    setup = time.perf_counter() - t0
    t1 = time.perf_counter()
    try:
        sqp.solve(w0)
        done = "converged"
    except StructuredFailure as exc:
        done = str(exc)
    wall = time.perf_counter() - t1
    rss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"backend": "sqp-hpipm", "step_m": step_m, "intervals": tr.grid.n, "iterations": iterations,
            "setup_s": setup, "per_iteration_ms": 1e3 * wall / iterations, "qp_share": sqp.last_qp_s / wall,
            "peak_rss_mb": rss_kb / 1024.0, "load": 0.5 * (load0 + os.getloadavg()[0]), "status": done}


def markdown_sqp(rows: list[dict]) -> str:
    import numpy as np

    head = ("| step m | intervals | SQP iterations timed | set-up s | ms / iteration | of which hpipm | peak memory MB | load avg |\n"
            "|---|---|---|---|---|---|---|---|")
    body = [f"| {r['step_m']:g} | {r['intervals']} | {r['iterations']} | {r['setup_s']:.1f} | {r['per_iteration_ms']:.0f} | "
            f"{100 * r['qp_share']:.0f} % | {r['peak_rss_mb']:.0f} | {r['load']:.1f} |" for r in rows]
    fit = ""
    if len(rows) >= 2:
        n = np.log([r["intervals"] for r in rows])
        fit = (f"\n\n- sqp-hpipm: time per iteration ∝ N^{np.polyfit(n, np.log([r['per_iteration_ms'] for r in rows]), 1)[0]:.2f}, "
               f"peak memory ∝ N^{np.polyfit(n, np.log([r['peak_rss_mb'] for r in rows]), 1)[0]:.2f}")
    return "\n".join([head, *body]) + fit


def markdown_optimum(rows: list[dict]) -> str:
    head = ("| step m | intervals | IPOPT from cl: iterations | ms / iteration | backend from the optimum | answer by "
            "| iterations | ms / iteration | of which evals s | linear algebra s | lap vs first solve | load avg | status |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    body = [f"| {r['step_m']:g} | {r['intervals']} | {r['first_iterations']} | {r['first_per_iteration_ms']:.0f} | "
            f"{r['backend']} | {r['answer_by']} | {r['iterations']} | {r['per_iteration_ms']:.0f} | {r['evals_s']:.1f} | "
            f"{r['linear_algebra_s']:.1f} | {100 * r['lap_vs_first']:+.5f} % | {r['load']:.1f} | {r['status']} |" for r in rows]
    notes = [f"- {r['backend']} {r['step_m']:g} m: {r['fallback']}" for r in rows if r["fallback"]]
    return "\n".join([head, *body, *([""] + notes if notes else [])])


def markdown(rows: list[dict]) -> str:
    head = ("| backend | step m | intervals | answer by | iterations | solve s | ms / iteration | of which evals s "
            "| linear algebra s | failed attempt: iterations, s | whole run s | lap time s | peak memory MB | load avg | status |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    body = [f"| {r['backend']} | {r['step_m']:g} | {r['intervals']} | {r['answer_by']} | {r['iterations']} | "
            f"{r['solve_s']:.1f} | {r['per_iteration_ms']:.0f} | {r['evals_s']:.1f} | {r['linear_algebra_s']:.1f} | "
            f"{r.get('attempt_iterations', 0)}, {r['attempt_s']:.1f} | {r['wall_s']:.1f} | {r['lap_time_s']:.6f} | {r['peak_rss_mb']:.0f} | "
            f"{r['load']:.1f} | {r['status']} |" for r in rows]
    notes = [f"- {r['backend']} {r['step_m']:g} m: {r['fallback']}" for r in rows if r["fallback"]]
    return "\n".join([head, *body, *([""] + notes if notes else [])])


def growth_fits(rows: list[dict]) -> str:
    """Per backend whose own answer was used on ≥ 2 grids: time per iteration ∝ N^p (least squares in logs)."""
    import numpy as np

    lines = []
    for backend in dict.fromkeys(r["backend"] for r in rows):
        own = [r for r in rows if r["backend"] == backend and r["answer_by"] == backend.removesuffix("-vm")
               and r["iterations"] > 0]
        if len(own) >= 2:
            n = np.log([r["intervals"] for r in own])
            p_it = np.polyfit(n, np.log([r["per_iteration_ms"] for r in own]), 1)[0]
            p_mem = np.polyfit(n, np.log([r["peak_rss_mb"] for r in own]), 1)[0]
            lines.append(f"- {backend}: time per iteration ∝ N^{p_it:.2f}, peak memory ∝ N^{p_mem:.2f} "
                         f"(N = {own[0]['intervals']} … {own[-1]['intervals']})")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="Spielberg")
    ap.add_argument("--vehicle", default="tum-racecar")
    ap.add_argument("--steps", type=float, nargs="+", default=[3.0])
    ap.add_argument("--backends", nargs="+", default=["ipopt", "fatrop"])
    ap.add_argument("--stall", type=float, default=30.0, help="fatrop_stall_s of the fatrop runs")
    ap.add_argument("--fatrop-max-iter", type=int, default=0, help="fatrop's iteration cap (0: the run's max_iter)")
    ap.add_argument("--out", type=Path, default=None, help="also write the rows as JSON here")
    ap.add_argument("--from-optimum", action="store_true", help="IPOPT and fatrop restarted from IPOPT's optimum")
    ap.add_argument("--sqp-iterations", type=int, default=0,
                    help="time this many sqp-hpipm iterations per step (no IPOPT): the growth of its time per iteration")
    ap.add_argument("--case", nargs=2, metavar=("BACKEND", "STEP"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        if args.case[0] == "sqp-iterations":
            print(json.dumps(sqp_iterations_case(args.track, args.vehicle, float(args.case[1]), args.sqp_iterations)))
        elif args.case[0] == "optimum":
            print(json.dumps(from_optimum_case(args.track, args.vehicle, float(args.case[1]), args.stall)))
        else:
            print(json.dumps(one_case(args.track, args.vehicle, args.case[0], float(args.case[1]), args.stall,
                                      args.fatrop_max_iter)))
        return
    rows = []
    for step in args.steps:
        for backend in (["optimum"] if args.from_optimum else ["sqp-iterations"] if args.sqp_iterations else args.backends):
            cmd = [sys.executable, __file__, "--track", args.track, "--vehicle", args.vehicle, "--stall", str(args.stall),
                   "--fatrop-max-iter", str(args.fatrop_max_iter), "--sqp-iterations", str(args.sqp_iterations),
                   "--case", backend, str(step)]
            out = subprocess.run(cmd, capture_output=True, text=True)
            if out.returncode != 0:
                print(f"{backend} {step:g} m failed: {out.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
                continue
            got = json.loads(out.stdout.strip().splitlines()[-1])
            rows += got if isinstance(got, list) else [got]
            print(f"done: {backend} {step:g} m", file=sys.stderr, flush=True)
    print(markdown_optimum(rows) if args.from_optimum else markdown_sqp(rows) if args.sqp_iterations
          else markdown(rows) + "\n\n" + growth_fits(rows))
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
