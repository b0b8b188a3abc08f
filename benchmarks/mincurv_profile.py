"""Where the minimum-curvature line's time goes, per TUM track; optionally against an older revision.

    RACEBENCH_DATA=../shared/data python benchmarks/mincurv_profile.py [--tracks Spielberg,Monza]
        [--repeat 2] [--compare be69565 --rounds 2]

Per track (2 m step, f1's 2.5 m optimization width, the ``mc`` defaults): the best of ``repeat``
calls of ``min_curvature`` and that call's split: ``jacobian`` (the QP data at each line),
``qp_assembly`` (P, q, A, b), ``piqp_setup`` / ``piqp_solve`` (PIQP's set-up and its
interior-point iterations; the default backend), ``clarabel_setup`` (Clarabel's constructor:
equilibration, KKT ordering, symbolic factorization; where Clarabel solves a QP PIQP did not, or
with ``--backend clarabel``), ``clarabel_solve`` (its interior-point iterations),
``step_control`` (each new line's true cost), the rest (bounds, the pattern); and the call's CPU
time (``time.process_time``: on a shared machine closer to what an idle one would take). Nothing is cached
between calls (no line cache, a fresh Clarabel solver per QP), so every call computes.

``--compare REV`` also runs ``git archive REV racebench`` (the old path) in a child process,
alternating old and new for ``rounds`` rounds (best per track over the rounds, so both see the
same load), and prints median and max over the tracks of both, and how far the two lines and
objectives are apart. Prints markdown tables and the machine with its load average.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SPLIT = ("jacobian", "qp_assembly", "piqp_setup", "piqp_solve", "clarabel_setup", "clarabel_solve", "step_control")


def measure(names: list[str], repeat: int, out_npz: str | None, backend: str | None = None) -> list[dict]:
    """One row per track: best wall time of ``repeat`` calls and that call's split (``backend``:
    ``min_curvature``'s, None for its default)."""
    from racebench import mincurv as mc
    from racebench.harness.plugins import load_registry

    reg = load_registry()
    width = reg.vehicle("f1").optimization_width_m
    rows, lines = [], {}
    for name in names:
        track = reg.track_providers["tum"].load(name, 2.0)
        best = None
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            res = mc.min_curvature(track, width, **({"backend": backend} if backend else {}))
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if best is None or wall < best[0]:
                best = (wall, cpu, res)
        wall, cpu, res = best
        split = {k: res.timings_s.get(k, 0.0) for k in SPLIT}  # an older revision has no PIQP
        rows.append({"track": name, "n": track.n_points, "wall_s": wall, "cpu_s": cpu, "iqp": res.iterations,
                     "ipm": int(sum(h["qp_iterations"] for h in res.history)), "objective": res.objective,
                     "other_s": wall - sum(v for v in split.values() if np.isfinite(v)), **split})
        lines[name] = res.d_m
    if out_npz:
        np.savez(out_npz, **lines)
    return rows


def child(rev_dir: Path | None, names, repeat, npz, backend: str | None = None) -> list[dict]:
    """``measure`` in a fresh process, importing racebench from ``rev_dir`` (or this checkout)."""
    from racebench.data import DATA_ENV, root_of

    # an exported revision has no checkout beside the data: tell it where this one found them
    data = root_of("tracks/tum-racetrack-database")
    env = dict(os.environ, PYTHONPATH=str(rev_dir or ROOT), **({DATA_ENV: str(data)} if data else {}))
    cmd = [sys.executable, __file__, "--child", "--tracks", ",".join(names), "--repeat", str(repeat), "--npz", npz,
           *(["--backend", backend] if backend else [])]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=ROOT)
    if proc.returncode:
        sys.exit(f"error: the measurement with racebench from {rev_dir or ROOT} failed:\n{proc.stderr}")
    out = proc.stdout
    return json.loads(out.strip().splitlines()[-1])


def export(rev: str, into: Path) -> Path:
    """``racebench/`` of git revision ``rev`` unpacked under ``into``."""
    tar = into / "rev.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(tar), rev, "racebench"], check=True)
    with tarfile.open(tar) as fh:
        fh.extractall(into, filter="data")
    return into


