"""Generation time of every installed initializer on every track, in one run.

    RACEBENCH_DATA=../shared/data python benchmarks/seed_speed.py [--vehicle f1] [--repeat 1]
        [--tracks builtin:hairpin,tum:Spa] [--init mc,f1nn]

Every initializer of ``bench list initializers`` (whatever is registered) on every track of the
builtin and TUM providers (2 m step), with the initializer's default options: the wall time of
``generate``, best of ``repeat`` calls per track, after one untimed warm-up call per initializer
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


def time_one(init, track, vehicle, options, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        init.generate(track, vehicle, options)
        best = min(best, time.perf_counter() - t0)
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
        t = np.array(list(times.values()))
        slowest = max(times, key=times.get) if times else "—"
        rows.append((name, len(times), len(tracks) - len(applicable), failed,
                     float(np.median(t)) if len(t) else float("nan"), float(t.max()) if len(t) else float("nan"),
                     slowest, first_error))
        print(f"{name}: {len(times)} tracks timed", flush=True)
    load1 = os.getloadavg()[0]
    info = machine_info()
    print(f"\nMachine: {info['cpu_count']} cores ({info['cpu']}), Python {info['python']}; load average "
          f"(1 min) {load0:.2f} before, {load1:.2f} after. Vehicle {args.vehicle}, {args.step} m step, "
          f"default options, best of {args.repeat} call(s) per track after one warm-up call.\n")
    print("| initializer | tracks timed | not applicable | failed | median ms | max ms | slowest track |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for name, n_ok, n_skip, n_fail, med, mx, slowest, _ in rows:
        print(f"| `{name}` | {n_ok} | {n_skip} | {n_fail} | {1e3 * med:.2f} | {1e3 * mx:.1f} | {slowest} |")
    if too_narrow:
        print(f"\nNot timed: {', '.join(too_narrow)} (narrower than the {args.vehicle}'s "
              f"{vehicle.optimization_width_m} m optimization width).")
    for name, *_, err in rows:
        if err:
            print(f"\n{name}, first failure: {err}")


if __name__ == "__main__":
    main()
