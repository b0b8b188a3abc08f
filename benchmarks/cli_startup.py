"""Start-up time of ``bench --help`` and ``bench list`` (issue 21, item 3), optionally against another checkout.

    python benchmarks/cli_startup.py [-n 5] [--compare PATH]

Each command runs ``-n`` times in a fresh interpreter (a subprocess, as a user starts ``bench``):
the wall time of the whole process, interpreter start included; the table gives the median and
the minimum. A checkout runs with ``PYTHONPATH`` = the checkout (and its example plugin,
``examples/racebench-shortest``, which would otherwise come from wherever it was installed) and
its root as the working directory. ``--compare PATH`` does the same for a second checkout,
interleaved run by run so that a change of load hits both alike. Also printed: the machine (CPU
model, cores, load average at the start) and the heavy modules each command left in
``sys.modules``. Set ``RACEBENCH_DATA`` as for any run (``bench list`` lists the TUM tracks).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "casadi", "cvxpy", "clarabel", "scipy", "pandas", "pyarrow", "distributed", "dask", "zenoh",
         "matplotlib", "rosbags")
COMMANDS = (("--help",), ("list",))
PROBE = """
import sys
from racebench.harness.cli import main
try:
    main(sys.argv[1:], prog_name="bench")
except SystemExit as exc:
    code = exc.code
print("HEAVY=" + ",".join(m for m in {heavy!r} if m in sys.modules), file=sys.stderr)
sys.exit(code)
""".format(heavy=HEAVY)
"""``bench`` as its console script runs it, reporting the heavy modules loaded on stderr."""


def run_once(checkout: Path, args: tuple[str, ...]) -> tuple[float, list[str]]:
    """Wall time [s] of one ``bench ARGS`` in ``checkout`` and the heavy modules it imported."""
    paths = [str(checkout)]
    example = checkout / "examples" / "racebench-shortest"
    if example.is_dir():
        paths.append(str(example))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=checkout, env=env, capture_output=True,
                          text=True, timeout=300)
    wall_s = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench {' '.join(args)} in {checkout} failed (rc {proc.returncode}):\n{proc.stderr}")
    heavy = proc.stderr.strip().splitlines()[-1].removeprefix("HEAVY=")
    return wall_s, [m for m in heavy.split(",") if m]


def machine() -> str:
    """CPU model, cores and the load average now (1, 5, 15 min)."""
    model = ""
    try:
        model = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                     if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return f"{model or 'unknown CPU'}, {os.cpu_count()} cores; load average {load} (1, 5, 15 min) at start"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", "--runs", type=int, default=5, help="runs per command and checkout (default 5)")
    ap.add_argument("--compare", type=Path, default=None, metavar="PATH", help="another checkout to time alongside")
    args = ap.parse_args()
    checkouts = {"this": ROOT}
    if args.compare is not None:
        checkouts["compare"] = args.compare.resolve()
    print(f"machine: {machine()}")
    for label, path in checkouts.items():
        print(f"{label}: {path}")
    times = {(c, cmd): [] for c in checkouts for cmd in COMMANDS}
    heavy = {}
    for cmd in COMMANDS:
        run_once(ROOT, cmd)  # warm the file cache once, untimed
        for _ in range(args.runs):
            for label, path in checkouts.items():
                wall_s, mods = run_once(path, cmd)
                times[(label, cmd)].append(wall_s)
                heavy[(label, cmd)] = mods
    print(f"\n| command | checkout | median [s] | min [s] | heavy modules loaded |\n|---|---|---:|---:|---|")
    for cmd in COMMANDS:
        for label in checkouts:
            t = times[(label, cmd)]
            print(f"| bench {' '.join(cmd)} | {label} | {statistics.median(t):.2f} | {min(t):.2f} | "
                  f"{', '.join(heavy[(label, cmd)]) or 'none'} |")
    print(f"\n{args.runs} runs each; load average at the end {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
