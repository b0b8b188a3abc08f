"""Minimum-curvature raceline (Heilmeier et al. 2020) as a sparse QP, solved with Clarabel.

The variables are lateral offsets α_i (m) of the track's grid points along the track's normals
n_i, so the line's points are P_i = c_i + α_i·n_i and its offset d(s) on the track grid is α.
The path through the points is the closed cubic spline with knot spacing h_i = |P_{i+1} − P_i|.
Per coordinate, its second derivatives M at the knots solve the cyclic tridiagonal system

    T M = D P,   T = tridiag(h_{i−1}/6, (h_{i−1} + h_i)/3, h_i/6),
                 D = tridiag(1/h_{i−1}, −1/h_{i−1} − 1/h_i, 1/h_i)    (both with periodic corners)

and the curvature at knot i is κ_i = (x'_i·M^y_i − y'_i·M^x_i) / |p'_i|³. The linearization
freezes the knots h and the first derivatives p' at the current line, so κ = q_x∘M^x + q_y∘M^y
is linear in M, and M is linear in α. Instead of inverting T (a dense N×N matrix), the QP keeps
M^x, M^y as variables and T M − D N α = D c as sparse equality constraints:

    min  Σ w_i κ_i²   over z = (α, M^x, M^y)   (w_i = 1, or the segment length if weighted)
    s.t. T M^x − D diag(n_x) α = D c_x,   T M^y − D diag(n_y) α = D c_y,   lb ≤ α ≤ ub

with lb = −w_right + w_veh/2 + margin and ub = w_left − w_veh/2 − margin, tightened where the
reference line bends sharply so that 1 − α·κ_ref ≥ ρ (:func:`frame_bounds`). The KKT matrix is
banded apart from the periodic corners, so one interior-point iteration costs O(N).

The iterative variant (IQP) re-linearizes at the new line (new chord knots and first
derivatives) until the largest change of the line's curvature between two iterations falls
below a tolerance, or an iteration cap is reached. The problem's sparsity pattern depends only
on N, so one Clarabel solver per N is kept and only its numbers are updated: between IQP
iterations and between tracks with the same number of points. A cvxpy formulation of the same
QP (parameters, DPP: compiled once per N) is available as ``backend="cvxpy"``.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.sparse as sp
from scipy.interpolate import CubicSpline

from racebench.errors import InputError, RacebenchError
from racebench.track import Track

BACKENDS = ("clarabel", "cvxpy")
DEFAULT_MAX_ITERATIONS = 20
DEFAULT_TOL_RADPM = 1e-3
DEFAULT_QP_MAX_ITER = 200  # Clarabel's own default
DEFAULT_MIN_SPACING_RATIO = 0.5
"""1 − α·κ_ref ≥ this: without it the IQP oscillates or diverges on TUM tracks whose reference
line bends tighter than the half-width (Norisring: see docs/mincurv.md)."""
_OK_STATUSES = {"Solved", "AlmostSolved"}
_CVXPY_STATUS = {"optimal": "Solved", "optimal_inaccurate": "AlmostSolved"}


class QpFailure(RacebenchError):
    """Clarabel did not solve a minimum-curvature QP; ``status`` is Clarabel's own status."""

    def __init__(self, message: str, status: str):
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class Linearization:
    """The closed chord-length cubic spline through a line's points, at its knots."""

    h_m: np.ndarray
    """Knot spacing: chord from point i to i+1 (closing chord last)."""
    kappa_radpm: np.ndarray
    """Curvature of the spline at the knots."""
    qx: np.ndarray
    """∂κ/∂M^x with the first derivatives frozen: −y'/|p'|³."""
    qy: np.ndarray
    """∂κ/∂M^y with the first derivatives frozen: x'/|p'|³."""


@dataclass
class MinCurvResult:
    """The minimum-curvature line as offsets on the track grid, and how the solve went."""

    d_m: np.ndarray
    kappa_radpm: np.ndarray
    """Curvature of the line (closed chord-length spline through its points)."""
    objective: float
    """Σ w_i κ_i² of the final line (rad²/m² or rad²/m when weighted)."""
    iterations: int
    """Outer (IQP) iterations, i.e. QPs solved."""
    converged: bool
    solver_status: str
    """Clarabel's status of the last QP."""
    lower_m: np.ndarray
    upper_m: np.ndarray
    timings_s: dict[str, float] = field(default_factory=dict)
    history: list[dict[str, float]] = field(default_factory=list)


