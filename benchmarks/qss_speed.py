"""Wall time of the QSS speed profile (and of loading each track) on every TUM track at 2.0 m.

    RACEBENCH_DATA=../shared/data python benchmarks/qss_speed.py
"""

from __future__ import annotations

import platform
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from racebench.harness.machine import machine_info
from racebench.qss import solve_qss
from racebench.plugins.tracks.tum import TumTracks
from racebench.raceline import Raceline
from racebench.vehicle import load_vehicle
from racebench.plugins.vehicles.builtin import racebench_vehicles


def best_of(fn, repeat=20):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    f1 = load_vehicle(next(p for p in racebench_vehicles() if p.stem == "f1"))
    tum = TumTracks()
    table = Table(title="QSS on TUM tracks, 2.0 m grid, f1 vehicle (best of 20)")
    for col in ("track", "points", "load [ms]", "qss [ms]", "lap cl [s]", "lap tum-raceline [s]"):
        table.add_column(col, justify="right")
    qss_ms = []
    for name in tum.names():
        t_load = best_of(lambda: tum.load(name, 2.0), repeat=3)
        track = tum.load(name, 2.0)
        cl = Raceline(track, np.zeros(track.n_points))
        cl.kappa_radpm  # geometry is not part of the speed profile's time
        t_qss = best_of(lambda: solve_qss(cl, f1))
        tr = solve_qss(Raceline(track, track.lines["tum-raceline"]), f1)
        qss_ms.append(1e3 * t_qss)
        table.add_row(name, str(track.n_points), f"{1e3 * t_load:.0f}", f"{1e3 * t_qss:.1f}",
                      f"{solve_qss(cl, f1).lap_time_s:.2f}", f"{tr.lap_time_s:.2f}")
    console = Console(width=120)
    console.print(table)
    info = machine_info()
    console.print(f"qss mean {np.mean(qss_ms):.1f} ms, max {np.max(qss_ms):.1f} ms — "
                  f"{info['cpu']}, {info['cpu_count']} cores, Python {platform.python_version()}")


if __name__ == "__main__":
    main()
