"""Why ``nlp_solver=sqp-hpipm`` is not an option: the probes behind docs/mintime.md, re-runnable.

    python benchmarks/mintime_hpipm_probe.py                                  # circle r 40 m, 8 m, tum-racecar
    python benchmarks/mintime_hpipm_probe.py --track builtin:hairpin --vehicle f1 --step 40
    python benchmarks/mintime_hpipm_probe.py --step 4 --margin 1e-2 --max-iter 120   # the 4 m circle

On the stage-ordered NLP of ``nlp_solver=fatrop`` (:mod:`racebench.mintime.stages`; hpipm
takes the same N/nx/nu/ng) it prints one table row per probe:

1. ``optimum QP``: the QP at IPOPT's optimum of the stage NLP (the Hessian of the Lagrangian
   with IPOPT's multipliers, exact and with its eigenvalues clipped per stage block) solved by
   CasADi's hpipm conic: the step must be ~0 and the multipliers IPOPT's (checks layout, signs
   and flags);
2. ``seed QP``: the first SQP QP at the centerline seed (Hessian of the objective, eigenvalues
   clipped to ``--margin``, 1e-4 by default, stage block by stage block) with hpipm at CasADi's default ``inf`` = 1e8
   (infinite bounds replaced by it) and at 1e4, against Clarabel (cvxpy) on the same matrices;
3. ``sqpmethod``: CasADi's own SQP with ``qpsol=hpipm`` from the seed under a few option sets;
4. ``probe SQP``: a plain SQP written here around the hpipm conic (``inf`` = 1e4, eigenvalue
   clipping per stage block, ℓ1-merit backtracking), from the seed and from IPOPT's optimum's
   primal point (multipliers zero).

Small problems only (dense eigenvalue clipping per block and dense Hessians in numpy).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from collections import Counter
from itertools import accumulate
from pathlib import Path

HERE = Path(__file__).resolve().parent
CLIP_MARGIN = 1e-4
"""Smallest eigenvalue of a stage's Hessian block after clipping (``--margin``)."""
KKT_TOL = 1e-6
"""Primal and dual infeasibility (unscaled, in the NLP's scaled variables) counted as converged."""


@contextlib.contextmanager
def quiet():
    """Silence C-level stdout (hpipm and sqpmethod print there), keep what it printed."""
    import tempfile

    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+") as tmp:
        os.dup2(tmp.fileno(), 1)
        box = {}
        try:
            yield box
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            box["text"] = tmp.read()


def build(track: str, step_m: float, vehicle: str):
    """The transcription (with its stage layout) and the centerline seed in stage order."""
    sys.path.insert(0, str(HERE))
    import numpy as np
    from mintime_backends import load_track
    from mintime_common import VEHICLES, load_vehicle
    from racebench.mintime.config import parse_options
    from racebench.mintime.nlp import Transcription
    from racebench.mintime.solve import initial_point, solver_track
    from racebench.raceline import Raceline

    veh = load_vehicle(VEHICLES / f"{vehicle}.toml")
    trk = solver_track(load_track(track, step_m), step_m)
    cfg = parse_options({"step_m": f"{step_m:g}", "nlp_solver": "fatrop", "compile": "off"}, veh)
    tr = Transcription(trk, veh, cfg)
    init = initial_point(tr, Raceline(trk, np.zeros(trk.n_points)), cfg)
    st = tr.stages
    x0 = np.clip(st.to_stages(tr.pack(init.x, init.u, init.xc, init.gamma_c)), st.lbx, st.ubx)
    return tr, st, x0


