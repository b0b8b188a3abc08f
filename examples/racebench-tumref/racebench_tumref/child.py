"""The reference's own solve, in a process of its own: ``python -m racebench_tumref.child JOB_DIR``.

Steps, as the reference's main_globaltraj.py takes them for ``opt_type = 'mintime'``: its
``import_track`` reads ``JOB_DIR/track.csv``, its ``prep_track`` fits and resamples the reference
line (``stepsize_reg``: the run's step), its ``opt_mintime`` builds and solves the NLP with the
``pars`` of ``job.json``. The reference prints a lot (IPOPT's log: the parent keeps it) and calls
``sys.exit`` when IPOPT fails, hence the process of its own.

The seed goes in without a line of the reference edited: ``opt_mintime`` reaches CasADi through
its module's global ``ca``, so that global is replaced by a view of casadi whose ``nlpsol``
returns the reference's solver wrapped (:class:`SeededSolver`). Called with the reference's
x0, the wrapper replaces n and ξ of every state by the seed's (:func:`racebench_tumref.seedmap.seeded_x0`)
and records IPOPT's statistics before the reference looks at them. The warm start from files
(``warm_start``) stays off: IPOPT's options are the reference's.

Writes ``JOB_DIR/result.json`` (statistics, lap, what the seed set) and, when the reference
returned, ``JOB_DIR/result.npz`` (its reference line, normals, n and v at its grid points).
"""

from __future__ import annotations

import json
import sys
import time
import types
from pathlib import Path

import numpy as np

from racebench.mintime.nlp import ipopt_history
from racebench_tumref.seedmap import seeded_x0

REFERENCE_MODULE = "opt_mintime_traj.src.opt_mintime"


def install_stand_ins() -> None:
    """Empty quadprog and sklearn modules where the real ones are missing: the reference's
    package imports its min-curvature and friction-map code, which the minimum-time path with
    constant friction never calls."""
    for name, attrs in (("quadprog", ("solve_qp",)), ("sklearn", ()), ("sklearn.base", ("BaseEstimator", "TransformerMixin")),
                        ("sklearn.pipeline", ("make_pipeline",)), ("sklearn.linear_model", ("LinearRegression",))):
        try:
            __import__(name)
        except ImportError:
            module = types.ModuleType(name)
            for attr in attrs:
                setattr(module, attr, type(attr, (), {}))
            sys.modules[name] = module


class CasadiView:
    """casadi, as the reference's module sees it, with ``nlpsol`` replaced."""

    def __init__(self, casadi, nlpsol):
        self._casadi = casadi
        self.nlpsol = nlpsol

    def __getattr__(self, name):
        return getattr(self._casadi, name)


class SeededSolver:
    """The reference's solver; its call gets the seeded x0 and leaves its statistics in ``record``."""

    def __init__(self, solver, seed, record: dict, on_stats):
        self._solver, self._seed, self._record, self._on_stats = solver, seed, record, on_stats

    def __call__(self, **kwargs):
        if self._seed is not None:
            kwargs["x0"], info = self._seed(np.asarray(kwargs["x0"], float), np.asarray(kwargs["lbx"], float),
                                            np.asarray(kwargs["ubx"], float))
            self._record["seed"] = info
        self._record["build_s"] = time.perf_counter() - self._record.pop("_t_build")
        sol = self._solver(**kwargs)
        stats = self._solver.stats()
        self._record["stats"] = {k: v for k, v in stats.items() if isinstance(v, (str, int, float, bool))}
        self._record["history"] = ipopt_history(stats.get("iterations", {}))
        self._on_stats()
        return sol

    def __getattr__(self, name):
        return getattr(self._solver, name)


def seed_on_reference(reftrack: np.ndarray, normvec: np.ndarray, h_m: float, seed_xy: np.ndarray):
    """n and ξ of the seed line on the reference's grid: where the line crosses each of its normals
    (racebench's :meth:`Track.offsets_of_line`; the reference's normals point right, n left),
    and the line's heading against the reference line's."""
    from racebench.raceline import Raceline
    from racebench.track import Track

    ref = Track.from_grid(reftrack[:, 0], reftrack[:, 1], reftrack[:, 2], reftrack[:, 3],
                          length_m=len(reftrack) * h_m, name="reference line", check_borders=False)
    left = -normvec / np.linalg.norm(normvec, axis=1, keepdims=True)
    if np.median(np.einsum("ij,ij->i", left, ref.normal)) < 0.9:
        raise RuntimeError("the reference's normals do not point to the right of its reference line")
    n = ref.offsets_of_line(seed_xy[:, 0], seed_xy[:, 1])
    line = Raceline(ref, n)
    xi = np.angle(np.exp(1j * (line.heading_rad - ref.heading_rad)))
    return n, xi


