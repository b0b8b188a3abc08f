"""One linearized minimum-curvature QP: its data, the curvature Jacobian, Clarabel and cvxpy backends."""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass

import clarabel
import numpy as np
import piqp
import scipy.sparse as sp

from racebench.errors import RacebenchError
from racebench.track import Track
from racebench.mincurv.defaults import _CVXPY_STATUS, _OK_STATUSES
from racebench.mincurv.geometry import Linearization, _midpoint_derivatives, _weights, simpson_weights

class QpFailure(RacebenchError):
    """Clarabel did not solve a minimum-curvature QP; ``status`` is Clarabel's own status."""

    def __init__(self, message: str, status: str):
        super().__init__(message)
        self.status = status


# ---------------------------------------------------------------------- QP data
LINEARIZATIONS = ("exact", "frozen")


@dataclass(frozen=True)
class _QpData:
    """The numbers of one linearized QP, as per-point vectors (length N).

    Equality rows i (per coordinate c): T_i·(M^c_{i−1}, M^c_i, M^c_{i+1}) + G^c_i·(α_{i−1}, α_i,
    α_{i+1}) = r^c_i. Objective: over the blocks, Σ (e_i + j_a0·α_i + j_a1·α_{i+1} + j_x0·M^x_i
    + j_x1·M^x_{i+1} + j_y0·M^y_i + j_y1·M^y_{i+1})², i.e. Σ w·(a linearized κ)².
    """

    t_lo: np.ndarray  # T's band: coefficients of M_{i-1}, M_i, M_{i+1} in row i
    t_di: np.ndarray
    t_up: np.ndarray
    gx: tuple[np.ndarray, np.ndarray, np.ndarray]  # coefficients of α_{i-1}, α_i, α_{i+1}
    gy: tuple[np.ndarray, np.ndarray, np.ndarray]
    rx: np.ndarray
    ry: np.ndarray
    blocks: list[tuple[dict[str, np.ndarray], np.ndarray]]
    """Residual blocks (J, e), J's coefficients "a0", "a1", "x0", "x1", "y0", "y1" as above,
    already scaled by √weight: the knots, then the segment midpoints."""
    q_alpha: np.ndarray
    """A linear term in α: Σκ²·∂w/∂α, the first-order change of the weights (``weighted``)."""
    lb: np.ndarray
    ub: np.ndarray


def _qp_data(track: Track, lin: Linearization, alpha: np.ndarray, lb, ub, weighted: bool,
             exact: bool = True) -> _QpData:
    """The QP linearized at the line ``alpha`` (whose spline is ``lin``).

    ``exact``: the full first-order model of the curvature at the knots and segment midpoints in
    (α, M): the chord knots h(α) and the first derivatives p'(α, M) move with the line
    (:func:`curvature_jacobian`).
    Otherwise Heilmeier's: h and p' frozen, κ = q_x·M^x + q_y·M^y.
    """
    h = lin.h_m
    h_prev = np.roll(h, 1)
    nrm = track.normal
    zero = np.zeros_like(h)
    if exact:
        g, r, raw = curvature_jacobian(lin, nrm, alpha)
        blocks = [({k: np.sqrt(w) * v for k, v in jac.items()}, np.sqrt(w) * e)
                  for (jac, e), w in zip(raw, simpson_weights(h, weighted))]
        q_alpha = _weight_gradient(lin, nrm) if weighted else zero
    else:
        sw = np.sqrt(_weights(h)) if weighted else np.ones_like(h)
        gp, ge = 1.0 / h_prev, 1.0 / h
        g = tuple(np.stack([-gp * np.roll(nrm[:, c], 1), (gp + ge) * nrm[:, c],
                            -ge * np.roll(nrm[:, c], -1)]) for c in (0, 1))
        c_xy = np.column_stack([track.x_m, track.y_m])
        r = [gp * (np.roll(c_xy[:, c], 1) - c_xy[:, c]) + ge * (np.roll(c_xy[:, c], -1) - c_xy[:, c])
             for c in (0, 1)]
        blocks = [({"a0": zero, "a1": zero, "x0": sw * lin.qx, "x1": zero, "y0": sw * lin.qy,
                    "y1": zero}, zero)]
        q_alpha = zero
    return _QpData(t_lo=h_prev / 6.0, t_di=(h_prev + h) / 3.0, t_up=h / 6.0, gx=tuple(g[0]),
                   gy=tuple(g[1]), rx=r[0], ry=r[1], blocks=blocks, q_alpha=q_alpha,
                   lb=lb, ub=ub)