class StageQp:
    """The SQP subproblem of the stage NLP at a point, and hpipm on it."""

    def __init__(self, st, margin: float = CLIP_MARGIN):
        import casadi as ca

        self.st, self.margin, m = st, margin, st.mapped
        w, (f, g) = m.w, m.f_and_g
        self.fg = ca.Function("fg", [w], [f, g])
        self.jac = ca.Function("jac_g_probe", [w], [ca.jacobian(g, w)])
        o = st._opts
        self.struct = {"N": o["N"], "nx": o["nx"], "nu": o["nu"], "ng": o["ng"]}
        sizes = [a + b for a, b in zip(o["nx"], o["nu"])]
        self.blocks = list(zip([0, *accumulate(sizes)][:-1], sizes))
        """(first column, size) of every stage's [x_k, u_k] block (the Hessian is block diagonal)."""
        self._solvers = {}

    def at(self, x, lam_g, clip: bool):
        """(H, ∇f, J, g) at x; H the Hessian of the Lagrangian, eigenvalues clipped per stage block."""
        import casadi as ca
        import numpy as np

        m = self.st.mapped
        _gl, H = m.hess_lag_full(x, [], 1.0, lam_g)
        H = ca.DM(H).full()
        if clip:
            for s0, n in self.blocks:
                ev, V = np.linalg.eigh(H[s0:s0 + n, s0:s0 + n])
                H[s0:s0 + n, s0:s0 + n] = (V * np.maximum(ev, self.margin)) @ V.T
        f, g = (np.asarray(v).ravel() for v in self.fg(x))
        return H, np.asarray(m.grad_f_only(x, [])).ravel(), self.jac(x), g

    def hpipm(self, x, H, gf, J, g, inf: float, mode: str = "robust", iter_max: int = 1000):
        """hpipm on the QP at x: (status, iterations, dx, λ_x, λ_g)."""
        import casadi as ca
        import numpy as np
        import scipy.sparse as sp

        H[np.abs(H) < 1e-300] = 0.0
        Hs = ca.DM(sp.csc_matrix(H))
        key = (inf, mode, iter_max, Hs.sparsity().hash())
        if key not in self._solvers:
            self._solvers[key] = ca.conic("qp", "hpipm", {"h": Hs.sparsity(), "a": J.sparsity()}, {
                **self.struct, "inf": inf, "error_on_fail": False, "hpipm": {"mode": mode, "iter_max": iter_max}})
        solver, st = self._solvers[key], self.st
        with quiet():
            r = solver(h=Hs, g=gf, a=J, lba=st.lbg - g, uba=st.ubg - g, lbx=st.lbx - x, ubx=st.ubx - x)
        s = solver.stats()
        return (int(s["return_status"]), int(s["iter_count"]), *(np.asarray(r[k]).ravel() for k in ("x", "lam_x", "lam_a")))

    def clarabel(self, x, H, gf, J, g, big: float = 1e4):
        """Clarabel (cvxpy) on the same QP, infinite bounds left out: (status, dx)."""
        import cvxpy as cp
        import numpy as np
        import scipy.sparse as sp

        st = self.st
        A = sp.csc_matrix(J.sparse())
        lba, uba = st.lbg - g, st.ubg - g
        eq = st.lbg == st.ubg
        lo, hi = np.isfinite(lba) & ~eq, np.isfinite(uba) & ~eq
        v = cp.Variable(len(x))
        cons = [A[eq] @ v == lba[eq], A[lo] @ v >= lba[lo], A[hi] @ v <= uba[hi],
                v >= np.maximum(st.lbx - x, -big), v <= np.minimum(st.ubx - x, big)]
        prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(v, cp.psd_wrap(sp.csc_matrix(H))) + gf @ v), cons)
        try:
            prob.solve(solver="CLARABEL")
        except cp.error.SolverError:
            return "solver error", None
        return prob.status, v.value


def stage_ipopt(st, x0):
    """IPOPT on the stage NLP itself: its optimum and multipliers (the reference answer)."""
    import casadi as ca
    import numpy as np

    solver = ca.nlpsol("stage_ipopt", "ipopt", st._nlp,
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10}})
    r = solver(x0=x0, lbx=st.lbx, ubx=st.ubx, lbg=st.lbg, ubg=st.ubg)
    return {k: np.asarray(v).ravel() for k, v in r.items()}, solver.stats()


def probe_sqp(qp, x, max_iter: int, inf: float = 1e4):
    """A plain SQP: hpipm QPs on the clipped exact Hessian, ℓ1-merit Armijo backtracking.
    Returns (converged, iterations, x, Counter of hpipm statuses)."""
    import numpy as np
    import scipy.sparse as sp

    st = qp.st
    lam_g, lam_x, sigma, statuses = np.zeros(len(st.lbg)), np.zeros(len(x)), 0.0, Counter()
    lb, ub = np.r_[st.lbx, st.lbg], np.r_[st.ubx, st.ubg]

    def viol(xv, gv):
        z = np.r_[xv, gv]
        return np.maximum(lb - z, 0.0) + np.maximum(z - ub, 0.0)

    for it in range(max_iter + 1):
        H, gf, J, g = qp.at(x, lam_g, clip=True)
        f = float(qp.fg(x)[0])
        grad_lag = gf + sp.csc_matrix(J.sparse()).T @ lam_g + lam_x
        if viol(x, g).max() < KKT_TOL and np.abs(grad_lag).max() < KKT_TOL:
            return True, it, x, statuses
        if it == max_iter:
            break
        status, _n, dx, lq_x, lq_g = qp.hpipm(x, H, gf, J, g, inf)
        statuses[status] += 1
        if not np.all(np.isfinite(dx)):
            break
        sigma = max(sigma, 1.01 * np.abs(np.r_[lq_x, lq_g]).max())
        phi0 = f + sigma * viol(x, g).sum()
        slope = gf @ dx - sigma * viol(x, g).sum()
        t = 1.0
        for _ in range(30):
            fc, gc = (np.asarray(v).ravel() for v in qp.fg(x + t * dx))
            if float(fc[0]) + sigma * viol(x + t * dx, gc).sum() <= phi0 + 1e-4 * t * slope:
                break
            t *= 0.5
        x = x + t * dx
        lam_g, lam_x = lam_g + t * (lq_g - lam_g), lam_x + t * (lq_x - lam_x)
    return False, it, x, statuses


