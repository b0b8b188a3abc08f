"""Issue 26's levers for the minimum-curvature line, interleaved in one process, per TUM track.

    RACEBENCH_DATA=../shared/data python benchmarks/mincurv_levers.py [--rounds 2] [--tracks Spielberg,Monza]
        [--variants default,coarse2,osqp]

Variants (``min_curvature(track, 2.5)``, ``mc``'s defaults, 2 m step), by key:

- ``default``: the path before PIQP (``backend="clarabel"``), which every lever below varies;
  ``piqp``: the default since (each QP through PIQP, Clarabel for one it does not solve).
- second round: ``reuse03`` / ``reuse_all`` (one Clarabel solver per call reused through
  ``update``; ``REUSE_ROWS_RATIO`` 0.3 / unlimited), ``guess`` (the equality-QP guess from the last
  exact answer's active bounds, ``active_guess``), ``both`` (the two, ratio 0.3).
- third round (coarse-to-fine, OSQP): ``coarse2`` / ``coarse3``: the IQP first on the track
  resampled at 2× / 3× the step (every 2nd / 3rd point's spacing), the bounds interpolated onto
  it, converged as usual; its line (periodic cubic spline in s) is the start (``start_m``) of
  the full-grid IQP, which then converges as today. ``coarse2_early``: the coarse IQP only
  until its curvature changes by < 0.05 rad/m (its big moves). ``osqp``: each exact QP after
  an exact one solved by OSQP (1.1, ADMM, eps 1e-4, ``polishing``: the exact solution of the
  active set it found) warm-started from the previous exact QP's primal and dual answer,
  deterministic (fixed ``adaptive_rho_interval``); when polishing fails, Clarabel solves that QP
  as today (a prototype on ``_ClarabelQP``'s assembly, not in racebench).
- ``reuse_loose``: ``reuse_solver`` (unlimited rows) for the loose (``early_tol``) QPs only: they
  go through the first QP's solver and ``update``; each exact QP gets a fresh solver as today.
- ``kkt_guess``: ``active_guess`` with each equality QP one sparse LU (scipy, natural order on the
  KKT interleaved per point) instead of a Clarabel solver (a prototype, not in racebench).
- ``screen02`` / ``screen01``: fewer bound rows in the QPs after the first (``screen_m`` 0.2 / 0.1 m
  instead of 0.5 m; more QPs may need a second solve).

Each track runs every variant in turn, ``rounds`` times; per variant: CPU time
(``time.process_time``, best per track over the rounds) median, max and sum over the tracks,
QP solver iterations (Clarabel's; PIQP's for ``piqp``), QPs (coarse ones in brackets) and solvers built, and the largest
distance of the line and relative objective difference from the default's. Prints a markdown
table with the machine's load average.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

COARSE_EARLY_TOL_RADPM = 0.05
"""``coarse2_early``: the coarse IQP stops once its curvature changes by less than this."""
OSQP_SETTINGS = dict(verbose=False, polishing=True, eps_abs=1e-4, eps_rel=1e-4, adaptive_rho_interval=25,
                     max_iter=4000, polish_refine_iter=3, warm_starting=True, time_limit=1e10)
"""OSQP for the ``osqp`` variant; ``adaptive_rho_interval`` fixed (0 would time the set-up: not
deterministic), ``time_limit`` effectively off."""


def _kkt_ok(alpha, y, lb, ub, tol: float = 1e-9) -> bool:
    """Whether a polished OSQP answer is the QP's optimum: OSQP accepts a polished answer whose
    residuals beat ADMM's, but its residuals do not check the multipliers' signs; here every
    bound holds and a bound's multiplier pushes the right way (y ≥ 0 on ub, ≤ 0 on lb)."""
    inside = np.all(alpha <= ub + tol) and np.all(alpha >= lb - tol)
    wrong = ((alpha >= ub - tol) & (y < -tol)) | ((alpha <= lb + tol) & (y > tol))
    return bool(inside and not wrong.any())