def _weight_gradient(lin: Linearization, normal: np.ndarray) -> np.ndarray:
    """∂/∂α of Σ w_k κ_k² + Σ w_m κ_m² through the Simpson weights (h moves with α), κ fixed."""
    h, p = lin.h_m, lin.p_m
    u = (np.roll(p, -1, axis=0) - p) / h[:, None]
    h_a = -np.einsum("ij,ij->i", u, normal)
    h_b = np.einsum("ij,ij->i", u, np.roll(normal, -1, axis=0))
    k2, km2 = lin.kappa_radpm**2, lin.kappa_mid_radpm**2
    c = (k2 + np.roll(k2, -1)) / 6.0 + 4.0 * km2 / 6.0  # ∂(cost)/∂h_j
    return c * h_a + np.roll(c * h_b, 1)


def curvature_jacobian(lin: Linearization, normal: np.ndarray, alpha: np.ndarray):
    """First-order model of the knots' curvature of the chord-length spline, moved along normals.

    The spline's M solve g(α, M) = T(h) M − D(h) P = 0 with P = c + α·n and h_i = |P_{i+1} − P_i|;
    its first derivatives are p'_i = (P_{i+1} − P_i)/h_i − h_i (2M_i + M_{i+1})/6 and
    κ_i = p'_i × M_i / |p'_i|³. Linearized at (α₀, M₀): the equality rows T₀ M + G α = T₀ M₀ + G α₀
    with G = ∂g/∂α (h moves with α), and κ ≈ e + J·(α, M) with J = ∂κ/∂(α, M) through M, p' and h.
    The same for the curvature halfway along each segment. Returns (G as (2, 3, N) bands per
    coordinate, the right-hand sides (2, N), [(J's six coefficient vectors, e) at the knots,
    the same at the midpoints]).
    """
    p, m, d1, h = lin.p_m, lin.m_1pm, lin.d1, lin.h_m
    h_prev = np.roll(h, 1)
    p_nxt, p_prv = np.roll(p, -1, axis=0), np.roll(p, 1, axis=0)
    m_nxt, m_prv = np.roll(m, -1, axis=0), np.roll(m, 1, axis=0)
    n_nxt, n_prv = np.roll(normal, -1, axis=0), np.roll(normal, 1, axis=0)
    chord = p_nxt - p
    u = chord / h[:, None]
    h_a = -np.einsum("ij,ij->i", u, normal)  # ∂h_i/∂α_i
    h_b = np.einsum("ij,ij->i", u, n_nxt)  # ∂h_i/∂α_{i+1}
    h_a_prev, h_b_prev = np.roll(h_a, 1), np.roll(h_b, 1)
    a = m_prv / 6.0 + m / 3.0 + (p_prv - p) / h_prev[:, None] ** 2  # ∂g_i/∂h_{i−1}
    b = m / 3.0 + m_nxt / 6.0 + chord / h[:, None] ** 2  # ∂g_i/∂h_i
    gp, ge = 1.0 / h_prev, 1.0 / h
    g = np.empty((2, 3, len(h)))
    for c in (0, 1):
        g[c, 0] = a[:, c] * h_a_prev - gp * n_prv[:, c]
        g[c, 1] = a[:, c] * h_b_prev + b[:, c] * h_a + (gp + ge) * normal[:, c]
        g[c, 2] = b[:, c] * h_b - ge * n_nxt[:, c]
    # right-hand side T₀M₀ + Gα₀ = D₀P₀ + Gα₀
    dp = gp[:, None] * (p_prv - p) + ge[:, None] * chord
    al_prv, al_nxt = np.roll(alpha, 1), np.roll(alpha, -1)
    r = np.stack([dp[:, c] + g[c, 0] * al_prv + g[c, 1] * alpha + g[c, 2] * al_nxt for c in (0, 1)])
    speed = np.hypot(d1[:, 0], d1[:, 1])
    kappa = lin.kappa_radpm
    rx = m[:, 1] / speed**3 - 3.0 * kappa * d1[:, 0] / speed**2  # ∂κ/∂p'
    ry = -m[:, 0] / speed**3 - 3.0 * kappa * d1[:, 1] / speed**2
    v = -chord / h[:, None] ** 2 - (2.0 * m + m_nxt) / 6.0  # ∂p'/∂h_i
    rv = rx * v[:, 0] + ry * v[:, 1]
    jac = {
        "a0": -(rx * normal[:, 0] + ry * normal[:, 1]) / h + rv * h_a,
        "a1": (rx * n_nxt[:, 0] + ry * n_nxt[:, 1]) / h + rv * h_b,
        "x0": lin.qx - rx * h / 3.0, "y0": lin.qy - ry * h / 3.0,
        "x1": -rx * h / 6.0, "y1": -ry * h / 6.0,
    }
    # the middle of each segment: p' = chord/h − h (M_{i+1} − M_i)/24, p'' = (M_i + M_{i+1})/2
    d1m, d2m = _midpoint_derivatives(p, m, h)
    speed_m = np.hypot(d1m[:, 0], d1m[:, 1])
    kappa_m = lin.kappa_mid_radpm
    qmx, qmy = -d1m[:, 1] / speed_m**3, d1m[:, 0] / speed_m**3  # ∂κ/∂p''
    rmx = d2m[:, 1] / speed_m**3 - 3.0 * kappa_m * d1m[:, 0] / speed_m**2  # ∂κ/∂p'
    rmy = -d2m[:, 0] / speed_m**3 - 3.0 * kappa_m * d1m[:, 1] / speed_m**2
    vm = -chord / h[:, None] ** 2 - (m_nxt - m) / 24.0  # ∂p'/∂h_i
    rvm = rmx * vm[:, 0] + rmy * vm[:, 1]
    jac_m = {
        "a0": -(rmx * normal[:, 0] + rmy * normal[:, 1]) / h + rvm * h_a,
        "a1": (rmx * n_nxt[:, 0] + rmy * n_nxt[:, 1]) / h + rvm * h_b,
        "x0": 0.5 * qmx + rmx * h / 24.0, "x1": 0.5 * qmx - rmx * h / 24.0,
        "y0": 0.5 * qmy + rmy * h / 24.0, "y1": 0.5 * qmy - rmy * h / 24.0,
    }
    z0 = (alpha, np.roll(alpha, -1), m[:, 0], m_nxt[:, 0], m[:, 1], m_nxt[:, 1])
    e = kappa - sum(jac[k] * v for k, v in zip(_J_KEYS, z0))
    e_m = kappa_m - sum(jac_m[k] * v for k, v in zip(_J_KEYS, z0))
    return g, r, [(jac, e), (jac_m, e_m)]


