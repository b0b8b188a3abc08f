"""An elastic SQP on the stage-ordered NLP whose QPs hpipm solves (``nlp_solver=sqp-hpipm``).

CasADi's own ``sqpmethod`` does not converge on this problem (docs/mintime.md, "An SQP with
hpipm"): hpipm's Riccati recursion needs convex stage blocks, away from the optimum the
linearized rows with their bounds are (nearly) infeasible, and its elastic mode appends slack
columns that no stage structure describes. This SQP keeps the stage structure and makes every
QP feasible (Sℓ1QP, Fletcher 1985):

- **Elastic rows, stage-local.** Every inequality row of stage k gets a slack s ≥ 0 per finite
  side (lb ≤ g + J·d + s⁺, g + J·d − s⁻ ≤ ub), priced ρ per unit in the QP's objective; the
  slacks are extra controls of stage k, so hpipm sees the same chain with wider stages.
  Equality rows (collocation, load transfer, gap closing, the periodic lap) stay hard: with the
  collocation states, γ_y and the next state among the unknowns they can be met.
- **Convex stage blocks.** The exact Hessian of the Lagrangian is block diagonal over the
  stages' [x_k, u_k]; each block's eigenvalues are mirrored to their absolute values and
  floored at ``margin`` (slacks get ``margin``), one batched ``eigh`` per block size. (The exact
  Hessian itself is beyond hpipm here, even near the optimum: its QPs end at hpipm's iteration
  cap.) A QP hpipm still fails is solved again with δ·I added (×10 each time; δ shrinks by 10
  per solved QP).
- **Globalization.** The ℓ1 merit f + ρ‖violation‖₁ with Armijo backtracking on the QP's
  predicted decrease and one second-order correction when the full step fails (a QP with the
  residual g(w + d) − J·d: the remedy for the Maratos effect). ρ is raised to 1.5× the largest
  QP multiplier when that is above it, only from a QP that met its linearization (with slacks in
  use the elastic rows' multipliers are ρ itself and the rule would run away).
- Converged when the scaled rows are met to ``tol`` and the gradient of the Lagrangian, divided
  as IPOPT divides it by max(1, mean |multiplier| / 100), is below ``tol_du`` (∞-norms, the NLP's
  scaled variables); the caller checks the answer against the transcription's own rows as for
  fatrop.

hpipm gets finite bounds only (:data:`HPIPM_INF` for an absent one: at CasADi's default 1e8 its
interior point fails on the first QP, docs/mintime.md).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse as sps

from racebench.errors import InputError
from racebench.mintime.stages import StructuredFailure, value_kind

HPIPM_INF = 1e4
"""What hpipm is given for an absent bound, in the NLP's scaled units (they are O(1))."""
HPIPM_DEFAULTS = {"mode": "robust", "iter_max": 200}
"""hpipm's options unless ``hpipm.*`` says otherwise (``speed`` fails these QPs: status 2)."""


@dataclass
class SqpOptions:
    max_iter: int = 300
    tol: float = 1e-6
    """Largest scaled row violation counted as converged."""
    tol_du: float = 1e-5
    """Largest (scaled) gradient of the Lagrangian counted as converged: hpipm's QP answers are
    accurate to about 1e-6 in it (the SQP's dual infeasibility stalls there), tighter hpipm
    tolerances make its QPs run to their iteration cap."""
    max_time_s: float = float("inf")
    margin: float = 1e-4
    """Smallest eigenvalue of a stage's Hessian block after mirroring."""
    rho0: float = 10.0
    """Starting price of the slacks and weight of the merit's violation."""
    rho_factor: float = 1.5
    armijo: float = 1e-4
    max_backtracks: int = 30
    delta_min: float = 1e-3
    """First δ added to the Hessian's diagonal when hpipm fails a QP."""
    max_regularizations: int = 8
    hpipm: dict = field(default_factory=dict)
    """hpipm's own options (``hpipm.*``) over :data:`HPIPM_DEFAULTS`."""


