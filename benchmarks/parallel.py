"""Speedup of parallel runs and the harness's overhead per run, measured side by side.

Two batches, each run sequentially and on a local dask cluster of ``--workers`` processes, in
one sitting: small runs (cl and mc seeds, qss, on the builtin tracks) and minimum-time solves
(cl seed, mintime, on the builtin tracks). The harness overhead per run is the batch's wall
time less the time spent inside the plugins (generation + solve), divided by the number of runs,
for the sequential executor. The cluster's start-up, with each worker loading its plugins once,
is timed on its own and not part of the batch times.

    python benchmarks/parallel.py [--workers 2] [--mintime-step 6] [--out docs/parallel.md]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from racebench.harness.executors import SequentialExecutor, local_dask
from racebench.harness.machine import machine_info
from racebench.harness.planning import TrackResolver, plan_runs
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore
from racebench.harness.runner import run_plan

TRACKS = "builtin:hairpin,builtin:chicane,builtin:sweepers,builtin:figure-eight"


def warm_up() -> int:
    """Load the plugin registry in a worker process, as its first run would."""
    from racebench.harness.runner import _process_registry

    return len(_process_registry().solvers)


def batch(reg, executor, out: Path, name: str, **plan_args):
    plan = plan_runs(reg, TrackResolver(reg), tracks=TRACKS, **plan_args)
    t0 = time.perf_counter()
    records = run_plan(plan, reg, ResultStore(out / name), run_name=name, executor=executor)
    wall = time.perf_counter() - t0
    inside = sum((r.init_time_s or 0) + (r.solve_time_s or 0) for r in records)
    ok = sum(r.status == "ok" for r in records)
    return {"runs": len(records), "ok": ok, "wall_s": wall, "inside_s": inside,
            "solve_mean_s": sum(r.solve_time_s or 0 for r in records) / max(len(records), 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--mintime-step", type=float, default=6.0, help="mintime collocation step [m]")
    ap.add_argument("--out", type=Path, default=None, help="also write the Markdown table here")
    args = ap.parse_args()
    reg = load_registry()
    out = Path(tempfile.mkdtemp(prefix="parallel-"))
    batches = {
        "small (cl, mc → qss)": dict(initializers="cl,mc", solvers="qss", repetitions=3),
        "minimum time (cl → mintime)": dict(initializers="cl", solvers="mintime",
                                            options={"mintime.step_m": str(args.mintime_step)}),
    }
    rows = []
    for label, plan_args in batches.items():
        seq = batch(reg, SequentialExecutor(reg), out, f"seq-{len(rows)}", **plan_args)
        executor = local_dask(args.workers, threads_per_worker=1)
        t0 = time.perf_counter()
        client, close = executor.client_factory()
        client.run(warm_up)  # each worker loads its plugins once (imports casadi, torch, zenoh, ...)
        startup = time.perf_counter() - t0
        try:
            from racebench.harness.executors import DaskExecutor

            warm = DaskExecutor("local", lambda: (client, lambda: None), args.workers)
            par = batch(reg, warm, out, f"par-{len(rows)}", **plan_args)
        finally:
            close()
        overhead = (seq["wall_s"] - seq["inside_s"]) / seq["runs"]
        rows.append((label, seq, par, startup, overhead))
    info = machine_info()
    lines = [
        f"Machine: {info['cpu']}, {info['cpu_count']} cores, Python {info['python']}, "
        f"dask.distributed {__import__('distributed').__version__}; {args.workers} workers, 1 thread each.",
        "",
        "| batch | runs | sequential [s] | {w} workers [s] | speedup | cluster start + plugin load [s] | harness overhead per run "
        "(sequential) [ms] | overhead / mean solve |".format(w=args.workers),
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, seq, par, startup, overhead in rows:
        lines.append(f"| {label} | {seq['runs']} ({seq['ok']} ok) | {seq['wall_s']:.1f} | {par['wall_s']:.1f} | "
                     f"{seq['wall_s'] / par['wall_s']:.2f}× | {startup:.1f} | {1000 * overhead:.1f} | "
                     f"{100 * overhead / max(seq['solve_mean_s'], 1e-9):.2f} % |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
