"""Speedup of parallel runs and the harness's overhead per run, measured side by side.

Two batches, each run sequentially and on a local dask cluster of ``--workers`` processes, in
one sitting: small runs (cl and mc seeds, qss, on the builtin tracks) and minimum-time solves
(cl and mc seeds, mintime, on the builtin tracks, ``--mintime-repetitions`` times). The
sequential batch runs once with the process's own BLAS/OpenMP threads and, with
``--sequential-threads N``, once more in a fresh process capped at N threads (the cap each
worker gets), so the speedup can be read against both: CasADi's IPOPT uses MUMPS with OpenMP
and its own OpenBLAS, so one sequential solve can occupy more than one core. For every batch the table gives the mean time a run spends
inside its plugins (generation + solve): if it grows on the cluster the cores are contended
(shared caches, memory bandwidth, a CPU quota), not badly scheduled. The harness overhead per
run is the sequential batch's wall time less the time inside the plugins, divided by the runs.
The cluster's start-up, with each worker loading its plugins once, is timed on its own and is
not part of the batch times.

    python benchmarks/parallel.py [--workers 2] [--threads-per-worker 1] [--sequential-threads 1]
        [--mintime-step 6] [--mintime-repetitions 2] [--out docs/parallel.md]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from racebench.harness.executors import DaskExecutor, SequentialExecutor, limit_threads, local_dask
from racebench.harness.machine import machine_info
from racebench.harness.planning import TrackResolver, plan_runs
from racebench.harness.plugins import load_registry
from racebench.harness.results import ResultStore
from racebench.harness.runner import run_plan

THREADS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")
TRACKS = "builtin:hairpin,builtin:chicane,builtin:sweepers,builtin:figure-eight"


def warm_up() -> int:
    """Load the plugin registry in a worker process, as its first run would."""
    from racebench.harness.runner import _process_registry

    return len(_process_registry().solvers)


def batch(reg, executor, out: Path, name: str, **plan_args) -> dict:
    plan = plan_runs(reg, TrackResolver(reg), tracks=TRACKS, **plan_args)
    t0 = time.perf_counter()
    records = run_plan(plan, reg, ResultStore(out / name), run_name=name, executor=executor)
    wall = time.perf_counter() - t0
    inside = sum((r.init_time_s or 0) + (r.solve_time_s or 0) for r in records)
    return {"runs": len(records), "ok": sum(r.status == "ok" for r in records), "wall_s": wall,
            "inside_s": inside, "inside_mean_s": inside / max(len(records), 1),
            "solve_mean_s": sum(r.solve_time_s or 0 for r in records) / max(len(records), 1)}


def capped_batch(threads: int, out: Path, name: str, plan_args: dict) -> dict:
    """The sequential batch in a fresh process whose BLAS/OpenMP pools are capped at ``threads``
    before anything loads them."""
    limit_threads(threads)
    reg = load_registry()
    return batch(reg, SequentialExecutor(reg), out, name, **plan_args)


def cluster_batch(reg, out: Path, name: str, workers: int, threads: int, **plan_args) -> tuple[dict, float]:
    """The batch on a fresh local cluster whose workers have loaded their plugins; and that start-up."""
    executor = local_dask(workers, threads_per_worker=threads)
    t0 = time.perf_counter()
    client, close = executor.client_factory()
    try:
        client.run(warm_up)  # each worker loads its plugins once (imports casadi, torch, zenoh, ...)
        startup = time.perf_counter() - t0
        warm = DaskExecutor("local", lambda: (client, lambda: None), workers, threads)
        return batch(reg, warm, out, name, **plan_args), startup
    finally:
        close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--threads-per-worker", type=int, default=1)
    ap.add_argument("--sequential-threads", type=int, default=1,
                    help="also run each batch sequentially with BLAS/OpenMP capped at this (0: skip)")
    ap.add_argument("--mintime-step", type=float, default=6.0, help="mintime collocation step [m]")
    ap.add_argument("--mintime-repetitions", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="also write the Markdown table here")
    args = ap.parse_args()
    load_before = os.getloadavg()[0]
    env_threads = ", ".join(f"{k}={os.environ[k]}" for k in THREADS if k in os.environ) or "not set"
    reg = load_registry()
    out = Path(tempfile.mkdtemp(prefix="parallel-"))
    batches = {
        "small (cl, mc → qss)": dict(initializers="cl,mc", solvers="qss", repetitions=3),
        "minimum time (cl, mc → mintime)": dict(initializers="cl,mc", solvers="mintime",
                                                repetitions=args.mintime_repetitions,
                                                options={"mintime.step_m": str(args.mintime_step)}),
    }
    rows = []
    for i, (label, plan_args) in enumerate(batches.items()):
        seq = batch(reg, SequentialExecutor(reg), out, f"seq-{i}", **plan_args)
        capped = None
        if args.sequential_threads:
            with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
                capped = pool.submit(capped_batch, args.sequential_threads, out, f"seq1-{i}", plan_args).result()
        par, startup = cluster_batch(reg, out, f"par-{i}", args.workers, args.threads_per_worker, **plan_args)
        overhead = (seq["wall_s"] - seq["inside_s"]) / seq["runs"]
        rows.append((label, seq, capped, par, startup, overhead))
        print(label, {"sequential": seq, "sequential capped": capped, "cluster": par}, flush=True)
    info = machine_info()
    import casadi
    w, t, c = args.workers, args.threads_per_worker, args.sequential_threads
    lines = [
        f"Machine: {info['cpu']}, {info['cpu_count']} cores, Python {info['python']}, "
        f"dask.distributed {__import__('distributed').__version__}, CasADi {casadi.__version__}; 1-min load "
        f"average before {load_before:.2f}. 'sequential': this process, its BLAS/OpenMP threads as the "
        f"environment leaves them ({env_threads}); "
        f"'sequential, {c} thread': a fresh process with {', '.join(THREADS)} = {c}; "
        f"{w} workers with {t} thread(s) each, the same variables set.",
        "",
        f"| batch | runs | sequential [s] | sequential, {c} thread [s] | {w} workers [s] | speedup | "
        f"speedup vs {c}-thread sequential | mean time inside a run: sequential / {w} workers [s] | "
        "cluster start + plugin load [s] | harness overhead per run (sequential) [ms] | overhead / mean solve |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, seq, capped, par, startup, overhead in rows:
        cap_wall = f"{capped['wall_s']:.1f}" if capped else "–"
        cap_speed = f"{capped['wall_s'] / par['wall_s']:.2f}×" if capped else "–"
        lines.append(f"| {label} | {seq['runs']} ({seq['ok']} ok) | {seq['wall_s']:.1f} | {cap_wall} | "
                     f"{par['wall_s']:.1f} | {seq['wall_s'] / par['wall_s']:.2f}× | {cap_speed} | "
                     f"{seq['inside_mean_s']:.2f} / {par['inside_mean_s']:.2f} | {startup:.1f} | "
                     f"{1000 * overhead:.1f} | {100 * overhead / max(seq['solve_mean_s'], 1e-9):.2f} % |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