def table(rows: list[dict]) -> str:
    out = ["| track | N | IQP it | QP solver it | total s | jacobian | QP assembly | PIQP setup | PIQP IPM | "
           "Clarabel setup | Clarabel IPM | step control | other |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['track']} | {r['n']} | {r['iqp']} | {r['ipm']} | {r['wall_s']:.3f} | "
                   + " | ".join(f"{r[k]:.3f}" for k in SPLIT) + f" | {r['other_s']:.3f} |")
    tot = {k: sum(r[k] for r in rows) for k in ("wall_s", *SPLIT, "other_s")}
    out.append("| **share of the total** | | | | 100 % | "
               + " | ".join(f"{100 * tot[k] / tot['wall_s']:.1f} %" for k in (*SPLIT, "other_s")) + " |")
    return "\n".join(out)


def summary(label: str, rows: list[dict]) -> str:
    t, c = np.array([r["wall_s"] for r in rows]), np.array([r["cpu_s"] for r in rows])
    return (f"| {label} | {np.median(t):.3f} | {t.max():.3f} | {t.mean():.3f} | {np.median(c):.3f} | "
            f"{c.max():.3f} | {len(rows)} |")


SUMMARY_HEAD = ("| {} | median s | max s | mean s | CPU median s | CPU max s | tracks |\n"
                "|---|---:|---:|---:|---:|---:|---:|")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", default=None, help="comma-separated TUM names (default: all 21)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--compare", default=None, help="git revision whose racebench/ is the 'before'")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--backend", default=None, help="this checkout's backend (default: its default)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--npz", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.tracks:
        names = args.tracks.split(",")
    else:
        from racebench.harness.plugins import load_registry

        names = load_registry().track_providers["tum"].names()
    if args.child:
        print(json.dumps(measure(names, args.repeat, args.npz, args.backend)))
        return
    from racebench.harness.machine import machine_info

    info = machine_info()
    load0 = os.getloadavg()[0]
    if args.compare is None:
        rows = measure(names, args.repeat, None, args.backend)
        load1 = os.getloadavg()[0]
        print(f"Machine: {info['cpu_count']} cores ({info['cpu']}), piqp {info['version_piqp']}, clarabel {info['version_clarabel']}; "
              f"load average (1 min) {load0:.2f} before, {load1:.2f} after; best of {args.repeat} calls.\n")
        print(table(rows))
        print("\n" + SUMMARY_HEAD.format("`min_curvature` per TUM track"))
        print(summary("this checkout", rows))
        return
    with tempfile.TemporaryDirectory() as tmp:
        old_dir = export(args.compare, Path(tmp))
        best: dict[str, dict[str, dict]] = {"old": {}, "new": {}}
        for _ in range(args.rounds):
            for key, where in (("old", old_dir), ("new", None)):
                for r in child(where, names, args.repeat, f"{tmp}/{key}.npz", None if where else args.backend):
                    if r["track"] not in best[key] or r["wall_s"] < best[key][r["track"]]["wall_s"]:
                        best[key][r["track"]] = r
        old_lines, new_lines = np.load(f"{tmp}/old.npz"), np.load(f"{tmp}/new.npz")
        dd = max(float(np.max(np.abs(old_lines[n] - new_lines[n]))) for n in names)
        dobj = max(abs(best["new"][n]["objective"] / best["old"][n]["objective"] - 1) for n in names)
        same = all(np.array_equal(old_lines[n], new_lines[n]) for n in names)
    load1 = os.getloadavg()[0]
    print(f"Machine: {info['cpu_count']} cores ({info['cpu']}), piqp {info['version_piqp']}, clarabel {info['version_clarabel']}; "
          f"load average (1 min) {load0:.2f} before, {load1:.2f} after; best of {args.repeat} calls × "
          f"{args.rounds} alternating rounds.\n")
    print(table([best["new"][n] for n in names]))
    print("\n" + SUMMARY_HEAD.format("`min_curvature` per TUM track"))
    print(summary(f"before ({args.compare})", [best["old"][n] for n in names]))
    print(summary("after (this checkout)", [best["new"][n] for n in names]))
    print(f"\nLines bit-identical before/after: {'yes' if same else 'no'}; max |Δd| {dd:.1e} m, "
          f"max relative objective difference {dobj:.1e}.")


if __name__ == "__main__":
    main()
