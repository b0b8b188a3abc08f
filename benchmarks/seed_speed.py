"""Generation time of every installed initializer on every track, in one run.

    RACEBENCH_DATA=../shared/data python benchmarks/seed_speed.py [--vehicle f1] [--repeat 1]
        [--tracks builtin:hairpin,tum:Spa] [--init mc,f1nn]

Every initializer of ``bench list initializers`` (whatever is registered) on every track of the
builtin and TUM providers (2 m step), with the initializer's default options: the wall time of
``generate`` (and the process's CPU time), best of ``repeat`` calls per track, after one untimed warm-up call per initializer
(imports, checkpoints: a run pays those once per process). Tracks an initializer does not apply
to (its ``skip_reason``, e.g. no expert line for ``gt``) are counted, not timed, and so are
tracks narrower than the vehicle (``roboracer-l`` for the f1: no line fits); a failure is
counted with its first message. Prints one markdown table (median and max over the tracks, and
the slowest track) and the machine with its load average.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from racebench.errors import InputError, RacebenchError
from racebench.harness.machine import machine_info
from racebench.harness.plugins import load_registry
from racebench.options import resolve

PROVIDERS = ("builtin", "tum")


def all_tracks(reg, step_m: float, only: list[str] | None):
    """(spec, Track) of every builtin and TUM track, or of ``only`` ("provider:name")."""
    specs = only or [f"{p}:{n}" for p in PROVIDERS if p in reg.track_providers
                     for n in reg.track_providers[p].names()]
    out = []
    for spec in specs:
        provider, name = spec.split(":", 1)
        out.append((spec, reg.track_providers[provider].load(name, step_m)))
    return out


def time_one(init, track, vehicle, options, repeat: int) -> tuple[float, float]:
    """(wall, CPU) seconds of the fastest of ``repeat`` calls; CPU is this process's
    ``time.process_time`` (all its threads): on a shared machine nearer to an idle wall time."""
    best = (float("inf"), float("inf"))
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        init.generate(track, vehicle, options)
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="f1")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--step", type=float, default=2.0)
    ap.add_argument("--tracks", default=None, help="comma-separated provider:name (default: builtin and TUM)")
    ap.add_argument("--init", default=None, help="comma-separated initializers (default: all registered)")
    args = ap.parse_args()
    reg = load_registry()
    vehicle = reg.vehicle(args.vehicle)
    tracks, too_narrow = [], []
    for spec, track in all_tracks(reg, args.step, args.tracks.split(",") if args.tracks else None):
        try:
            track.check_fits(vehicle.optimization_width_m)
            tracks.append((spec, track))
        except InputError:
            too_narrow.append(spec)  # no line of this vehicle fits: not a generation time
    names = args.init.split(",") if args.init else list(reg.initializers)
    # an initializer that starts from a stored solution (``warm``) needs a results folder: not a generation time
    needs_folder = [n for n in names if getattr(reg.initializers[n], "uses_results_folder", False)]
    names = [n for n in names if n not in needs_folder]
    load0 = os.getloadavg()[0]
    rows = []
    for name in names:
        init = reg.initializers[name]
        options = resolve(init)
        applicable = [(s, t) for s, t in tracks if init.skip_reason(t, vehicle) is None]
        times, failed, first_error = {}, 0, ""
        for i, (spec, track) in enumerate(applicable):
            try:
                if i == 0:
                    init.generate(track, vehicle, options)  # warm-up: imports, checkpoints
                times[spec] = time_one(init, track, vehicle, options, args.repeat)
            except RacebenchError as exc:
                failed += 1
                first_error = first_error or f"{spec}: {exc}"
        t = np.array(list(times.values())).reshape(-1, 2)
        slowest = max(times, key=lambda k: times[k][0]) if times else "—"
        stats = [float(f(t[:, c])) if len(t) else float("nan") for c in (0, 1) for f in (np.median, np.max)]
        rows.append((name, len(times), len(tracks) - len(applicable), failed, *stats, slowest, first_error))
        print(f"{name}: {len(times)} tracks timed", flush=True)
    load1 = os.getloadavg()[0]
    info = machine_info()
    print(f"\nMachine: {info['cpu_count']} cores ({info['cpu']}), Python {info['python']}; load average "
          f"(1 min) {load0:.2f} before, {load1:.2f} after. Vehicle {args.vehicle}, {args.step} m step, "
          f"default options, best of {args.repeat} call(s) per track after one warm-up call.\n")
    print("| initializer | tracks timed | not applicable | failed | median ms | max ms | CPU median ms | "
          "CPU max ms | slowest track |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for name, n_ok, n_skip, n_fail, *stats, slowest, _ in rows:
        cells = " | ".join(f"{1e3 * v:.2f}" if v < 0.1 else f"{1e3 * v:.0f}" for v in stats)
        print(f"| `{name}` | {n_ok} | {n_skip} | {n_fail} | {cells} | {slowest} |")
    if too_narrow:
        print(f"\nNot timed: {', '.join(too_narrow)} (narrower than the {args.vehicle}'s "
              f"{vehicle.optimization_width_m} m optimization width).")
    if needs_folder:
        print(f"\nNot timed: {', '.join(needs_folder)} (starts from a stored solution in a results folder: "
              "its time is reading and mapping that solution, recorded as init_time_s in each row).")
    for name, *_, err in rows:
        if err:
            print(f"\n{name}, first failure: {err}")


if __name__ == "__main__":
    main()
