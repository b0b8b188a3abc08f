"""Multipliers across a change of grid (issue 25, item 5): mapped against the fine optimum's own, and what they save.

    python benchmarks/multiplier_mapping.py [--track hairpin] [--steps 24,12] [--mu 1e-5,1e-4,1e-3]
    python benchmarks/multiplier_mapping.py --track tum:Spielberg --steps 12,3 --mu 1e-4 --starts fine-primal,fine-multipliers

``f1`` car, geometry seed from the centerline, verify off. Both grids are solved cold; the
coarse solution is mapped onto the fine grid by :func:`racebench.mintime.warm.warm_point` and
:func:`racebench.mintime.warm.regrid_multipliers`. Prints, with the load average beside each table:

- **per kind** (unless ``--no-compare``): the mapped multipliers against the fine optimum's own
  for every row kind and bounded column. ``fit``: the factor that best scales the mapped onto
  the fine ones (1 = the scaling is right); ``error``: ‖mapped − fine‖ / ‖fine‖ point by
  point; ``total``: Σ fine / Σ mapped along the lap (1 = each kind's total is kept);
- **isolated**: the fine solve from the fine optimum's primal with the mapped multipliers, and
  from the mapped primal with the fine optimum's multipliers (which half of the start costs);
- **starts**: the fine solve from the mapped point, primal only (μ₀ = bound push) and with the
  mapped multipliers (IPOPT's warm start, μ₀ = pushes), for each ``--mu``.
Iterations are exact; the seconds depend on load.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if "RACEBENCH_DATA" not in os.environ and (REPO.parent / "shared" / "data").is_dir():
    os.environ["RACEBENCH_DATA"] = str(REPO.parent / "shared" / "data")

from racebench.mintime.config import parse_options  # noqa: E402
from racebench.mintime.model import NX  # noqa: E402
from racebench.mintime.nlp import Transcription  # noqa: E402
from racebench.mintime.seed import geometry_seed  # noqa: E402
from racebench.mintime.solve import solver_track  # noqa: E402
from racebench.mintime.warm import (column_scales, regrid_multipliers, rows_per_interval, stored_solution,  # noqa: E402
                                    warm_point)
from racebench.raceline import Raceline  # noqa: E402
from racebench.vehicle import load_vehicle  # noqa: E402

VEHICLES = REPO / "racebench" / "plugins" / "vehicles"
PUSHES = ("warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
          "warm_start_slack_bound_frac", "warm_start_mult_bound_push")
STATES = ("v", "beta", "omega_z", "n", "xi")
BOUNDED = ("v", "beta", "omega_z", "n", "xi", "delta", "f_drive", "f_brake")
"""The bounded columns of an interval's block (states at the grid point, then the controls)."""


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def load_track(name: str, step_m: float):
    if name.startswith("tum:"):
        from racebench.plugins.tracks.tum import TumTracks

        return TumTracks().load(name[4:], step_m)
    from racebench.plugins.tracks.builtin import BuiltinTracks

    return BuiltinTracks().load(name, step_m)


def transcription(track, car, step_m: float) -> Transcription:
    return Transcription(solver_track(track, step_m), car, parse_options({"step_m": str(step_m), "verify": "false"}, car))


def cold(tr: Transcription):
    init = geometry_seed(tr.grid, Raceline(tr.grid.track, np.zeros(tr.grid.n)), tr.vehicle, tr.cfg.v_guess_mps)
    return tr.solve(tr.pack(init.x, init.u, init.xc))


def row_groups(tr: Transcription) -> dict[str, np.ndarray]:
    """Masks over one interval's rows: each dynamics row per state, each path kind at the end
    and at the collocation points."""
    d, rows = tr.grid.colloc.degree, rows_per_interval(tr)
    idx = np.arange(rows)
    groups = {f"collocation {s}": (idx < NX * d) & (idx % NX == i) for i, s in enumerate(STATES)}
    groups |= {f"continuity {s}": idx == NX * d + i for i, s in enumerate(STATES)}
    end = NX * d + NX
    names = ["power", "friction", "friction", "friction", "friction", "load_transfer", "pedal",
             "rate_steer", "rate_drive", "rate_brake"]
    at_points = np.array(["—"] * end + [f"{k} (end)" for k in names] + [f"{k} (colloc.)" for k in names[:6]] * tr.n_alg)
    groups |= {k: at_points == k for k in dict.fromkeys(at_points[end:])}
    return groups