def _osqp_qp_class():
    """``_ClarabelQP`` whose exact QPs after an exact one go to OSQP, warm-started (``osqp`` variant)."""
    import osqp
    import scipy.sparse as sp

    import racebench.mincurv.qp as qpm

    class OsqpQP(qpm._ClarabelQP):
        def __init__(self, *args):
            super().__init__(*args)
            self.prev = None  # (x, y) of the last exact answer, in OSQP's form
            self.osqp = [0, 0, 0]  # QPs tried, polished (kept), ADMM iterations

        def solve(self, qd, screen=None, tol=None):
            if tol is not None or self.prev is None:
                return super().solve(qd, screen, tol)
            n = self.n
            t0 = time.perf_counter()
            p_data, q, a_mat = self.assemble(qd)
            # OSQP's l ≤ A z ≤ u: the 2N spline rows (l = u) and one row per α (lb ≤ α ≤ ub)
            a3 = sp.csc_matrix(a_mat.tocsr()[:3 * n])
            solver = osqp.OSQP()
            solver.setup(self._p.with_data(p_data), q, a3, np.concatenate([qd.rx, qd.ry, qd.lb]),
                         np.concatenate([qd.rx, qd.ry, qd.ub]), **OSQP_SETTINGS)
            solver.warm_start(x=self.prev[0], y=self.prev[1])
            t1 = time.perf_counter()
            res = solver.solve()
            self.timings_s["clarabel_setup"] += t1 - t0
            self.timings_s["clarabel_solve"] += time.perf_counter() - t1
            self.osqp[0] += 1
            self.solves += 1
            self.osqp[2] += int(res.info.iter)
            if res.info.status_polish != 1 or not _kkt_ok(res.x[:n], res.y[2 * n:], qd.lb, qd.ub):
                # not polished, or polished on a wrong active set: not the optimum, Clarabel decides
                self.prev = None
                return super().solve(qd, screen, tol)
            self.osqp[1] += 1
            self.prev = (res.x, res.y)
            return res.x[:n], res.x[n:2 * n], res.x[2 * n:], "Solved", 0

        def _clarabel(self, p_data, q, a_mat, b, near_u, near_l, tol=None):
            out = super()._clarabel(p_data, q, a_mat, b, near_u, near_l, tol)
            if tol is None:  # keep the exact answer as OSQP's warm start: y = z_eq, z_ub − z_lb
                n, sol = self.n, self._sol
                z = np.asarray(sol.z)
                zu, zl = np.zeros(n), np.zeros(n)
                nu = int(near_u.sum())
                zu[near_u], zl[near_l] = z[2 * n:2 * n + nu], z[2 * n + nu:]
                self.prev = (np.asarray(sol.x), np.concatenate([z[:2 * n], zu - zl]))
            return out

        def _solve(self, solver, t_setup):
            sol, status = super()._solve(solver, t_setup)
            self._sol = sol
            return sol, status

    return OsqpQP