class ElasticSqp:
    """The elastic SQP of one :class:`~racebench.mintime.stages.StageLayout`."""

    def __init__(self, layout, opts: SqpOptions | None = None):
        self.st, self.opts = layout, opts or SqpOptions()
        o = layout._opts
        n = o["N"]
        self.nx, self.nu, self.ng = list(o["nx"]), list(o["nu"]), list(o["ng"])
        lbg, ubg = layout.lbg, layout.ubg
        eq = lbg == ubg
        lo, hi = np.flatnonzero(np.isfinite(lbg) & ~eq), np.flatnonzero(np.isfinite(ubg) & ~eq)
        # rows of stage k: [gap rows (nx[k+1]), path rows (ng[k])]; stage N: its path rows
        row_start = np.cumsum([0] + [self.nx[k + 1] + self.ng[k] for k in range(n)])
        stage_of_row = np.searchsorted(row_start, np.arange(len(lbg)), side="right") - 1
        s_rows = np.r_[lo, hi]
        if np.any(stage_of_row[s_rows] >= n):
            raise StructuredFailure("sqp-hpipm: an inequality row at the last stage (no controls to slack)")
        s_sign = np.r_[np.ones(len(lo)), -np.ones(len(hi))]  # lb ≤ g + s  /  g − s ≤ ub
        s_stage = stage_of_row[s_rows]
        order = np.argsort(s_stage, kind="stable")
        self.s_rows, self.s_sign, s_stage = s_rows[order], s_sign[order], s_stage[order]
        self.ns = np.bincount(s_stage, minlength=n + 1)
        # columns: stage k's [x_k, u_k] keep their order, its slacks follow them
        old_sizes = np.add(self.nx, self.nu)
        old_start = np.r_[0, np.cumsum(old_sizes)]
        new_sizes = old_sizes + self.ns
        new_start = np.r_[0, np.cumsum(new_sizes)]
        self.n_old, self.n_new = int(old_start[-1]), int(new_start[-1])
        col_stage = np.searchsorted(old_start, np.arange(self.n_old), side="right") - 1
        self.new_col = np.arange(self.n_old) + (new_start - old_start)[col_stage]
        """The QP column of every NLP variable."""
        rank = np.arange(len(s_stage)) - np.r_[0, np.cumsum(self.ns)][s_stage]
        self.s_col = (new_start[:-1] + old_sizes)[s_stage] + rank
        self.blocks = list(zip(new_start[:-1], new_sizes))
        self._fg = ca.Function("sqp_fg", [layout.mapped.w], list(layout.mapped.f_and_g))
        self._prepare(nu_qp=list(np.add(self.nu, self.ns)[:-1]) + [0])

    # ------------------------------------------------------------------ QP structure
    def _prepare(self, nu_qp: list[int]):
        st = self.st
        # Jacobian: the NLP's pattern moved to the QP columns, then one entry per slack
        jr, jc = (np.asarray(a) for a in st.mapped.jac_g.sparsity_out(1).get_triplet())
        self._j_perm, self._j_sp = _csc_order(np.r_[jr, self.s_rows], np.r_[self.new_col[jc], self.s_col],
                                              (len(st.lbg), self.n_new))
        # Hessian: dense stage blocks [x_k, u_k, s_k]
        ii = [s0 + np.repeat(np.arange(n), n) for s0, n in self.blocks]
        jj = [s0 + np.tile(np.arange(n), n) for s0, n in self.blocks]
        r, c = np.concatenate(ii), np.concatenate(jj)
        self._h_perm, self._h_sp = _csc_order(r, c, (self.n_new, self.n_new))
        self._h_diag = (r == c)[self._h_perm].astype(float)
        # where every nonzero of the NLP's Hessian lands in its stage block
        hr, hc = (np.asarray(a) for a in st.mapped.hess_lag_full.sparsity_out(1).get_triplet())
        nr, nc = self.new_col[hr], self.new_col[hc]
        starts = np.array([b[0] for b in self.blocks])
        kb = np.searchsorted(starts, nr, side="right") - 1
        if np.any(np.searchsorted(starts, nc, side="right") - 1 != kb):
            raise StructuredFailure("sqp-hpipm: the Hessian of the Lagrangian is not block diagonal over the stages")
        self._groups = []
        """Per block size: (blocks, the Hessian nonzeros in them, their (block, row, col))."""
        sizes = np.array([b[1] for b in self.blocks])
        for size in np.unique(sizes):
            ks = np.flatnonzero(sizes == size)
            pos = np.full(len(self.blocks), -1)
            pos[ks] = np.arange(len(ks))
            sel = np.flatnonzero(pos[kb] >= 0)
            self._groups.append((ks, int(size), sel, pos[kb[sel]], nr[sel] - starts[kb[sel]], nc[sel] - starts[kb[sel]]))
        self.conic = ca.conic("sqp_qp", "hpipm", {"h": self._h_sp, "a": self._j_sp}, {
            "N": len(self.blocks) - 1, "nx": self.nx, "nu": nu_qp, "ng": self.ng, "inf": HPIPM_INF,
            "error_on_fail": False, "hpipm": {**HPIPM_DEFAULTS, **self.opts.hpipm}})
        self._lbq, self._ubq = np.full(self.n_new, -np.inf), np.full(self.n_new, np.inf)
        self._lbq[self.s_col] = 0.0

    def _convex_blocks(self, H_nz: np.ndarray) -> np.ndarray:
        """The NLP Hessian's stage blocks, eigenvalues mirrored and floored: the QP's CSC values."""
        dense = [None] * len(self.blocks)
        for ks, size, sel, b, i, j in self._groups:
            B = np.zeros((len(ks), size, size))
            np.add.at(B, (b, i, j), H_nz[sel])
            ev, V = np.linalg.eigh(0.5 * (B + B.transpose(0, 2, 1)))
            B = np.einsum("kij,kj,klj->kil", V, np.maximum(np.abs(ev), self.opts.margin), V)
            for k, block in zip(ks, B):
                dense[k] = block.ravel()
        return np.concatenate(dense)[self._h_perm]

    def _qp(self, h, gq, a, g, lbq, ubq):
        st = self.st
        h = ca.DM(self._h_sp, h)
        t0 = time.perf_counter()
        sol = self.conic(h=h, g=gq, a=a, lba=st.lbg - g, uba=st.ubg - g, lbx=lbq, ubx=ubq)
        self.last_qp_s += time.perf_counter() - t0
        z = np.asarray(sol["x"]).ravel()
        status = int(self.conic.stats().get("return_status", -1))
        return sol, z, status if np.all(np.isfinite(z)) else max(status, 1)

    def _violation(self, g: np.ndarray) -> np.ndarray:
        return np.maximum(self.st.lbg - g, 0.0) + np.maximum(g - self.st.ubg, 0.0)

    def _merit(self, w: np.ndarray, rho: float) -> float:
        f, g = (np.asarray(v).ravel() for v in self._fg(w))
        phi = float(f[0]) + rho * self._violation(g).sum()
        return phi if np.isfinite(phi) else np.inf

    # ------------------------------------------------------------------ solve
    def solve(self, w0: np.ndarray) -> dict:
        """The SQP from stage-ordered ``w0``; BLAS on one thread (its batched small ``eigh`` is
        many times slower with threads that compete with other solves). Returns the stage
        vector ``w_stages``, the status, iterations, history and timings; raises
        :class:`StructuredFailure` when it stops without converging."""
        import threadpoolctl

        with threadpoolctl.threadpool_limits(1, user_api="blas"):
            return self._solve(w0)

    def _solve(self, w0: np.ndarray) -> dict:
        st, o, m = self.st, self.opts, self.st.mapped
        lbx, ubx = st.lbx, st.ubx
        w = np.clip(np.asarray(w0, float), lbx, ubx)
        lam_g, lam_x = np.zeros(len(st.lbg)), np.zeros(len(w))
        rho, delta = o.rho0, 0.0
        history, t_eval, statuses = [], 0.0, {}
        t_start = time.perf_counter()
        self.last_qp_s = 0.0
        """Seconds in hpipm (CasADi's conic call) of the last solve, also when it failed."""

        def failure(why: str, it: int) -> StructuredFailure:
            return StructuredFailure(f"sqp-hpipm {why} (after {it} iterations; hpipm statuses {statuses})",
                                     {"iterations": it, "wall_s": time.perf_counter() - t_start})

        for it in range(o.max_iter + 1):
            t0 = time.perf_counter()
            f, g = (np.asarray(v).ravel() for v in self._fg(w))
            f = float(f[0])
            grad_f = np.asarray(m.grad_f_only(w, [])).ravel()
            J = m.jac_g(w, [])[1]
            J_nz = np.asarray(J.nonzeros())
            H_nz = np.asarray(m.hess_lag_full(w, [], 1.0, lam_g)[1].nonzeros())
            t_eval += time.perf_counter() - t0
            viol = self._violation(g)
            Jsp = sps.csc_matrix((J_nz, J.sparsity().row(), J.sparsity().colind()), shape=(len(g), len(w)))
            inf_pr = float(viol.max(initial=0.0))
            # IPOPT's scaling of the dual infeasibility: by the mean multiplier over 100, at least 1
            s_d = max(1.0, (np.abs(lam_g).sum() + np.abs(lam_x).sum()) / (len(lam_g) + len(lam_x)) / 100.0)
            inf_du = float(np.abs(grad_f + Jsp.T @ lam_g + lam_x).max(initial=0.0)) / s_d
            row = {"iteration": it, "objective": f, "inf_pr": inf_pr, "inf_du": inf_du, "penalty": rho}
            history.append(row)
            if inf_pr <= o.tol and inf_du <= o.tol_du:
                wall = time.perf_counter() - t_start
                return {"w_stages": w, "objective": f, "return_status": "Solve_Succeeded", "iterations": it,
                        "history": history,
                        "timings_s": {"ipopt": wall, "function_evals": t_eval,
                                      "ipopt_without_evals": max(wall - t_eval, 0.0),
                                      "linear_algebra": self.last_qp_s}}
            if it == o.max_iter:
                raise failure(f"stopped without converging (violation {inf_pr:.1e}, dual {inf_du:.1e})", it)
            if time.perf_counter() - t_start > o.max_time_s:
                raise failure(f"had not converged after max_time_s = {o.max_time_s:g} s", it)
            # the elastic QP
            h = self._convex_blocks(H_nz)
            a = ca.DM(self._j_sp, np.r_[J_nz, self.s_sign][self._j_perm])
            gq = np.zeros(self.n_new)
            gq[self.new_col], gq[self.s_col] = grad_f, rho
            lbq, ubq = self._lbq.copy(), self._ubq.copy()
            lbq[self.new_col], ubq[self.new_col] = lbx - w, ubx - w
            for _retry in range(o.max_regularizations + 1):
                h_used = h + delta * self._h_diag
                sol, z, status = self._qp(h_used, gq, a, g, lbq, ubq)
                statuses[status] = statuses.get(status, 0) + 1
                if status == 0:
                    break
                delta = max(10.0 * delta, o.delta_min)
            else:
                raise failure(f"could not solve its QP (hpipm status {status} at regularization {delta:.0e})", it)
            qp_iterations = float(self.conic.stats().get("iter_count", 0))
            row["regularization"] = delta
            delta = delta / 10.0 if delta > o.delta_min else 0.0
            d, s = z[self.new_col], z[self.s_col]
            lq_g = np.asarray(sol["lam_a"]).ravel()
            lq_x = np.asarray(sol["lam_x"]).ravel()[self.new_col]
            if s.sum() <= o.tol:
                rho = max(rho, o.rho_factor * float(np.abs(lq_g).max(initial=0.0)))
            # the line search on the ℓ1 merit
            phi0 = f + rho * viol.sum()
            slope = min(grad_f @ d + rho * (s.sum() - viol.sum()), 0.0)
            t, soc = 1.0, False
            for _ls in range(o.max_backtracks):
                if self._merit(w + t * d, rho) <= phi0 + o.armijo * t * slope:
                    break
                if t == 1.0:  # the full step failed: correct it for the rows' curvature
                    _f1, g1 = (np.asarray(v).ravel() for v in self._fg(w + d))
                    _sol2, z2, status2 = self._qp(h_used, gq, a, g1 - Jsp @ d, lbq, ubq)
                    if status2 == 0 and self._merit(w + z2[self.new_col], rho) <= phi0 + o.armijo * slope:
                        d, soc = z2[self.new_col], True
                        break
                t *= 0.5
            w = np.clip(w + t * d, lbx, ubx)
            lam_g += t * (lq_g - lam_g)
            lam_x += t * (lq_x - lam_x)
            row.update({"alpha_pr": t, "d_norm": float(np.abs(d).max(initial=0.0)), "qp_status": float(status),
                        "qp_iterations": qp_iterations, "slack_sum": float(s.sum()), "second_order_correction": float(soc)})
        raise AssertionError("unreachable")


