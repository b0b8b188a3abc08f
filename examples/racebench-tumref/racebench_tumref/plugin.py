"""The solver ``tumref``: TUM's ``opt_mintime`` itself, from a user's checkout, seeded by any
racebench initializer.

A run writes the racebench track as a TUM-format CSV (x, y, w_tr_right, w_tr_left, sampled at the
reference's ``stepsize_prep`` along the track's own spline) into a folder of its own and runs
:mod:`racebench_tumref.child` there, in a process of its own, with a time limit: the reference
imports and prepares the track itself (its spline regression, ``stepsize_reg`` = the run's step),
and solves with its own ``params/racecar.ini``, the run's vehicle mapped on
(:mod:`racebench_tumref.params`). The seed line sets n and ξ of IPOPT's initial point, v and the
rest stay the reference's (``seed=geometry``); ``seed=reference`` leaves its initial point alone.
The reference's line comes back on racebench's grid (where it crosses each normal of the track),
with its speed, its lap time, IPOPT's iterations, status and history.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from racebench import hookimpl
from racebench.errors import InputError
from racebench.options import Option
from racebench.raceline import Raceline, lap_time_from_speed
from racebench.track import Track
from racebench.types import SolverResult
from racebench.vehicle import Vehicle

from racebench_tumref import checkout
from racebench_tumref.params import check_vehicle, differences, read_ini, vehicle_pars

OPTIONS = (
    Option("path", str, "", f"the reference's checkout (TUMFTM/global_racetrajectory_optimization); empty: ${checkout.REF_ENV}"),
    Option("tph_path", str, "", f"trajectory_planning_helpers' checkout; empty: ${checkout.TPH_ENV}, else the installed package"),
    Option("step_m", float, None, "interval along the reference line [m] (its stepsize_reg); default: racecar.ini's (3 m); --step sets it",
           low=0, low_open=True),
    Option("seed", str, "geometry", "geometry: n and ξ of IPOPT's initial point from the seed line, the rest the reference's; "
           "reference: the reference's own initial point (v = 20 m/s, all else 0), the seed unused",
           choices=("geometry", "reference")),
    Option("timeout_s", float, 7200.0, "wall-time limit of one reference run [s] (inf: none)", low=0, low_open=True, allow_inf=True),
)
SUCCESS = "Solve_Succeeded"
"""The only status after which the reference exports its solution."""


class TumRefSolver:
    name = "tumref"
    description = "TUM opt_mintime itself (a user's checkout, $RACEBENCH_TUMREF_DIR), seeded by the run's initializer"
    options = OPTIONS

    def skip_reason(self, track, vehicle, initializer):
        checkout.check_environment()
        check_vehicle(vehicle)  # a field the reference cannot take is an error here, before any run
        return None

    def solve(self, seed: Raceline, vehicle: Vehicle, options: dict) -> SolverResult:
        t0 = time.perf_counter()
        found = checkout.locate(options)
        base = read_ini(found.ini)
        pars = vehicle_pars(base, vehicle)
        metrics = {"vehicle_changes_ini": float(len(differences(base, pars)))}
        step_m = options["step_m"] or float(base["stepsize_opts"]["stepsize_reg"])
        prep_m = min(float(base["stepsize_opts"]["stepsize_prep"]), step_m)
        pars["stepsize_opts"].update(stepsize_reg=step_m, stepsize_prep=prep_m)
        metrics["step_m"] = step_m
        with tempfile.TemporaryDirectory(prefix="tumref-") as tmp:
            job = Path(tmp)
            write_track_csv(seed.track, job / "track.csv", prep_m)
            np.save(job / "seed.npy", seed.xy)
            (job / "job.json").write_text(json.dumps({
                "ref_dir": str(found.reference), "tph_dir": str(found.tph) if found.tph else "",
                "seed": options["seed"], "pars": pars}))
            returncode, log = _run_child(job, options["timeout_s"])
            record = json.loads((job / "result.json").read_text()) if (job / "result.json").is_file() else {}
            arrays = dict(np.load(job / "result.npz")) if (job / "result.npz").is_file() else None
        result = _result(seed.track, record, arrays, returncode, log, options)
        result.metrics = {**metrics, **result.metrics}
        result.timings_s["total"] = time.perf_counter() - t0
        return result


def _result(track: Track, record: dict, arrays: dict | None, returncode, log: str, options: dict) -> SolverResult:
    """The run's result from what the child left: its statistics, and its line where it has one."""
    stats = record.get("stats", {})
    timings = {k: record[f"{k}_s"] for k in ("prep", "build") if f"{k}_s" in record}
    if "t_wall_total" in stats:
        timings["ipopt"] = float(stats["t_wall_total"])
    common = dict(solver_status=str(stats.get("return_status", "")), timings_s=timings,
                  iterations=int(stats["iter_count"]) if "iter_count" in stats else None,
                  history=record.get("history", []), metrics={k: float(v) for k, v in record.get("seed", {}).items()})
    if returncode == "timeout":
        return SolverResult(raceline=None, status="failed", **{**common, "solver_status": "timeout"},
                            message=f"the reference ran past tumref.timeout_s = {options['timeout_s']:g} s")
    if arrays is None or common["solver_status"] != SUCCESS:
        return SolverResult(raceline=None, status="failed", **common,
                            message=_failure(common["solver_status"], returncode, log))
    line = line_on_track(track, arrays, record["lap_time_s"])
    common["metrics"].update(intervals=float(record["intervals"]), reference_length_m=record["intervals"] * record["step_m"],
                             lap_time_on_grid_s=lap_time_from_speed(line.ds_m, line.v_mps))
    return SolverResult(raceline=line, **common)