def _kkt_qp_class():
    """``_ClarabelQP`` whose ``active_guess`` equality QPs are one sparse LU of their KKT system
    (interleaved per point, natural order: banded apart from the periodic corners) instead of a
    Clarabel solver (``kkt_guess`` variant)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spl

    import racebench.mincurv.qp as qpm

    class KktQP(qpm._ClarabelQP):
        def __init__(self, *args):
            super().__init__(*args)
            n = self.n
            self._point = np.concatenate([np.tile(np.arange(n), 5), np.arange(n), np.arange(n)])
            """The grid point of each unknown: α, M^x, M^y, the x and y spline rows, ub rows, lb rows."""
            self.kkt = [0, 0, 0.0]  # KKT solves, QPs they solved, seconds

        def _kkt_solve(self, p_data, q, a_mat, b, rows):
            """(z, multipliers of ``rows``) of min ½zᵀPz + qᵀz s.t. A[rows] z = b[rows], or None."""
            n = self.n
            t0 = time.perf_counter()
            p = self._p.with_data(p_data)
            p_full = p + sp.triu(p, 1).T
            e = qpm._row_subset(a_mat, rows)
            kkt = sp.bmat([[p_full, e.T], [e, None]], format="csc")
            rhs = np.concatenate([-q, b[rows]])
            key = np.concatenate([self._point[:3 * n], self._point[3 * n + rows]])
            kind = np.concatenate([np.repeat(np.arange(3), n), 3 + np.minimum(rows // n, 3)])
            perm = np.lexsort((kind, key))
            k_p = kkt[perm][:, perm].tocsc()
            try:
                x_p = spl.splu(k_p, permc_spec="NATURAL").solve(rhs[perm])
            except RuntimeError:  # singular
                return None
            x = np.empty_like(x_p)
            x[perm] = x_p
            self.kkt[0] += 1
            self.kkt[2] += time.perf_counter() - t0
            if not np.all(np.isfinite(x)) or np.max(np.abs(kkt @ x - rhs)) > 1e-8 * max(1.0, np.max(np.abs(rhs))):
                return None
            return x[:3 * n], x[3 * n + 2 * n:]

        def _equality_guess(self, p_data, q, a_mat, b, qd):
            """As ``_ClarabelQP._equality_guess`` (same rounds and checks), each equality QP by one
            KKT solve."""
            n = self.n
            au, al = (m.copy() for m in self.active)
            for _ in range(qpm.GUESS_ROUNDS):
                out = self._kkt_solve(p_data, q, a_mat, b, self._rows(au, al))
                self.guesses[0] += 1
                if out is None:
                    return None
                x, z = out
                alpha = x[:n]
                zu, zl = np.zeros(n), np.zeros(n)
                nu = int(au.sum())
                zu[au], zl[al] = z[:nu], z[nu:]
                over_u = ~au & (alpha > qd.ub + qpm.GUESS_TOL_M)
                over_l = ~al & (alpha < qd.lb - qpm.GUESS_TOL_M)
                neg_u, neg_l = au & (zu < -qpm.GUESS_TOL_Z), al & (zl < -qpm.GUESS_TOL_Z)
                far = max(float(np.max(alpha - qd.ub)), float(np.max(qd.lb - alpha)))
                if not (over_u.any() or over_l.any() or neg_u.any() or neg_l.any()):
                    self.guesses[1] += 1
                    self.kkt[1] += 1
                    self.active = (au, al)
                    return alpha, x[n: 2 * n], x[2 * n:], "Solved", 0
                if far > qpm.GUESS_FAR_M or int(over_u.sum() + over_l.sum()) > qpm.GUESS_MAX_JOIN:
                    return None
                if over_u.any() or over_l.any():
                    au, al = au | over_u, al | over_l
                else:
                    au, al = au & ~neg_u, al & ~neg_l
            return None

    return KktQP


def _reuse_loose_class():
    """``_ClarabelQP`` that reuses its solver (``reuse``) for the loose QPs only; each exact QP gets
    a fresh solver, as today (``reuse_loose`` variant)."""
    import racebench.mincurv.qp as qpm

    class ReuseLooseQP(qpm._ClarabelQP):
        updates = 0

        def _clarabel(self, p_data, q, a_mat, b, near_u, near_l, tol=None):
            self.reuse = tol is not None
            if not self.reuse:
                self._held = None
            builds = self.builds
            out = super()._clarabel(p_data, q, a_mat, b, near_u, near_l, tol)
            self.updates += self.builds == builds
            return out

    return ReuseLooseQP


def _with_qp_class(make_class, stat: str, **kw):
    """``min_curvature`` with the QP object from ``make_class()`` (built once); its ``stat``
    attribute is kept in ``history[0][stat]``."""
    import racebench.mincurv.solve as solve
    from racebench import mincurv as mc

    cls = None

    def call(track, width):
        nonlocal cls
        cls = cls or make_class()
        made = []

        def qp_for(backend, n, qp_max_iter, reuse=False, guess=False):
            made.append(cls(n, qp_max_iter, reuse, guess))
            return made[-1]

        qp_for0, solve._qp_for = solve._qp_for, qp_for
        try:
            res = mc.min_curvature(track, width, backend="clarabel", **kw)
        finally:
            solve._qp_for = qp_for0
        res.history[0][stat] = getattr(made[0], stat)
        return res

    return call


def _coarse(track, width_m: float, factor: int, tol_radpm: float | None):
    """The IQP on the track resampled at ``factor`` × its step, then from that line on the full grid."""
    from scipy.interpolate import CubicSpline

    from racebench import mincurv as mc

    lb, ub = mc.frame_bounds(track, *mc.offset_bounds(track, width_m), mc.DEFAULT_MIN_SPACING_RATIO)
    coarse = track.resampled(factor * track.step_m)
    s_closed = np.append(track.s_m, track.length_m)
    bounds = tuple(np.interp(coarse.s_m, s_closed, np.append(b, b[0])) for b in (lb, ub))
    kw = {} if tol_radpm is None else {"tol_radpm": tol_radpm}
    res_c = mc.min_curvature(coarse, width_m, bounds_m=bounds, backend="clarabel", **kw)
    d_c = np.append(res_c.d_m, res_c.d_m[0])
    start = CubicSpline(np.append(coarse.s_m, coarse.length_m), d_c, bc_type="periodic")(track.s_m)
    res = mc.min_curvature(track, width_m, start_m=start, backend="clarabel")
    res.history[0]["coarse"] = res_c.history[1:]
    return res


def variants() -> dict:
    """Key → (label, call(track, width) → MinCurvResult)."""
    from racebench import mincurv as mc
    import racebench.mincurv.qp as qp

    def clarabel(track, width, **kw):
        return mc.min_curvature(track, width, backend="clarabel", **kw)

    def with_ratio(ratio, fn=None, **kw):
        def call(track, width):
            ratio0, qp.REUSE_ROWS_RATIO = qp.REUSE_ROWS_RATIO, ratio
            try:
                return fn(track, width) if fn else clarabel(track, width, **kw)
            finally:
                qp.REUSE_ROWS_RATIO = ratio0
        return call

    return {
        "default": ("default before PIQP (backend clarabel)", clarabel),
        "piqp": ("PIQP for each QP, Clarabel where it fails (the default since)", lambda t, w: mc.min_curvature(t, w, backend="piqp")),
        "reuse03": ("reuse_solver (ratio 0.3)", with_ratio(0.3, reuse_solver=True)),
        "reuse_all": ("reuse_solver (unlimited rows)", with_ratio(1e9, reuse_solver=True)),
        "guess": ("active_guess", lambda t, w: clarabel(t, w, active_guess=True)),
        "both": ("both (ratio 0.3)", with_ratio(0.3, reuse_solver=True, active_guess=True)),
        "coarse2": ("coarse ×2 (4 m) IQP, then full grid", lambda t, w: _coarse(t, w, 2, None)),
        "coarse3": ("coarse ×3 (6 m) IQP, then full grid", lambda t, w: _coarse(t, w, 3, None)),
        "coarse2_early": (f"coarse ×2 until Δκ < {COARSE_EARLY_TOL_RADPM}, then full grid",
                          lambda t, w: _coarse(t, w, 2, COARSE_EARLY_TOL_RADPM)),
        "osqp": ("OSQP (warm, polished) for exact QPs after an exact one", _with_qp_class(_osqp_qp_class, "osqp")),
        "reuse_loose": ("reuse_solver for the loose QPs only (unlimited rows)",
                        with_ratio(1e9, fn=_with_qp_class(_reuse_loose_class, "updates"))),
        "kkt_guess": ("active_guess, each equality QP one sparse LU of its KKT",
                      _with_qp_class(_kkt_qp_class, "kkt", active_guess=True)),
        "screen02": ("screen_m 0.2 m", lambda t, w: clarabel(t, w, screen_m=0.2)),
        "screen01": ("screen_m 0.1 m", lambda t, w: clarabel(t, w, screen_m=0.1)),
    }


def main() -> None:
    from racebench.harness.machine import machine_info
    from racebench.harness.plugins import load_registry

    every = variants()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", default=None, help="comma-separated TUM names (default: all 21)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--variants", default=",".join(every), help=f"comma-separated keys of {', '.join(every)}")
    args = ap.parse_args()
    keys = args.variants.split(",")
    unknown = [k for k in keys if k not in every]
    if unknown:
        ap.error(f"unknown variant {unknown[0]!r} (known: {', '.join(every)})")
    if "default" not in keys:
        keys.insert(0, "default")
    reg = load_registry()
    width = reg.vehicle("f1").optimization_width_m
    names = args.tracks.split(",") if args.tracks else reg.track_providers["tum"].names()
    tracks = {n: reg.track_providers["tum"].load(n, 2.0) for n in names}
    cpu = {v: {} for v in keys}
    res = {v: {} for v in keys}
    load0 = os.getloadavg()[0]
    for _ in range(args.rounds):
        for name, track in tracks.items():
            for v in keys:
                c0 = time.process_time()
                res[v][name] = every[v][1](track, width)
                cpu[v][name] = min(cpu[v].get(name, np.inf), time.process_time() - c0)
    load1 = os.getloadavg()[0]
    info = machine_info()
    print(f"Machine: {info['cpu_count']} cores ({info['cpu']}), clarabel {info['version_clarabel']}; load average "
          f"(1 min) {load0:.2f} before, {load1:.2f} after; best CPU time of {args.rounds} interleaved rounds.\n")
    print("| variant | CPU median s | CPU max s | CPU sum s | QP solver it | QPs (coarse) | solvers built | "
          "max Δd m (track) | max rel Δobjective |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    base = res["default"]
    for v in keys:
        c = np.array([cpu[v][n] for n in names])
        hist = [h for n in names for h in res[v][n].history[1:]]
        hist_c = [h for n in names for h in res[v][n].history[0].get("coarse", [])]
        dd = {n: float(np.max(np.abs(res[v][n].d_m - base[n].d_m))) for n in names}
        worst = max(names, key=dd.get)
        dobj = max(abs(res[v][n].objective / base[n].objective - 1) for n in names)
        its = sum(h["qp_iterations"] for h in hist + hist_c)
        qps = f"{len(hist)}" + (f" ({len(hist_c)})" if hist_c else "")
        print(f"| {every[v][0]} | {np.median(c):.3f} | {c.max():.3f} | {c.sum():.2f} | {its} | {qps} | "
              f"{sum(h['qp_builds'] for h in hist + hist_c)} | {dd[worst]:.1e} ({worst}) | {dobj:.1e} |")
    if "kkt_guess" in keys:
        solves, kept, secs = np.sum([res["kkt_guess"][n].history[0]["kkt"] for n in names], axis=0)
        print(f"\nkkt_guess: {solves:.0f} KKT solves ({secs / max(solves, 1) * 1e3:.1f} ms each), "
              f"{kept:.0f} QPs solved by them (the rest by Clarabel as usual).")
    if "osqp" in keys:
        tried, kept, admm = np.sum([res["osqp"][n].history[0]["osqp"] for n in names], axis=0)
        print(f"\nosqp: {tried} QPs tried with OSQP, {kept} polished and kept (the rest re-solved by "
              f"Clarabel), {admm} ADMM iterations.")


if __name__ == "__main__":
    main()