# ---------------------------------------------------------------------- geometry
def closed_spline(points_xy: np.ndarray) -> tuple[CubicSpline, np.ndarray]:
    """Periodic cubic spline through closed points (N, 2) with chord-length knots; and the knots."""
    chords = np.linalg.norm(np.roll(points_xy, -1, axis=0) - points_xy, axis=1)
    if np.any(chords <= 1e-9):
        raise InputError("two consecutive line points coincide: the spline has no tangent there")
    knots = np.concatenate([[0.0], np.cumsum(chords)])
    closed = np.vstack([points_xy, points_xy[:1]])
    return CubicSpline(knots, closed, bc_type="periodic"), knots


def linearize(points_xy: np.ndarray) -> Linearization:
    """Curvature and its frozen-tangent derivatives at the knots of the closed spline."""
    spline, knots = closed_spline(points_xy)
    t = knots[:-1]
    d1, d2 = spline(t, 1), spline(t, 2)
    speed3 = np.hypot(d1[:, 0], d1[:, 1]) ** 3
    qx, qy = -d1[:, 1] / speed3, d1[:, 0] / speed3
    kappa = qx * d2[:, 0] + qy * d2[:, 1]
    return Linearization(h_m=np.diff(knots), kappa_radpm=kappa, qx=qx, qy=qy)


def line_curvature(track: Track, d_m) -> np.ndarray:
    """Curvature of the line d(s) on ``track``'s grid (closed chord-length spline), rad/m."""
    return linearize(_points(track, np.asarray(d_m, float))).kappa_radpm


def curvature_cost(kappa_radpm, h_m=None) -> float:
    """Σ κ_i², or Σ κ_i²·w_i with w_i the mean of the two segments at point i when h is given."""
    k2 = np.asarray(kappa_radpm) ** 2
    return float(np.sum(k2 if h_m is None else k2 * _weights(np.asarray(h_m))))