def _run_child(job: Path, timeout_s: float) -> tuple[int | str, str]:
    """Run the child on ``job``; its exit code (or ``"timeout"``) and its printed log."""
    env = dict(os.environ, MPLBACKEND="Agg")
    package_root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH", "")) if p)
    with open(job / "reference.log", "w") as log:
        try:
            code = subprocess.run([sys.executable, "-m", "racebench_tumref.child", str(job)], stdout=log,
                                  stderr=subprocess.STDOUT, env=env, cwd=job,
                                  timeout=None if np.isinf(timeout_s) else timeout_s).returncode
        except subprocess.TimeoutExpired:
            code = "timeout"
    return code, (job / "reference.log").read_text(errors="replace")


def _failure(status: str, returncode, log: str) -> str:
    """Why a run has no line, in one line: IPOPT's status, else the child's last words."""
    if status:
        return f"the reference's IPOPT ended with {status}"
    last = next((ln.strip() for ln in reversed(log.splitlines()) if ln.strip()), "no output")
    return f"the reference stopped before IPOPT's answer (exit {returncode}): {last[:300]}"


def write_track_csv(track: Track, path: Path, spacing_m: float) -> None:
    """The track as the reference reads it: x, y, w_tr_right, w_tr_left, a point every
    ~``spacing_m`` along the track's own spline (its grid may be coarser than the reference's
    linear interpolation wants), starting at s = 0."""
    count = max(int(np.ceil(track.length_m / spacing_m)), 8)
    s = np.arange(count) * (track.length_m / count)
    x, y = track.position(s)
    rows = np.column_stack([x, y, track.interp(track.w_right_m, s), track.interp(track.w_left_m, s)])
    np.savetxt(path, rows, delimiter=",", fmt="%.6f", header="x_m,y_m,w_tr_right_m,w_tr_left_m")


def line_on_track(track: Track, arrays: dict, lap_time_s: float) -> Raceline:
    """The reference's line on ``track``'s grid: d where its points (reference line + n along
    its left normals) cross each normal of the track; v and a_x by station fraction (both
    reference lines start at the track's s = 0 and run the same way)."""
    ref = arrays["reftrack"][:, :2]
    left = -arrays["normvec"] / np.linalg.norm(arrays["normvec"], axis=1, keepdims=True)
    pts = ref + arrays["n_m"][:, None] * left
    d = track.offsets_of_line(pts[:, 0], pts[:, 1])
    frac = np.arange(len(ref) + 1) / len(ref)
    at = track.s_m / track.length_m
    v = np.interp(at, frac, np.append(arrays["v_mps"], arrays["v_mps"][0]))
    ax = np.interp(at, frac, np.append(arrays["ax_mps2"], arrays["ax_mps2"][0]))
    return Raceline(track, d).with_speed(v, ax, lap_time_s=lap_time_s)


@hookimpl
def racebench_solvers():
    return [TumRefSolver()]
