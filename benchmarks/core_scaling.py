"""What the machine's cores give: one process alone against two at once, for a pure-Python loop
and a memory-bound numpy loop (BLAS/OpenMP capped at one thread). A throughput near 2× means the
cores are real and unshared; on a virtual machine whose host shares its cores it varies from run
to run (docs/distributed.md).

    python benchmarks/core_scaling.py
"""

from __future__ import annotations

import os

os.environ.update({"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})

import multiprocessing  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def python_loop(_=None) -> float:
    t0, total = time.perf_counter(), 0
    for i in range(15_000_000):
        total += i
    return time.perf_counter() - t0


def memory_loop(_=None) -> float:
    a = np.random.default_rng(0).random(20_000_000)  # 160 MB, far beyond the caches
    t0 = time.perf_counter()
    for _ in range(20):
        a = a * 1.0000001 + 1e-9
    return time.perf_counter() - t0


def main() -> None:
    print(f"{os.cpu_count()} cores, 1-min load average before {os.getloadavg()[0]:.2f}")
    print("| loop | one process alone [s] | two at once, each [s] | throughput of two |\n|---|---|---|---|")
    for job in (python_loop, memory_loop):
        alone = job()
        with multiprocessing.get_context("spawn").Pool(2) as pool:
            pair = pool.map(job, [0, 1])
        print(f"| {job.__name__} | {alone:.2f} | {pair[0]:.2f} / {pair[1]:.2f} | {2 * alone / max(pair):.2f}× |")


if __name__ == "__main__":
    main()
