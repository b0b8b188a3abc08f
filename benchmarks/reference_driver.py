"""Run the reference implementation (TUM opt_mintime) on a TUM-database track, for
``reference_regime.py --reference-cmd``. Nothing of the reference is copied here: this script
imports a user's own checkout of it.

    REFERENCE_DIR=/path/to/global_racetrajectory_optimization \\
    TPH_DIR=/path/to/trajectory_planning_helpers \\
    python benchmarks/reference_driver.py Spielberg /tmp/ref_Spielberg

Steps, as the reference's main_globaltraj.py does them for ``opt_type = 'mintime'``: import the
track CSV (``helper_funcs_glob.src.import_track``), prepare it (``prep_track``: spline
regression and resampling), solve (``opt_mintime_traj.src.opt_mintime``) with
``params/racecar.ini``, constant friction, no warm start; its output (IPOPT's log, ``INFO:
Laptime:``) goes to stdout, its export to OUTDIR. The checkout needs the numpy 2 / scipy 1.17
edits listed in docs/mintime.md. quadprog and scikit-learn are imported by the reference's
min-curvature and friction-map code only; where they are not installed, the tumref plugin's empty
stand-ins (examples/racebench-tumref) are registered so that the imports succeed.
"""

from __future__ import annotations

import configparser
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "racebench-tumref"))
from racebench_tumref.child import install_stand_ins  # noqa: E402  (the same stand-ins as the tumref plugin)


def main(track: str, out: str):
    ref_dir = os.environ["REFERENCE_DIR"]
    sys.path[:0] = [p for p in (os.environ.get("TPH_DIR"), ref_dir) if p]
    install_stand_ins()
    import helper_funcs_glob
    import opt_mintime_traj

    data = os.environ.get("RACEBENCH_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"))
    csv = os.path.join(data, "tracks", "tum-racetrack-database", "tracks", f"{track}.csv")
    parser = configparser.ConfigParser()
    parser.read(os.path.join(ref_dir, "params", "racecar.ini"))
    pars = {k: json.loads(parser.get("GENERAL_OPTIONS", k))
            for k in ("stepsize_opts", "reg_smooth_opts", "veh_params", "vel_calc_opts", "curv_calc_opts")}
    for key, section_key in (("optim_opts", "optim_opts_mintime"), ("vehicle_params_mintime",) * 2,
                             ("tire_params_mintime",) * 2, ("pwr_params_mintime",) * 2):
        pars[key] = json.loads(parser.get("OPTIMIZATION_OPTIONS", section_key))
    pars["optim_opts"].update(var_friction=None, warm_start=False)
    veh = pars["vehicle_params_mintime"]
    veh["wheelbase"] = veh["wheelbase_front"] + veh["wheelbase_rear"]
    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()
    imported = helper_funcs_glob.src.import_track.import_track(
        file_path=csv, width_veh=pars["veh_params"]["width"],
        imp_opts={"flip_imp_track": False, "set_new_start": False, "new_start": None, "num_laps": 1})
    reftrack, normvec, _a, coeffs_x, coeffs_y = helper_funcs_glob.src.prep_track.prep_track(
        reftrack_imp=imported, reg_smooth_opts=pars["reg_smooth_opts"], stepsize_opts=pars["stepsize_opts"],
        debug=True, min_width=None)
    opt_mintime_traj.src.opt_mintime.opt_mintime(
        reftrack=reftrack, coeffs_x=coeffs_x, coeffs_y=coeffs_y, normvectors=normvec, pars=pars,
        tpamap_path="", tpadata_path="", export_path=out, print_debug=True, plot_debug=False)
    print(f"INFO: whole run {time.perf_counter() - t0:.1f}s")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