def _csc_order(rows: np.ndarray, cols: np.ndarray, shape: tuple) -> tuple[np.ndarray, ca.Sparsity]:
    """(the permutation that puts entries given as (rows, cols) in CSC order, that CSC sparsity)."""
    m = sps.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)), shape=shape)
    m.sort_indices()
    return m.data.astype(int) - 1, ca.Sparsity(shape[0], shape[1], m.indptr.tolist(), m.indices.tolist())


@functools.cache
def _hpipm_refuses(name: str, kind: str) -> str | None:
    """None if CasADi's hpipm interface takes option ``name`` with a value of ``kind``."""
    value = {"int": 1, "float": 1.0, "bool": True, "str": "robust"}[kind]
    try:
        ca.conic("probe", "hpipm", {"h": ca.Sparsity.diag(2), "a": ca.Sparsity.dense(1, 2)},
                 {"N": 1, "nx": [1, 1], "nu": [0, 0], "ng": [0, 0], "hpipm": {name: value}})
    except RuntimeError as exc:
        return str(exc).strip().splitlines()[-1]
    return None


def check_hpipm_option(name: str, value, where: str):
    """``value`` if hpipm has option ``name`` (tried on a toy QP once per name); else a one-line
    InputError naming ``where``."""
    problem = _hpipm_refuses(name, value_kind(value))
    if problem is not None and "Unknown option" in problem:
        raise InputError(f"option {where}: hpipm has no option '{name}'")
    return value
