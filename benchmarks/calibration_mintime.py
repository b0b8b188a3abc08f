"""mintime confirmation of a calibrated vehicle (docs/vehicles.md): one solve per circuit, one JSON line
each (lap, real race lap, ratio, iterations, top and slowest speed) and the speed trace as .npz.

    python benchmarks/calibration_mintime.py VEHICLE(.toml) STEP_M INIT(mc|gt|cl) OUT.jsonl TRACK...
"""
import json, sys, time
import numpy as np
from racebench.options import resolve
from racebench.plugins.solvers.mintime import MintimeSolver
from racebench.vehicle import load_vehicle
from racebench.raceline import Raceline
from racebench.tumdb import load_track
from racebench.calibration.targets import fit_line, race_lap_time_s
veh_path, step, init, out = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
veh = load_vehicle(veh_path) if veh_path.endswith(".toml") else None
if veh is None:
    from racebench.harness.plugins import load_registry
    veh = load_registry().vehicles[veh_path]
solver = MintimeSolver()
opts = resolve(solver, {"step_m": step})
for track in sys.argv[5:]:
    t0 = time.time()
    if init == "mc":
        seed = fit_line(track, veh.optimization_width_m, 2.0)
    else:
        tr = load_track(track, 2.0)
        seed = Raceline(tr, tr.lines["gt"] if init == "gt" else np.zeros(tr.n_points))
    res = solver.solve(seed, veh, opts)
    real, _ = race_lap_time_s(track)
    line = res.raceline
    row = {"track": track, "vehicle": veh_path, "init": init, "step_m": float(step), "status": res.status,
           "solver_status": res.solver_status, "iterations": res.iterations, "wall_s": round(time.time() - t0, 1),
           "lap_s": None if line is None else line.lap_time_s, "real_s": real,
           "ratio": None if line is None else line.lap_time_s / real,
           "vmax_kmh": None if line is None else float(line.v_mps.max() * 3.6),
           "vmin_kmh": None if line is None else float(line.v_mps.min() * 3.6)}
    if line is not None:
        ay = line.extra.get("ay_mps2")
        if ay is not None:
            row["ay_max_g"] = float(np.max(np.abs(ay)) / 9.81)
        np.savez(out.replace(".jsonl", f"_{track}.npz"), s=line.s_line_m, v=line.v_mps)
    print(json.dumps(row), flush=True)
    with open(out, "a") as f:
        f.write(json.dumps(row) + "\n")