def spline_system(h_m: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """The cyclic tridiagonal matrices T, D of the closed cubic spline: T M = D y."""
    n = len(h_m)
    h_prev = np.roll(h_m, 1)
    idx = np.arange(n)
    rows = np.concatenate([idx, idx, idx])
    cols = np.concatenate([(idx - 1) % n, idx, (idx + 1) % n])
    t_data = np.concatenate([h_prev / 6.0, (h_prev + h_m) / 3.0, h_m / 6.0])
    d_data = np.concatenate([1.0 / h_prev, -1.0 / h_prev - 1.0 / h_m, 1.0 / h_m])
    return (sp.csc_matrix((t_data, (rows, cols)), shape=(n, n)),
            sp.csc_matrix((d_data, (rows, cols)), shape=(n, n)))


def offset_bounds(track: Track, width_m: float, margin_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """lb, ub of α: the vehicle's centre stays width/2 + margin inside both borders.

    Raises :class:`InputError` naming the track and the first s where lb > ub.
    """
    if not np.isfinite(width_m) or width_m < 0:
        raise InputError(f"track {track.name}: vehicle width must be ≥ 0 m (got {width_m})")
    if not np.isfinite(margin_m) or margin_m < 0:
        raise InputError(f"track {track.name}: margin_m must be ≥ 0 m (got {margin_m})")
    track.check_fits(width_m, margin_m)
    half = 0.5 * width_m + margin_m
    return -track.w_right_m + half, track.w_left_m - half


def frame_bounds(track: Track, lb, ub, min_spacing_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """lb, ub tightened so that 1 − α·κ_ref ≥ ρ: the line never reaches the reference line's
    centre of curvature, where neighbouring normals cross and d(s) cannot describe a line.

    The line's point spacing is (1 − α·κ_ref) times the reference's, so ρ is the smallest
    spacing ratio allowed. Raises :class:`InputError` naming the track and the first s where
    the tightened bounds leave no room.
    """
    rho = float(min_spacing_ratio)
    if not (0.0 <= rho < 1.0):
        raise InputError(f"track {track.name}: min_spacing_ratio must be in [0, 1) (got {rho})")
    k = track.kappa_radpm
    with np.errstate(divide="ignore"):
        reach = (1.0 - rho) / np.abs(k)  # distance to the centre of curvature, scaled
    ub = np.where(k > 0, np.minimum(ub, reach), ub)
    lb = np.where(k < 0, np.maximum(lb, -reach), lb)
    bad = np.flatnonzero(lb > ub)
    if len(bad):
        i = bad[0]
        raise InputError(
            f"track {track.name}: at s = {track.s_m[i]:.1f} m the reference line's curvature "
            f"radius ({1 / abs(k[i]):.2f} m) leaves no room between the limits for a line "
            f"(min_spacing_ratio {rho})")
    return lb, ub


def _points(track: Track, d_m: np.ndarray) -> np.ndarray:
    nrm = track.normal
    return np.column_stack([track.x_m, track.y_m]) + d_m[:, None] * nrm


def _weights(h_m: np.ndarray) -> np.ndarray:
    return 0.5 * (h_m + np.roll(h_m, 1))


# ---------------------------------------------------------------------- QP data
@dataclass(frozen=True)
class _QpData:
    """The numbers of one linearized QP, as per-point vectors (length N)."""

    t_lo: np.ndarray  # T's band: coefficients of M_{i-1}, M_i, M_{i+1} in row i
    t_di: np.ndarray
    t_up: np.ndarray
    ax: tuple[np.ndarray, np.ndarray, np.ndarray]  # (D diag(n_x))'s band, same layout
    ay: tuple[np.ndarray, np.ndarray, np.ndarray]
    rx: np.ndarray  # D c_x
    ry: np.ndarray
    px: np.ndarray  # sqrt(w)·q_x: the objective is Σ (px·M^x + py·M^y)²
    py: np.ndarray
    lb: np.ndarray
    ub: np.ndarray


def _qp_data(track: Track, lin: Linearization, lb, ub, weighted: bool) -> _QpData:
    h = lin.h_m
    h_prev = np.roll(h, 1)
    g, e = 1.0 / h_prev, 1.0 / h
    f = -(g + e)
    nrm = track.normal

    def band(v):
        return g * np.roll(v, 1), f * v, e * np.roll(v, -1)

    sw = np.sqrt(_weights(h)) if weighted else np.ones_like(h)
    return _QpData(
        t_lo=h_prev / 6.0, t_di=(h_prev + h) / 3.0, t_up=h / 6.0, ax=band(nrm[:, 0]),
        ay=band(nrm[:, 1]), rx=sum(band(track.x_m)), ry=sum(band(track.y_m)),
        px=sw * lin.qx, py=sw * lin.qy, lb=lb, ub=ub,
    )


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


class _ClarabelQP:
    """Clarabel's own API on sparse matrices; one solver per N, updated in place.

    z = (α, M^x, M^y); min ½ zᵀPz with P's upper triangle 2·(px², px·py, py²) on (M^x_i, M^y_i);
    A's rows: x-equalities, y-equalities (zero cone), α ≤ ub, −α ≤ −lb (nonnegative cone).
    """

    def __init__(self, n: int, qp_max_iter: int):
        self.n, self.qp_max_iter = n, qp_max_iter
        idx = np.arange(n)
        lo, up = (idx - 1) % n, (idx + 1) % n
        a_, mx, my = 0, n, 2 * n  # column offsets of α, M^x, M^y
        rows = np.concatenate([np.tile(idx, 6), np.tile(idx + n, 6), idx + 2 * n, idx + 3 * n])
        cols = np.concatenate([
            a_ + lo, a_ + idx, a_ + up, mx + lo, mx + idx, mx + up,
            a_ + lo, a_ + idx, a_ + up, my + lo, my + idx, my + up,
            a_ + idx, a_ + idx])
        self._a = _Assembler(rows, cols, (4 * n, 3 * n))
        self._p = _Assembler(np.concatenate([mx + idx, mx + idx, my + idx]),
                             np.concatenate([mx + idx, my + idx, my + idx]), (3 * n, 3 * n))
        self.cones = [clarabel.ZeroConeT(2 * n), clarabel.NonnegativeConeT(2 * n)]
        self.q = np.zeros(3 * n)
        self.solver = None

    def solve(self, qd: _QpData):
        ones = np.ones(self.n)
        a_data = self._a.data(np.concatenate([
            -qd.ax[0], -qd.ax[1], -qd.ax[2], qd.t_lo, qd.t_di, qd.t_up,
            -qd.ay[0], -qd.ay[1], -qd.ay[2], qd.t_lo, qd.t_di, qd.t_up, ones, -ones]))
        p_data = self._p.data(2.0 * np.concatenate([qd.px * qd.px, qd.px * qd.py, qd.py * qd.py]))
        b = np.concatenate([qd.rx, qd.ry, qd.ub, -qd.lb])
        if self.solver is None:
            p, a = self._p.with_data(p_data), self._a.with_data(a_data)
            self.solver = clarabel.DefaultSolver(p, self.q, a, b, self.cones, _settings(self.qp_max_iter))
        else:
            self.solver.update(P=p_data, A=a_data, b=b)
        sol = self.solver.solve()
        status = str(sol.status).split(".")[-1]
        x = np.asarray(sol.x)
        return x[: self.n], x[self.n: 2 * self.n], x[2 * self.n:], status, int(sol.iterations)


CLARABEL_SETTINGS = {
    "verbose": False,
    "presolve_enable": False,  # these two allow in-place data updates
    "input_sparse_dropzeros": False,
    # Without iterative refinement a QP takes half the time at the 2 m step and Σκ² changes by
    # ~1e-9 relative (docs/mincurv.md); termination still checks the true residuals.
    "iterative_refinement_enable": False,
}


def _settings(max_iter: int) -> clarabel.DefaultSettings:
    settings = clarabel.DefaultSettings()
    settings.max_iter = max_iter
    for key, value in CLARABEL_SETTINGS.items():
        setattr(settings, key, value)
    return settings


class _CvxpyQP:
    """The same QP in cvxpy with Parameters (DPP): compiled once per N, then re-solved."""

    def __init__(self, n: int, qp_max_iter: int):
        import cvxpy as cp

        self.n, self.qp_max_iter = n, qp_max_iter
        idx = np.arange(n)
        ones = np.ones(n)
        s_lo = sp.csr_matrix((ones, (idx, (idx - 1) % n)), shape=(n, n))  # (S_lo v)_i = v_{i-1}
        s_up = sp.csr_matrix((ones, (idx, (idx + 1) % n)), shape=(n, n))
        names = ("t_lo", "t_di", "t_up", "ax0", "ax1", "ax2", "ay0", "ay1", "ay2", "rx", "ry",
                 "px", "py", "lb", "ub")
        par = {k: cp.Parameter(n, name=k) for k in names}
        alpha, mx, my = cp.Variable(n), cp.Variable(n), cp.Variable(n)

        def tri(c0, c1, c2, v):
            return cp.multiply(c0, s_lo @ v) + cp.multiply(c1, v) + cp.multiply(c2, s_up @ v)

        t = (par["t_lo"], par["t_di"], par["t_up"])
        cons = [
            tri(*t, mx) - tri(par["ax0"], par["ax1"], par["ax2"], alpha) == par["rx"],
            tri(*t, my) - tri(par["ay0"], par["ay1"], par["ay2"], alpha) == par["ry"],
            alpha <= par["ub"], alpha >= par["lb"],
        ]
        kappa = cp.multiply(par["px"], mx) + cp.multiply(par["py"], my)
        self.problem = cp.Problem(cp.Minimize(cp.sum_squares(kappa)), cons)
        if not self.problem.is_dpp():
            raise AssertionError("the cvxpy minimum-curvature QP is not DPP")
        self.par, self.alpha, self.mx, self.my = par, alpha, mx, my

    def solve(self, qd: _QpData):
        import cvxpy as cp

        vals = {"t_lo": qd.t_lo, "t_di": qd.t_di, "t_up": qd.t_up, "rx": qd.rx, "ry": qd.ry,
                "px": qd.px, "py": qd.py, "lb": qd.lb, "ub": qd.ub}
        vals.update({f"ax{k}": qd.ax[k] for k in range(3)})
        vals.update({f"ay{k}": qd.ay[k] for k in range(3)})
        for k, v in vals.items():
            self.par[k].value = v
        try:
            self.problem.solve(solver=cp.CLARABEL, max_iter=self.qp_max_iter,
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


def _qp_for(backend: str, n: int, qp_max_iter: int):
    """The cached QP object for (backend, N): built once, reused across iterations and tracks."""
    key = (backend, n, qp_max_iter)
    qp = _CACHE.get(key)
    if qp is None:
        qp = (_ClarabelQP if backend == "clarabel" else _CvxpyQP)(n, qp_max_iter)
        _CACHE[key] = qp
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return qp


# ---------------------------------------------------------------------- the solve
def min_curvature(
    track: Track,
    width_m: float,
    *,
    margin_m: float = 0.0,
    weighted: bool = False,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    tol_radpm: float = DEFAULT_TOL_RADPM,
    backend: str = "clarabel",
    bounds_m: tuple[np.ndarray, np.ndarray] | None = None,
    qp_max_iter: int = DEFAULT_QP_MAX_ITER,
    min_spacing_ratio: float = DEFAULT_MIN_SPACING_RATIO,
) -> MinCurvResult:
    """The minimum-curvature line on ``track`` for a vehicle ``width_m`` wide.

    ``max_iterations`` = 1 solves the single QP linearized at the reference line; more
    re-linearize (IQP) until max |κ_k − κ_{k−1}| < ``tol_radpm``. Raises :class:`InputError` for
    infeasible bounds or bad options, :class:`QpFailure` when Clarabel does not solve a QP.
    ``bounds_m`` = (lb, ub) replaces the bounds from ``width_m``/``margin_m`` (used to compare
    with another line inside that line's own limits); ``qp_max_iter`` is Clarabel's
    iteration limit per QP; ``min_spacing_ratio``: see :func:`frame_bounds`.
    """
    if backend not in BACKENDS:
        raise InputError(f"unknown minimum-curvature backend '{backend}' (known: {', '.join(BACKENDS)})")
    if int(max_iterations) < 1:
        raise InputError(f"max_iterations must be ≥ 1 (got {max_iterations})")
    if not (np.isfinite(tol_radpm) and tol_radpm > 0):
        raise InputError(f"tol_radpm must be > 0 (got {tol_radpm})")
    if int(qp_max_iter) < 1:
        raise InputError(f"qp_max_iter must be ≥ 1 (got {qp_max_iter})")
    t_start = time.perf_counter()
    if bounds_m is None:
        lb, ub = offset_bounds(track, width_m, margin_m)
    else:
        lb, ub = (np.broadcast_to(np.asarray(b, float), track.s_m.shape) for b in bounds_m)
        bad = np.flatnonzero(~(lb <= ub))  # also catches NaN
        if len(bad):
            raise InputError(f"track {track.name}: lower bound above upper bound at s = {track.s_m[bad[0]]:.1f} m")
    lb, ub = frame_bounds(track, lb, ub, min_spacing_ratio)
    n = track.n_points
    alpha = np.zeros(n)
    lin = linearize(_points(track, alpha))
    t0 = time.perf_counter()
    qp = _qp_for(backend, n, int(qp_max_iter))
    timings = {"setup": time.perf_counter() - t0, "linearize": 0.0, "qp": 0.0}
    history: list[dict[str, float]] = [
        {"iter": 0, "objective": curvature_cost(lin.kappa_radpm, lin.h_m if weighted else None),
         "dkappa_max_radpm": float("nan"), "lin_error_radpm": float("nan"), "qp_s": 0.0,
         "qp_iterations": 0}
    ]
    converged, status, k = False, "", 0
    for k in range(1, int(max_iterations) + 1):
        t0 = time.perf_counter()
        qd = _qp_data(track, lin, lb, ub, weighted)
        timings["linearize"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        a_new, mx, my, status, qp_iters = qp.solve(qd)
        dt = time.perf_counter() - t0
        timings["qp"] += dt
        if status not in _OK_STATUSES or a_new is None:
            raise QpFailure(
                f"track {track.name}: Clarabel did not solve the minimum-curvature QP of IQP "
                f"iteration {k} (status {status})", status)
        a_new = np.clip(a_new, lb, ub)
        t0 = time.perf_counter()
        lin_new = linearize(_points(track, a_new))
        timings["linearize"] += time.perf_counter() - t0
        kappa_pred = lin.qx * mx + lin.qy * my
        dkappa = float(np.max(np.abs(lin_new.kappa_radpm - lin.kappa_radpm)))
        history.append({
            "iter": k, "objective": curvature_cost(lin_new.kappa_radpm, lin_new.h_m if weighted else None),
            "dkappa_max_radpm": dkappa,
            "lin_error_radpm": float(np.max(np.abs(kappa_pred - lin_new.kappa_radpm))),
            "qp_s": dt, "qp_iterations": qp_iters,
        })
        alpha, lin = a_new, lin_new
        if dkappa < tol_radpm:
            converged = True
            break
    timings["total"] = time.perf_counter() - t_start
    return MinCurvResult(
        d_m=alpha, kappa_radpm=lin.kappa_radpm, objective=history[-1]["objective"], iterations=k,
        converged=converged, solver_status=status, lower_m=lb, upper_m=ub, timings_s=timings,
        history=history,
    )


# ---------------------------------------------------------------------------- options
from racebench.options import Option  # noqa: E402  (kept beside the options it describes)

OPTIONS: tuple[Option, ...] = (
    Option("width_m", float, None, "vehicle width the line keeps from the borders [m] (default: the vehicle's optimization_width_m)", low=0),
    Option("margin_m", float, 0.0, "extra distance from each border [m]", low=0),
    Option("weighted", bool, False, "false: minimize Σκ²; true: Σκ²·segment length"),
    Option("iterations", int, DEFAULT_MAX_ITERATIONS, "IQP iteration cap", low=1),
    Option("tol_radpm", float, DEFAULT_TOL_RADPM, "stop when the largest curvature change between IQP iterations is below [rad/m]", low=0, low_open=True),
    Option("backend", str, "clarabel", "clarabel: Clarabel's API directly; cvxpy: the same QP through cvxpy", choices=BACKENDS),
    Option("qp_max_iter", int, DEFAULT_QP_MAX_ITER, "Clarabel's iteration limit per QP", low=1),
    Option("min_spacing_ratio", float, DEFAULT_MIN_SPACING_RATIO, "the line keeps 1 − d·κ_ref ≥ this (see frame_bounds)", low=0, high=1, high_open=True),
)
"""The options of the minimum-curvature line (``-o mincurv.<key>=<value>``)."""


@dataclass(frozen=True)
class MinCurvOptions:
    """Typed settings of :func:`min_curvature`; ``width_m`` None means the vehicle's width."""

    width_m: float | None = None
    margin_m: float = 0.0
    weighted: bool = False
    iterations: int = DEFAULT_MAX_ITERATIONS
    tol_radpm: float = DEFAULT_TOL_RADPM
    backend: str = "clarabel"
    qp_max_iter: int = DEFAULT_QP_MAX_ITER
    min_spacing_ratio: float = DEFAULT_MIN_SPACING_RATIO

    def solve(self, track: Track, vehicle_width_m: float) -> MinCurvResult:
        width = vehicle_width_m if self.width_m is None else self.width_m
        return min_curvature(track, width, margin_m=self.margin_m, weighted=self.weighted,
                             max_iterations=self.iterations, tol_radpm=self.tol_radpm,
                             backend=self.backend, qp_max_iter=self.qp_max_iter,
                             min_spacing_ratio=self.min_spacing_ratio)

    def metrics(self, res: MinCurvResult) -> dict[str, float]:
        """Scalars of a result for a results row."""
        last = res.history[-1]
        return {
            "kappa_sq_sum": res.objective, "kappa_abs_max_radpm": float(abs(res.kappa_radpm).max()),
            "iqp_converged": float(res.converged), "dkappa_max_radpm": last["dkappa_max_radpm"],
            "qp_iterations_total": float(sum(h["qp_iterations"] for h in res.history)),
        }
