"""Time of ``bench report`` on a small run: every seed with qss on the builtin tracks (30 rows).

    python benchmarks/report_speed.py [RUN_DIR]

Without RUN_DIR the run is made first (``bench run --init all --track builtin:... --solver qss``,
into a temporary folder). Prints the wall and CPU time of ``bench report`` as a user runs it
(a fresh process, with and without the figures) and, in this process, where the time goes:
reading the rows and Table II, Table I (which loads the plugins for the tracks' gt lines), the
figures by kind. CPU time is the figure to compare on a shared machine.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BUILTIN = "builtin:roboracer-l,builtin:hairpin,builtin:chicane,builtin:sweepers,builtin:figure-eight"


def bench(*args: str) -> tuple[float, float]:
    """Wall and CPU seconds of one ``bench`` command in a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "racebench.harness.cli", *args], check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def phases(run: Path, out: Path) -> dict[str, float]:
    """CPU seconds of each step of build_report, in this process."""
    from racebench.harness import plots, report, stats
    from racebench.harness.results import ResultStore

    spent: dict[str, float] = {}

    def timed(name, fn):
        def wrapper(*a, **k):
            t0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                spent[name] = spent.get(name, 0.0) + time.process_time() - t0
        return wrapper

    for name in ("plot_lines_speed", "plot_speed_profiles", "plot_boxes", "plot_convergence"):
        setattr(plots, name, timed(name, getattr(plots, name)))
    t0 = time.process_time()
    store = ResultStore(run)
    frame = report.load_frame(store)
    table2 = stats.table_ii(frame)
    spent["rows + Table II"] = time.process_time() - t0
    loader = report._default_loader()
    t0 = time.process_time()
    report.seed_errors(store, frame, loader)
    spent["Table I (+ plugins loaded)"] = time.process_time() - t0
    t0 = time.process_time()
    figures = report.write_plots(store, frame, table2, out, loader)
    spent[f"figures ({len(figures)})"] = time.process_time() - t0
    return spent


def main() -> None:
    if len(sys.argv) > 1:
        run = Path(sys.argv[1])
    else:
        run = Path(tempfile.mkdtemp()) / "qss"
        bench("run", "--init", "all", "--track", BUILTIN, "--solver", "qss", "--out", str(run.parent), "--name", "qss")
    rows = len(list((run / "runs").glob("*.json")))
    print(f"{run}: {rows} rows")
    for label, extra in (("bench report", ()), ("bench report --no-plots", ("--no-plots",))):
        wall, cpu = bench("report", str(run), "--out", tempfile.mkdtemp(), *extra)
        print(f"{label:26s} wall {wall:5.1f} s  cpu {cpu:5.1f} s")
    for name, seconds in phases(run, Path(tempfile.mkdtemp())).items():
        print(f"  {name:28s} cpu {seconds:5.2f} s")


if __name__ == "__main__":
    main()