class _Assembler:
    """A fixed CSC pattern from COO positions; duplicates are summed by ``data(values)``."""

    def __init__(self, rows, cols, shape):
        keys = np.asarray(cols, np.int64) * shape[0] + np.asarray(rows, np.int64)
        uniq, self._inverse = np.unique(keys, return_inverse=True)
        self._n = len(uniq)
        r, c = uniq % shape[0], uniq // shape[0]
        indptr = np.concatenate([[0], np.cumsum(np.bincount(c, minlength=shape[1]))])
        self.pattern = sp.csc_matrix((np.zeros(self._n), r, indptr), shape=shape)

    def data(self, values) -> np.ndarray:
        return np.bincount(self._inverse, weights=values, minlength=self._n)

    def with_data(self, data: np.ndarray) -> sp.csc_matrix:
        """The pattern with these (already summed) nonzeros."""
        m = self.pattern.copy()
        m.data = data
        return m


def _spline_pattern(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the 2N linearized spline rows in z = (α, M^x, M^y): row i of coordinate c
    touches α and M^c at i − 1, i, i + 1 (periodic); values in :func:`_spline_values`' order."""
    idx = np.arange(n)
    lo, up = (idx - 1) % n, (idx + 1) % n
    mx, my = n, 2 * n
    rows = np.concatenate([np.tile(idx, 6), np.tile(idx + n, 6)])
    cols = np.concatenate([lo, idx, up, mx + lo, mx + idx, mx + up, lo, idx, up, my + lo, my + idx, my + up])
    return rows, cols


def _spline_values(qd: _QpData) -> list[np.ndarray]:
    """The spline rows' coefficients, in :func:`_spline_pattern`'s order."""
    return [qd.gx[0], qd.gx[1], qd.gx[2], qd.t_lo, qd.t_di, qd.t_up,
            qd.gy[0], qd.gy[1], qd.gy[2], qd.t_lo, qd.t_di, qd.t_up]


class _ClarabelQP:
    """Clarabel's own API on sparse matrices; the pattern is built once per N (per call).

    z = (α, M^x, M^y); min ½ zᵀPz + qᵀz with P = 2 JᵀJ (upper triangle), q = 2 Jᵀe;
    A's rows: x-equalities, y-equalities (zero cone), α ≤ ub, −α ≤ −lb (nonnegative cone).

    ``reuse``: a QP whose rows are among those of the last solver built in this object gets that
    solver's rows and its numbers through ``DefaultSolver.update`` (same sparsity pattern, zeros
    kept): no new equilibration, KKT ordering or symbolic factorization. The update keeps the
    equilibration of the QP the solver was built for, so a result depends on the QPs before it,
    but only on those of the same call: one object per ``min_curvature`` call, nothing kept
    between calls, so the same call is bit-identical whatever ran before. ``reuse=False``: a new
    solver per QP (the path before).

    ``guess``: an exact QP after an exact one is first tried as the equality QP of the last
    answer's active bounds (:meth:`_equality_guess`), kept when it satisfies the full QP's KKT
    conditions. Both options are off by default: neither paid on the 21 TUM tracks
    (docs/mincurv.md, ``benchmarks/mincurv_levers.py``).
    """

    def __init__(self, n: int, qp_max_iter: int, reuse: bool = False, guess: bool = False):
        self.n, self.qp_max_iter, self.reuse = n, qp_max_iter, reuse
        idx = np.arange(n)
        up = (idx + 1) % n
        a_, mx, my = 0, n, 2 * n  # column offsets of α, M^x, M^y
        rows, cols = _spline_pattern(n)
        self._a = _Assembler(np.concatenate([rows, idx + 2 * n, idx + 3 * n]),
                             np.concatenate([cols, a_ + idx, a_ + idx]), (4 * n, 3 * n))
        # residual i touches these six variables, in the order of _J_KEYS
        self._vars = np.stack([a_ + idx, a_ + up, mx + idx, mx + up, my + idx, my + up])
        pr, pc = [], []
        for k in range(6):
            for l in range(k, 6):
                r, c = self._vars[k], self._vars[l]
                pr.append(np.minimum(r, c))
                pc.append(np.maximum(r, c))
        self._p = _Assembler(np.concatenate(pr), np.concatenate(pc), (3 * n, 3 * n))
        self._held = None
        """(upper-bound rows, lower-bound rows, solver): the last solver built, for ``reuse``."""
        self.solves = 0
        """Clarabel solves so far (a screened QP may take more than one)."""
        self.builds = 0
        """Clarabel solvers built so far (the other solves went through ``update``)."""
        self.active = None
        """(upper, lower) bounds active in the last answer (masks): the next exact QP's guess."""
        self._active_exact = False
        self.guess = guess
        self.guesses = [0, 0]
        """``guess``: equality QPs solved, and QPs they solved."""
        self.timings_s = {"qp_assembly": 0.0, "clarabel_setup": 0.0, "clarabel_solve": 0.0}
        """Where a call's QP time goes, summed over its QPs: building P, q, A, b from the
        linearization; Clarabel's constructor (equilibration, KKT ordering and symbolic
        factorization) or its data update; its interior-point iterations."""

    def assemble(self, qd: _QpData) -> tuple[np.ndarray, np.ndarray, sp.csc_matrix]:
        """The QP's P data (upper triangle, in the held pattern's order), q and A (the 2N spline
        rows, then α ≤ ub and −α ≤ −lb) from the linearization."""
        n = self.n
        ones = np.ones(n)
        a_data = self._a.data(np.concatenate([*_spline_values(qd), ones, -ones]))
        # (e + Σ_k J_k z_k)² = ½ zᵀPz + qᵀz + eᵀe with P_kk = 2 J_k², P_kl = 2 J_k J_l (upper
        # triangle, pairs in _PAIRS order) and q_k = 2 J_k e; summed over the residual blocks
        # (same variables). One (6, N) array per block: the same products, in the same order, as
        # a loop over the 21 pairs, so the numbers are the same to the last bit.
        blocks = _stacked(qd.blocks)
        p_vals = sum((2.0 * jac[_PAIRS[0]] * jac[_PAIRS[1]]).ravel() for jac, _ in blocks)
        q_vals = sum(2.0 * jac * e for jac, e in blocks)
        q = np.bincount(self._vars.ravel(), weights=q_vals.ravel(), minlength=3 * n)
        q[:n] += qd.q_alpha
        return self._p.data(p_vals), q, self._a.with_data(a_data)

    def solve(self, qd: _QpData, screen: tuple[np.ndarray, float] | None = None, tol: float | None = None):
        """The QP's solution (α, M^x, M^y), Clarabel's status and its iterations (summed).

        ``screen`` = (α_ref, margin_m): give Clarabel only the bounds within margin_m of the line
        α_ref (the rest are far from active). A convex QP's optimum without some constraints that
        satisfies them all is the optimum with them, so the answer is checked against every
        dropped bound; those it crosses (and those within the margin of it) join, and the QP is
        solved again (at most :data:`SCREEN_ROUNDS` times, then with all bounds). With ``reuse``,
        bounds kept by the held solver stay in (more bounds than needed: the same optimum).
        """
        n = self.n
        t0 = time.perf_counter()
        p_data, q, a_mat = self.assemble(qd)
        b = np.concatenate([qd.rx, qd.ry, qd.ub, -qd.lb])
        self.timings_s["qp_assembly"] += time.perf_counter() - t0
        all_rows = np.ones(n, bool)
        if self.guess and tol is None and self.active is not None and self._active_exact:
            res = self._equality_guess(p_data, q, a_mat, b, qd)
            if res is not None:
                return res
        if screen is None:
            return self._clarabel(p_data, q, a_mat, b, all_rows, all_rows, tol)[:5]
        a_ref, margin = screen
        near_u, near_l = a_ref > qd.ub - margin, a_ref < qd.lb + margin
        iterations = 0
        for _ in range(SCREEN_ROUNDS):
            *sol, status, its, near_u, near_l = self._clarabel(p_data, q, a_mat, b, near_u, near_l, tol)
            iterations += its
            alpha = sol[0]
            crossed = (~near_u & (alpha > qd.ub)) | (~near_l & (alpha < qd.lb))
            if status not in _OK_STATUSES or not crossed.any():
                return (*sol, status, iterations)
            near_u |= alpha > qd.ub - margin
            near_l |= alpha < qd.lb + margin
        *sol, status, its, _, _ = self._clarabel(p_data, q, a_mat, b, all_rows, all_rows, tol)
        return (*sol, status, iterations + its)

    def _clarabel(self, p_data, q, a_mat: sp.csc_matrix, b, near_u, near_l, tol=None):
        """Solve with the spline rows and the bound rows where ``near_u`` / ``near_l``; returns
        the solution, status, iterations and the bound rows Clarabel got (with ``reuse``: the held
        solver's, when they include the requested ones)."""
        n = self.n
        t1 = time.perf_counter()
        settings = _settings(self.qp_max_iter, tol)
        held = self._held
        if self.reuse and held is not None and self._fits(held, near_u, near_l):
            near_u, near_l, solver = held
            rows = self._rows(near_u, near_l)
            sub = _row_subset(a_mat, rows)
            solver.update(P=p_data, q=q, A=sub.data, b=b[rows], settings=settings)
        else:
            rows = self._rows(near_u, near_l)
            sub = _row_subset(a_mat, rows)
            cones = [clarabel.ZeroConeT(2 * n), clarabel.NonnegativeConeT(len(rows) - 2 * n)]
            solver = clarabel.DefaultSolver(self._p.with_data(p_data), q, sub, b[rows], cones, settings)
            self.builds += 1
            self._held = (near_u.copy(), near_l.copy(), solver) if self.reuse else None
        sol, status = self._solve(solver, t1)
        x = np.asarray(sol.x)
        # active bounds of the answer: slack below multiplier (interior-point identification)
        sl, zl = np.asarray(sol.s)[2 * n:], np.asarray(sol.z)[2 * n:]
        act = sl < zl
        nu = int(near_u.sum())
        au, al = np.zeros(n, bool), np.zeros(n, bool)
        au[np.flatnonzero(near_u)[act[:nu]]] = True
        al[np.flatnonzero(near_l)[act[nu:]]] = True
        self.active, self._active_exact = (au, al), tol is None
        return x[:n], x[n: 2 * n], x[2 * n:], status, int(sol.iterations), near_u.copy(), near_l.copy()

    def _equality_guess(self, p_data, q, a_mat, b, qd):
        """The QP's optimum from the last answer's active bounds held as equalities, or None.

        An equality-constrained QP takes Clarabel 2–3 iterations instead of ~15 with the
        inequalities. Its answer is the optimum of the QP with all bounds when it satisfies that
        QP's KKT conditions: every other bound holds and the equalities' multipliers have an
        inequality's sign (z ≥ 0). When it does not, bounds it crosses join and those with z < 0
        leave (a primal–dual active-set step), at most :data:`GUESS_ROUNDS` times; if it is still
        not the optimum (or far off), None: the QP is solved with its inequalities as usual.
        """
        n = self.n
        au, al = (m.copy() for m in self.active)
        for _ in range(GUESS_ROUNDS):
            t1 = time.perf_counter()
            rows = self._rows(au, al)
            solver = clarabel.DefaultSolver(self._p.with_data(p_data), q, _row_subset(a_mat, rows), b[rows],
                                            [clarabel.ZeroConeT(len(rows))], _settings(self.qp_max_iter))
            self.builds += 1
            sol, status = self._solve(solver, t1)
            self.guesses[0] += 1
            if status not in _OK_STATUSES:
                return None
            x = np.asarray(sol.x)
            alpha, z = x[:n], np.asarray(sol.z)[2 * n:]
            zu, zl = np.zeros(n), np.zeros(n)
            nu = int(au.sum())
            zu[au], zl[al] = z[:nu], z[nu:]
            over_u, over_l = ~au & (alpha > qd.ub + GUESS_TOL_M), ~al & (alpha < qd.lb - GUESS_TOL_M)
            neg_u, neg_l = au & (zu < -GUESS_TOL_Z), al & (zl < -GUESS_TOL_Z)
            far = max(float(np.max(alpha - qd.ub)), float(np.max(qd.lb - alpha)))
            if not (over_u.any() or over_l.any() or neg_u.any() or neg_l.any()):
                self.guesses[1] += 1
                self.active = (au, al)
                return alpha, x[n: 2 * n], x[2 * n:], status, int(sol.iterations)
            if far > GUESS_FAR_M or int(over_u.sum() + over_l.sum()) > GUESS_MAX_JOIN:
                return None
            if over_u.any() or over_l.any():  # first feasibility: the crossed bounds join
                au, al = au | over_u, al | over_l
            else:  # then optimality: bounds pulling the wrong way leave
                au, al = au & ~neg_u, al & ~neg_l
        return None

    def _solve(self, solver, t_setup: float):
        """Clarabel's solution and status; the time since ``t_setup`` counts as its set-up."""
        t_solve = time.perf_counter()
        sol = solver.solve()
        self.solves += 1
        self.timings_s["clarabel_setup"] += t_solve - t_setup
        self.timings_s["clarabel_solve"] += time.perf_counter() - t_solve
        return sol, str(sol.status).split(".")[-1]

    def _fits(self, held, near_u, near_l) -> bool:
        """Whether the held solver's bound rows include the requested ones and are not many more
        (:data:`REUSE_ROWS_RATIO`: each extra bound row costs interior-point work)."""
        if (near_u & ~held[0]).any() or (near_l & ~held[1]).any():
            return False
        extra = int(held[0].sum() + held[1].sum()) - int(near_u.sum() + near_l.sum())
        return extra <= REUSE_ROWS_RATIO * self.n

    def _rows(self, near_u, near_l) -> np.ndarray:
        """A's rows: the 2N spline rows, then the upper and lower bound rows kept."""
        n = self.n
        return np.concatenate([np.arange(2 * n), 2 * n + np.flatnonzero(near_u), 3 * n + np.flatnonzero(near_l)])


class _PiqpQP(_ClarabelQP):
    """The same QP through PIQP (a proximal interior-point method), falling back to Clarabel.

    PIQP takes the bounds on α as variable bounds (x_l ≤ z ≤ x_u), which enter its KKT system as
    a diagonal: the system is the 5N of P and the 2N spline rows instead of Clarabel's 7N, and an
    iteration costs about a third of Clarabel's (docs/mincurv.md). Nothing is screened. Its cost
    is scaled by :data:`PIQP_COST_SCALE` (the QP's own scale, ∫κ²ds ~ 0.1, leaves PIQP's dual
    residual stalling). A QP PIQP does not solve within :data:`PIQP_MAX_ITER` (or ``qp_max_iter``)
    iterations is solved by Clarabel, as the ``clarabel`` backend would solve it (``fallbacks``
    counts them). A new PIQP solver per QP, nothing kept: the same call gives bit-identical
    results whatever ran before.
    """

    def __init__(self, n: int, qp_max_iter: int):
        super().__init__(n, qp_max_iter)
        self._eq = _Assembler(*_spline_pattern(n), (2 * n, 3 * n))
        self.fallbacks = 0
        """QPs that PIQP did not solve (Clarabel solved them)."""
        self.timings_s.update({"piqp_setup": 0.0, "piqp_solve": 0.0})

    def solve(self, qd: _QpData, screen: tuple[np.ndarray, float] | None = None, tol: float | None = None):
        """The QP's solution (α, M^x, M^y), status and PIQP's iterations; ``tol`` (if given) is
        its tolerance instead of 1e-8 (absolute and relative, primal, dual and gap). ``screen`` is
        for Clarabel, where it solves a QP that PIQP did not (:meth:`_ClarabelQP.solve`)."""
        n = self.n
        t0 = time.perf_counter()
        p_data, q, _ = self.assemble(qd)
        a_eq = self._eq.with_data(self._eq.data(np.concatenate(_spline_values(qd))))
        x_l, x_u = np.full(3 * n, -np.inf), np.full(3 * n, np.inf)
        x_l[:n], x_u[:n] = qd.lb, qd.ub
        t1 = time.perf_counter()
        self.timings_s["qp_assembly"] += t1 - t0
        solver = piqp.SparseSolver()
        settings = solver.settings
        settings.max_iter = min(PIQP_MAX_ITER, self.qp_max_iter)
        settings.reg_lower_limit = PIQP_REG_LOWER_LIMIT
        eps = tol or PIQP_TOL
        settings.eps_abs = settings.eps_rel = settings.eps_duality_gap_abs = settings.eps_duality_gap_rel = eps
        solver.setup(self._p.with_data(p_data * PIQP_COST_SCALE), q * PIQP_COST_SCALE, a_eq,
                     np.concatenate([qd.rx, qd.ry]), x_l=x_l, x_u=x_u)
        t2 = time.perf_counter()
        status = solver.solve()
        self.solves += 1
        self.builds += 1
        self.timings_s["piqp_setup"] += t2 - t1
        self.timings_s["piqp_solve"] += time.perf_counter() - t2
        iterations = int(solver.result.info.iter)
        if status != piqp.PIQP_SOLVED:
            self.fallbacks += 1
            *sol, status, its = super().solve(qd, screen, tol)
            return (*sol, status, iterations + its)
        x = np.asarray(solver.result.x)
        return x[:n], x[n: 2 * n], x[2 * n:], "Solved", iterations


PIQP_COST_SCALE = 1e5
"""PIQP's cost is the QP's × this (docs/mincurv.md: 1e2 … 1e5 tried on the 21 TUM tracks' QPs)."""
PIQP_REG_LOWER_LIMIT = 1e-9
"""The floor of PIQP's proximal regularization (its default, 1e-10, let the dual residual stall on
the last QPs of some tracks: docs/mincurv.md)."""
PIQP_TOL = 1e-8
"""PIQP's absolute and relative tolerances of an exact QP (Clarabel's: 1e-8)."""
PIQP_MAX_ITER = 40
"""PIQP's iterations per QP before Clarabel solves it (a solved QP takes 13–26)."""


def _row_subset(a_mat: sp.csc_matrix, rows: np.ndarray) -> sp.csc_matrix:
    """A's rows ``rows`` (sorted) as CSC, its stored zeros kept: the same pattern for the same rows."""
    if len(rows) == a_mat.shape[0]:
        return a_mat
    return a_mat.tocsr()[rows].tocsc()


SCREEN_ROUNDS = 3
"""Screened solves of one QP before it is solved with all bounds (docs/mincurv.md)."""
REUSE_ROWS_RATIO = 0.3
"""``reuse``: the held solver serves a QP whose bounds it includes with at most this × N more
bound rows (extra rows cost interior-point iterations; docs/mincurv.md)."""
GUESS_TOL_Z, GUESS_TOL_M = 1e-9, 1e-9
"""``active_guess``: the sign (multipliers ≥ −GUESS_TOL_Z) and bound (±GUESS_TOL_M m) checks."""
GUESS_ROUNDS, GUESS_FAR_M, GUESS_MAX_JOIN = 2, 0.1, 8
"""``active_guess``: equality QPs per QP at most; give up when the answer crosses a bound by more
than GUESS_FAR_M m or more than GUESS_MAX_JOIN bounds would join."""


_J_KEYS = ("a0", "a1", "x0", "x1", "y0", "y1")
_PAIRS = tuple(np.array(ix) for ix in zip(*[(k, l) for k in range(6) for l in range(k, 6)]))
"""The 21 (k, l), k ≤ l, of the upper triangle of a residual's 6×6 block of P, as two index arrays."""


def _stacked(blocks):
    """The residual blocks with J's six coefficient vectors as one (6, N) array, in _J_KEYS order."""
    return [(np.stack([jac[k] for k in _J_KEYS]), e) for jac, e in blocks]


CLARABEL_SETTINGS = {
    "verbose": False,
    "presolve_enable": False,  # these two allow in-place data updates
    "input_sparse_dropzeros": False,
    # Without iterative refinement a QP takes half the time at the 2 m step and Σκ² changes by
    # ~1e-9 relative (docs/mincurv.md); termination still checks the true residuals.
    "iterative_refinement_enable": False,
}


def _settings(max_iter: int, tol: float | None = None) -> clarabel.DefaultSettings:
    """Clarabel's settings; ``tol`` (if given) replaces its gap and feasibility tolerances (1e-8)."""
    settings = clarabel.DefaultSettings()
    settings.max_iter = max_iter
    for key, value in CLARABEL_SETTINGS.items():
        setattr(settings, key, value)
    if tol is not None:
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    return settings


class _CvxpyQP:
    """The same QP in cvxpy with Parameters (DPP): compiled once per N, then re-solved.

    ``warm_start=False``: cvxpy would otherwise reuse its Clarabel solver through ``update``.
    """

    def __init__(self, n: int, qp_max_iter: int):
        import cvxpy as cp

        self.n, self.qp_max_iter = n, qp_max_iter
        idx = np.arange(n)
        ones = np.ones(n)
        s_lo = sp.csr_matrix((ones, (idx, (idx - 1) % n)), shape=(n, n))  # (S_lo v)_i = v_{i-1}
        s_up = sp.csr_matrix((ones, (idx, (idx + 1) % n)), shape=(n, n))
        names = ("t_lo", "t_di", "t_up", "gx0", "gx1", "gx2", "gy0", "gy1", "gy2", "rx", "ry",
                 "lb", "ub", "q_alpha") + tuple(f"{b}{k}" for b in "jm" for k in _J_KEYS) + ("ej", "em")
        par = {k: cp.Parameter(n, name=k) for k in names}
        alpha, mx, my = cp.Variable(n), cp.Variable(n), cp.Variable(n)

        def tri(c0, c1, c2, v):
            return cp.multiply(c0, s_lo @ v) + cp.multiply(c1, v) + cp.multiply(c2, s_up @ v)

        t = (par["t_lo"], par["t_di"], par["t_up"])
        cons = [
            tri(*t, mx) + tri(par["gx0"], par["gx1"], par["gx2"], alpha) == par["rx"],
            tri(*t, my) + tri(par["gy0"], par["gy1"], par["gy2"], alpha) == par["ry"],
            alpha <= par["ub"], alpha >= par["lb"],
        ]
        cost = par["q_alpha"] @ alpha
        for b in "jm":  # knots, midpoints
            kappa = par[f"e{b}"]
            for key, var in (("a", alpha), ("x", mx), ("y", my)):
                kappa = kappa + cp.multiply(par[f"{b}{key}0"], var) + cp.multiply(par[f"{b}{key}1"], s_up @ var)
            cost = cost + cp.sum_squares(kappa)
        self.problem = cp.Problem(cp.Minimize(cost), cons)
        if not self.problem.is_dpp():
            raise AssertionError("the cvxpy minimum-curvature QP is not DPP")
        self.par, self.alpha, self.mx, self.my = par, alpha, mx, my

    def solve(self, qd: _QpData):
        import cvxpy as cp

        vals = {"t_lo": qd.t_lo, "t_di": qd.t_di, "t_up": qd.t_up, "rx": qd.rx, "ry": qd.ry,
                "lb": qd.lb, "ub": qd.ub, "q_alpha": qd.q_alpha}
        blocks = list(qd.blocks) + [({k: np.zeros(self.n) for k in _J_KEYS}, np.zeros(self.n))] * (2 - len(qd.blocks))
        for b, (j, e) in zip("jm", blocks):
            vals[f"e{b}"] = e
            vals.update({f"{b}{k}": j[k] for k in _J_KEYS})
        vals.update({f"gx{k}": qd.gx[k] for k in range(3)})
        vals.update({f"gy{k}": qd.gy[k] for k in range(3)})
        for k, v in vals.items():
            self.par[k].value = v
        try:
            self.problem.solve(solver=cp.CLARABEL, warm_start=False, max_iter=self.qp_max_iter,
                               **{k: v for k, v in CLARABEL_SETTINGS.items() if k != "verbose"})
        except cp.SolverError as exc:
            return None, None, None, f"SolverError: {exc}", 0
        stats = self.problem.solver_stats
        # cvxpy keeps only its own mapping of Clarabel's status (Solved → optimal, ...)
        status = _CVXPY_STATUS.get(self.problem.status, f"cvxpy:{self.problem.status}")
        if self.alpha.value is None:
            return None, None, None, status, int(stats.num_iters or 0)
        return self.alpha.value, self.mx.value, self.my.value, status, int(stats.num_iters or 0)


_CACHE: OrderedDict[tuple[str, int, int], object] = OrderedDict()
_CACHE_SIZE = 8


def _qp_for(backend: str, n: int, qp_max_iter: int, reuse: bool = False, guess: bool = False):
    """The QP for (backend, N). Clarabel: built per call (keeping its sparsity pattern between
    calls saved 3 %, within the noise; a solver reused through ``update`` lives within one call
    only, ``reuse``, and saved nothing: docs/mincurv.md). cvxpy: the compiled DPP problem is
    kept per N (structure only, no solver state), since compiling costs more than a solve."""
    if backend == "clarabel":
        return _ClarabelQP(n, qp_max_iter, reuse, guess)
    if backend == "piqp":  # reuse and guess are Clarabel's (min_curvature refuses them here)
        return _PiqpQP(n, qp_max_iter)
    key = (backend, n, qp_max_iter)
    qp = _CACHE.get(key)
    if qp is None:
        qp = _CvxpyQP(n, qp_max_iter)
        _CACHE[key] = qp
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return qp