def geometry_seed(reftrack: np.ndarray, normvec: np.ndarray, pars: dict, seed_xy: np.ndarray, casadi):
    """``x0, lbx, ubx → (seeded x0, what was set)``: the seed line's n and ξ on the reference's grid."""
    n_m, xi_rad = seed_on_reference(reftrack, normvec, pars["stepsize_opts"]["stepsize_reg"], seed_xy)
    n_max_m = reftrack[:, 3] - pars["optim_opts"]["width_opt"] / 2
    tau = np.asarray(casadi.collocation_points(3, "legendre"), float)
    largest = {"seed_n_max_m": float(np.abs(n_m).max()), "seed_xi_max_rad": float(np.abs(xi_rad).max())}

    def seed(x0, lbx, ubx):
        x0, info = seeded_x0(x0, lbx, ubx, tau, n_m, xi_rad, n_max_m)
        return x0, {**info, **largest}
    return seed


def main(job_dir: Path) -> None:
    job = json.loads((job_dir / "job.json").read_text())
    record: dict = {}
    out = job_dir / "result.json"

    def write():
        out.write_text(json.dumps({k: v for k, v in record.items() if not k.startswith("_")}))

    sys.path[:0] = [p for p in (job["tph_dir"], job["ref_dir"]) if p]
    install_stand_ins()
    import casadi
    import helper_funcs_glob
    import opt_mintime_traj  # noqa: F401  (registers the module below)

    pars = job["pars"]
    t0 = time.perf_counter()
    imported = helper_funcs_glob.src.import_track.import_track(
        file_path=str(job_dir / "track.csv"), width_veh=pars["veh_params"]["width"],
        imp_opts={"flip_imp_track": False, "set_new_start": False, "new_start": None, "num_laps": 1})
    reftrack, normvec, _a, coeffs_x, coeffs_y = helper_funcs_glob.src.prep_track.prep_track(
        reftrack_imp=imported, reg_smooth_opts=pars["reg_smooth_opts"], stepsize_opts=pars["stepsize_opts"],
        debug=True, min_width=None)
    record["prep_s"] = time.perf_counter() - t0
    h_m = pars["stepsize_opts"]["stepsize_reg"]
    seed = geometry_seed(reftrack, normvec, pars, np.load(job_dir / "seed.npy"), casadi) if job["seed"] == "geometry" else None
    module = sys.modules[REFERENCE_MODULE]
    module.ca = CasadiView(casadi, lambda *a, **k: SeededSolver(casadi.nlpsol(*a, **k), seed, record, write))
    export = job_dir / "export"
    export.mkdir(exist_ok=True)
    record["_t_build"] = time.perf_counter()
    try:
        alpha_m, v_mps, *_ = module.opt_mintime(
            reftrack=reftrack, coeffs_x=coeffs_x, coeffs_y=coeffs_y, normvectors=normvec, pars=pars,
            tpamap_path="", tpadata_path="", export_path=str(export), print_debug=True, plot_debug=False)
    except SystemExit as exc:  # the reference's exit when IPOPT did not succeed
        record["exit"] = str(exc.code)
        write()
        return
    states = np.loadtxt(export / "states.csv", delimiter=";")
    record["lap_time_s"] = float(states[-1, 1])
    # opt_mintime returns alpha = -n: the offset along its normals, which point right
    np.savez(job_dir / "result.npz", reftrack=reftrack, normvec=normvec, n_m=-np.asarray(alpha_m, float),
             v_mps=np.asarray(v_mps, float), ax_mps2=np.loadtxt(export / "accelerations.csv", delimiter=";")[:-1, 2])
    record["step_m"] = float(h_m)
    record["intervals"] = int(len(reftrack))
    write()


if __name__ == "__main__":
    main(Path(sys.argv[1]))
