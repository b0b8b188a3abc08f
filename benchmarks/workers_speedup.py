"""``bench run --workers 2`` against a sequential ``bench run`` on a batch of short runs (issue 22).

    RACEBENCH_DATA=../shared/data python benchmarks/workers_speedup.py [--workers 2] [--repeat 1]

The batch: ``bench run --solver mincurv --init cl,mc --track all`` (the 21 TUM circuits and the 5
built-in tracks, two seeds: 52 runs of about a second or two each), where start-up costs show.
Each command runs as a user runs it, in a fresh process with a fresh output folder, so the wall
time includes the interpreter, the plugins, the cluster's start and its workers' imports. The
two are interleaved (``--repeat`` times) so that a change of load hits both alike. Prints the
machine (CPU, cores, load average before and after) and a markdown table with the speedup.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BATCH = ("run", "--solver", "mincurv", "--init", "cl,mc", "--track", "all")


def bench_run(out: Path, name: str, extra: tuple[str, ...] = ()) -> dict:
    """One ``bench run`` of the batch in a fresh process: wall time, runs, ok runs, the seconds
    until the first run started (start-up: interpreter, plugins, planning, the cluster) and the
    summed time inside the runs (generation + solve: grows when the cores are contended)."""
    start = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "racebench.harness.cli", *BATCH, *extra, "--out", str(out),
                           "--name", name], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall_s = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench {' '.join(BATCH + extra)} failed (rc {proc.returncode}):\n{proc.stderr[-2000:]}")
    rows = [json.loads(p.read_text()) for p in (out / name / "runs").glob("*.json")]
    first = min(datetime.fromisoformat(r["timestamp"]) for r in rows)
    return {"wall_s": wall_s, "runs": len(rows), "ok": sum(r["status"] == "ok" for r in rows),
            "startup_s": (first - start).total_seconds(),
            "inside_s": sum((r.get("init_time_s") or 0) + (r.get("solve_time_s") or 0) for r in rows)}


def cpu_model() -> str:
    try:
        return next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name"))
    except (OSError, StopIteration):
        return "unknown CPU"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1, help="interleaved pairs of batches (default 1)")
    args = ap.parse_args()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; load average {load} (1, 5, 15 min) before")
    seq, par = [], []
    with tempfile.TemporaryDirectory(prefix="racebench-workers-") as tmp:
        for i in range(args.repeat):
            seq.append(bench_run(Path(tmp), f"seq{i}"))
            par.append(bench_run(Path(tmp), f"par{i}", ("--workers", str(args.workers))))
    runs = {r["runs"] for r in seq + par}
    print("\n| executor | runs (ok) | wall [s] | speedup | until the first run [s] | inside the runs, summed [s] |\n"
          "|---|---:|---:|---:|---:|---:|")
    for label, results in (("sequential", seq), (f"--workers {args.workers}", par)):
        for r, s in zip(results, seq):
            print(f"| {label} | {r['runs']} ({r['ok']}) | {r['wall_s']:.1f} | {s['wall_s'] / r['wall_s']:.2f}× | "
                  f"{r['startup_s']:.1f} | {r['inside_s']:.1f} |")
    print(f"\nruns per batch: {sorted(runs)}; load average {os.getloadavg()[0]:.2f} (1 min) after")


if __name__ == "__main__":
    main()