def compare(mapped: np.ndarray, own: np.ndarray) -> tuple[float, float, float]:
    """(fit, pointwise error, ratio of totals) of mapped multipliers against a solution's own."""
    m, t = mapped.ravel(), own.ravel()
    fit = float(m @ t / (m @ m)) if m @ m > 0 else float("nan")
    err = float(np.linalg.norm(m - t) / np.linalg.norm(t)) if np.any(t) else float("nan")
    total = float(t.sum() / m.sum()) if m.sum() else float("nan")
    return fit, err, total


def per_kind(tf: Transcription, fine, lam_x: np.ndarray, lam_g: np.ndarray) -> list[str]:
    rows, n = rows_per_interval(tf), tf.grid.n
    out = ["| multipliers of | ‖fine‖ | fit | error | total |", "|---|---|---|---|---|"]
    own_g, map_g = fine.lam_g[:n * rows].reshape(n, rows), lam_g[:n * rows].reshape(n, rows)
    for name, mask in row_groups(tf).items():
        fit, err, total = compare(map_g[:, mask], own_g[:, mask])
        out.append(f"| {name} | {np.linalg.norm(own_g[:, mask]):.3g} | {fit:.3f} | {err:.3f} | {total:.3f} |")
    sc = column_scales(tf)
    own_x, map_x = (v.reshape(n, -1) / sc for v in (fine.lam_x, lam_x))
    for j, name in enumerate(BOUNDED):
        fit, err, total = compare(map_x[:, j], own_x[:, j])
        out.append(f"| bound of {name} | {np.linalg.norm(own_x[:, j]):.3g} | {fit:.3f} | {err:.3f} | {total:.3f} |")
    return out


def warm(mu: float) -> dict:
    return {"warm_start_init_point": "yes", "mu_init": mu, **{p: mu for p in PUSHES}}


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="hairpin")
    ap.add_argument("--steps", default="24,12", help="coarse,fine [m]")
    ap.add_argument("--mu", default="1e-5,1e-4,1e-3")
    ap.add_argument("--starts", default="primal,mapped,fine-primal,fine-multipliers",
                    help="which fine starts to run (fine-*: the isolated starts, not with --no-compare)")
    ap.add_argument("--no-compare", action="store_true", help="skip the fine cold solve, the per-kind table and the isolated starts")
    args = ap.parse_args()
    coarse_m, fine_m = (float(s) for s in args.steps.split(","))
    car = load_vehicle(VEHICLES / "f1.toml")
    track = load_track(args.track, fine_m)
    tc, tf = transcription(track, car, coarse_m), transcription(track, car, fine_m)
    print(f"{args.track}, f1, {coarse_m:g} m → {fine_m:g} m ({tc.grid.n} → {tf.grid.n} intervals); {load()}\n", flush=True)
    coarse, t_coarse = timed(lambda: cold(tc))
    stored = stored_solution(tc, coarse, "")
    point = warm_point(stored, tf)
    lam_x, lam_g = regrid_multipliers(stored, tf)
    rows = [f"coarse: {coarse.iterations} iterations, {t_coarse:.1f} s; θ₀ of the mapped point {tf.violation(point.w):.2g}\n",
            "| fine solve from | μ₀ | iterations | wall [s] | lap [s] |", "|---|---|---|---|---|"]
    if not args.no_compare:
        fine, t_fine = timed(lambda: cold(tf))
        rows.append(f"| the centerline (cold) | 0.1 | {fine.iterations} | {t_fine:.1f} | {fine.lap_time_s:.5f} |")
        print("\n".join(per_kind(tf, fine, lam_x, lam_g)), f"\n({load()})\n", flush=True)
    for mu in (float(m) for m in args.mu.split(",")):
        starts = {"primal": ("mapped primal only", point.w, None, None, {"mu_init": mu, "bound_push": mu, "bound_frac": mu}),
                  "mapped": ("mapped primal + mapped multipliers", point.w, lam_x, lam_g, warm(mu))}
        if not args.no_compare:
            starts |= {"fine-primal": ("fine optimum's primal + mapped multipliers", fine.w, lam_x, lam_g, warm(mu)),
                       "fine-multipliers": ("mapped primal + fine optimum's multipliers", point.w, fine.lam_x, fine.lam_g, warm(mu))}
        for label, w0, lx, lg, opts in (v for k, v in starts.items() if k in args.starts.split(",")):
            sol, t = timed(lambda: tf.solve(w0, lx, lg, ipopt=opts))
            rows.append(f"| {label} | {mu:g} | {sol.iterations} | {t:.1f} | {sol.lap_time_s:.5f} |")
            print(rows[-1], flush=True)
    print("\n" + "\n".join(rows), f"\n({load()})", flush=True)


if __name__ == "__main__":
    main()