def sqpmethod(st, x0, opts: dict, max_iter: int):
    """CasADi's sqpmethod with qpsol=hpipm: (status, iterations, x)."""
    import casadi as ca
    import numpy as np

    o = st._opts
    qpsol = {"N": o["N"], "nx": o["nx"], "nu": o["nu"], "ng": o["ng"], "error_on_fail": False,
             "inf": opts.pop("inf", 1e8), "hpipm": {"mode": "robust", "iter_max": 200}}
    try:
        solver = ca.nlpsol("sqp", "sqpmethod", st._nlp, {
            "qpsol": "hpipm", "qpsol_options": qpsol, "print_time": False, "error_on_fail": False,
            "max_iter": max_iter, "print_header": False, **opts})
    except RuntimeError as exc:
        return f"refused: {str(exc).strip().splitlines()[-1][:90]}", 0, None
    with quiet() as out:
        r = solver(x0=x0, lbx=st.lbx, ubx=st.ubx, lbg=st.lbg, ubg=st.ubg)
    try:
        s = solver.stats()
        status, its = s["return_status"], s["iter_count"]
    except RuntimeError:  # sqpmethod returned without setting a status (convexify failed)
        rows = [line for line in out["text"].splitlines() if line.strip()[:1].isdigit()]
        status, its = "stopped without a status (stats() raises)", len(rows) - 1
    return status, its, np.asarray(r["x"]).ravel()


def main(argv=None) -> int:
    import numpy as np

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="circle")
    ap.add_argument("--vehicle", default="tum-racecar")
    ap.add_argument("--step", type=float, default=8.0)
    ap.add_argument("--max-iter", type=int, default=100)
    ap.add_argument("--margin", type=float, default=CLIP_MARGIN, help="eigenvalue clipping margin of the probe SQP")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    tr, st, x0 = build(a.track, a.step, a.vehicle)
    qp = StageQp(st, a.margin)
    ref, ref_stats = stage_ipopt(st, x0)
    lap_of = lambda x: float(tr.lap_time_fn(st.from_stages(x)))  # noqa: E731
    ref_lap = lap_of(ref["x"])
    rows = [("IPOPT on the stage NLP", "", ref_stats["return_status"], ref_stats["iter_count"], f"lap {ref_lap:.6f} s")]

    for clip in (False, True):
        H, gf, J, g = qp.at(ref["x"], ref["lam_g"], clip=clip)
        for mode in ("robust", "balance", "speed")[:3 - clip]:
            status, n, dx, _lx, lg = qp.hpipm(ref["x"], H.copy(), gf, J, g, 1e8, mode)
            rows.append((f"optimum QP ({'clipped' if clip else 'exact'} Hessian)", f"hpipm {mode}", status, n,
                         f"‖dx‖∞ {np.abs(dx).max():.1e}, ‖λ−λ_IPOPT‖∞ {np.abs(lg - ref['lam_g']).max():.1e}"))

    H, gf, J, g = qp.at(x0, np.zeros(len(st.lbg)), clip=True)
    cl_status, cl_dx = qp.clarabel(x0, H, gf, J, g)
    rows.append(("seed QP (clipped Hessian)", "Clarabel", cl_status, "", ""))
    for inf in (1e8, 1e7, 1e4):
        status, n, dx, _lx, _lg = qp.hpipm(x0, H.copy(), gf, J, g, inf)
        diff = f"‖dx − dx_Clarabel‖∞ {np.abs(dx - cl_dx).max():.1e}" if cl_dx is not None else ""
        rows.append(("seed QP (clipped Hessian)", f"hpipm robust, inf={inf:g}", status, n, diff))

    for opts in ({}, {"inf": 1e4}, {"inf": 1e4, "convexify_strategy": "regularize"},
                 {"inf": 1e4, "convexify_strategy": "regularize", "max_iter_ls": 20, "beta": 0.5},
                 {"inf": 1e4, "convexify_strategy": "eigen-clip"}, {"inf": 1e4, "elastic_mode": True}):
        t0 = time.perf_counter()
        status, its, x = sqpmethod(st, x0, dict(opts), a.max_iter)
        res = f"lap {lap_of(x):.6f} s, violation {tr.violation(st.from_stages(x)):.1e}" if x is not None else ""
        rows.append(("sqpmethod from the seed", repr(opts), status, its, f"{res} ({time.perf_counter() - t0:.0f} s)"))

    for start, x in (("seed", x0), ("IPOPT's primal optimum", ref["x"])):
        t0 = time.perf_counter()
        ok, its, xs, statuses = probe_sqp(qp, x.copy(), a.max_iter)
        rows.append((f"probe SQP from the {start}", f"hpipm inf=1e4, clip {a.margin:g}", "converged" if ok else "not converged",
                     its, f"lap {lap_of(xs):.6f} s ({lap_of(xs) / ref_lap - 1:+.1e}), hpipm statuses {dict(statuses)} "
                          f"({time.perf_counter() - t0:.0f} s)"))

    print(f"{a.track}, {a.step:g} m ({st.n} intervals), {a.vehicle}; load avg {0.5 * (load0 + os.getloadavg()[0]):.1f}\n")
    print("| probe | setting | status | iterations | result |\n|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(str(c) for c in r) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
