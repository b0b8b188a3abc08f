"""Minimum-curvature raceline (after Heilmeier et al. 2020) as a sparse QP, solved with Clarabel.

The variables are lateral offsets α_i (m) of the track's grid points along the track's normals
n_i, so the line's points are P_i = c_i + α_i·n_i and its offset d(s) on the track grid is α.
The path through the points is the closed cubic spline with knot spacing h_i = |P_{i+1} − P_i|.
Per coordinate, its second derivatives M at the knots solve the cyclic tridiagonal system

    T M = D P,   T = tridiag(h_{i−1}/6, (h_{i−1} + h_i)/3, h_i/6),
                 D = tridiag(1/h_{i−1}, −1/h_{i−1} − 1/h_i, 1/h_i)    (both with periodic corners)

and the curvature at knot i is κ_i = (x'_i·M^y_i − y'_i·M^x_i) / |p'_i|³, with p'_i = (P_{i+1} −
P_i)/h_i − h_i(2M_i + M_{i+1})/6; halfway along segment i it is the same with p' = (P_{i+1} −
P_i)/h_i − h_i(M_{i+1} − M_i)/24 and p'' = (M_i + M_{i+1})/2. The objective is ∫κ²ds by
Simpson's rule on each segment (knots and midpoints; ``weighted=False``: the same per unit
segment, i.e. Σκ² over the grid points), a property of the line's own geometry.

Each QP linearizes it at the current line (:func:`curvature_jacobian`): the spline equations
g = T(h) M − D(h) P = 0 become T₀ M + G α = T₀ M₀ + G α₀ with G = ∂g/∂α through P and h, and κ
at knots and midpoints becomes affine in (α, M) through M, p' and h. Instead of inverting T (a
dense N×N matrix) the QP keeps M^x, M^y as variables and the spline equations as sparse rows:

    min  Σ w (e + J z)²   over z = (α, M^x, M^y)
    s.t. T₀ M^x + G^x α = r^x,   T₀ M^y + G^y α = r^y,   lb ≤ α ≤ ub

with lb = −w_right + w_veh/2 + margin and ub = w_left − w_veh/2 − margin, tightened where the
reference line bends sharply so that 1 − α·κ_ref ≥ ρ (:func:`frame_bounds`). Each row of J and
G touches three neighbouring points, so the KKT matrix is banded apart from the periodic corners
and one interior-point iteration costs O(N). Heilmeier's model (``linearization="frozen"``)
freezes h and p' instead (κ = q·M, q = (−y', x')/|p'|³): it ignores how the line's length
changes with the offset and so takes a ring's line to its inner border.

The IQP re-linearizes at the new line until the largest change of the line's curvature between
two iterations falls below a tolerance. After every QP it measures the new line's true cost and
halves the step until that does not rise, so the cost never increases. No solver state is kept
between QPs or calls: the same inputs give bit-identical results whatever ran before. A cvxpy
formulation of the same QP (parameters, DPP: compiled once per N) is ``backend="cvxpy"``.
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
DEFAULT_WEIGHTED = True
"""Minimize ∫κ²ds (each point's κ² weighted by the line's own segment lengths), a property of
the line alone. Unweighted, Σκ² counts the track's grid points: moving the line outwards in a
corner spreads the same curvature over fewer points per metre, which the exact model exploits
(Spielberg: ∫κ²ds 0.251 against 0.243, lap 0.9 s slower; docs/mincurv.md)."""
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
    p_m: np.ndarray | None = None
    """The points (N, 2)."""
    m_1pm: np.ndarray | None = None
    """Second derivatives M at the knots (N, 2), 1/m."""
    d1: np.ndarray | None = None
    """First derivatives p' at the knots (N, 2), unit-free (≈ unit tangents)."""
    kappa_mid_radpm: np.ndarray | None = None
    """Curvature of the spline at the middle of each segment (i to i+1)."""


@dataclass
class MinCurvResult:
    """The minimum-curvature line as offsets on the track grid, and how the solve went."""

    d_m: np.ndarray
    kappa_radpm: np.ndarray
    """Curvature of the line (closed chord-length spline through its points)."""
    objective: float
    """:func:`line_cost` of the final line: ∫κ²ds (rad²/m) when weighted, else Σκ² (rad²/m²),
    measured from the line's own points."""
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
    p = np.asarray(points_xy, float)
    h = np.diff(knots)
    d1m, d2m = _midpoint_derivatives(p, d2, h)
    kappa_mid = (d1m[:, 0] * d2m[:, 1] - d1m[:, 1] * d2m[:, 0]) / np.hypot(d1m[:, 0], d1m[:, 1]) ** 3
    return Linearization(h_m=h, kappa_radpm=kappa, qx=qx, qy=qy, p_m=p, m_1pm=d2, d1=d1,
                         kappa_mid_radpm=kappa_mid)


def _midpoint_derivatives(p, m, h):
    """p' and p'' of the cubic spline halfway along each segment, from the points and M."""
    m_nxt = np.roll(m, -1, axis=0)
    d1 = (np.roll(p, -1, axis=0) - p) / h[:, None] - h[:, None] * (m_nxt - m) / 24.0
    return d1, 0.5 * (m + m_nxt)


def simpson_weights(h_m: np.ndarray, weighted: bool) -> tuple[np.ndarray, np.ndarray]:
    """Weights of κ² at the knots and at the segment midpoints in the objective.

    Simpson's rule on each segment: ∫κ²ds ≈ Σ h_i (κ_i² + 4κ_{i+½}² + κ_{i+1}²)/6 (``weighted``);
    unweighted, the same rule per unit segment length, so Σκ² of a line whose curvature does
    not vary along a segment is the plain Σ_i κ_i². Sampling the middle of each segment as well
    keeps the optimum from hiding curvature between the knots.
    """
    if weighted:
        return (h_m + np.roll(h_m, 1)) / 6.0, 4.0 * h_m / 6.0
    return np.full_like(h_m, 1.0 / 3.0), np.full_like(h_m, 2.0 / 3.0)


def line_cost(lin: Linearization, weighted: bool = False) -> float:
    """The objective of :func:`min_curvature`: Σκ² over knots and segment midpoints (Simpson)."""
    w_k, w_m = simpson_weights(lin.h_m, weighted)
    return float(np.sum(w_k * lin.kappa_radpm**2) + np.sum(w_m * lin.kappa_mid_radpm**2))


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


class _ClarabelQP:
    """Clarabel's own API on sparse matrices; the pattern is built once per N, a solver per QP.

    z = (α, M^x, M^y); min ½ zᵀPz + qᵀz with P = 2 JᵀJ (upper triangle), q = 2 Jᵀe;
    A's rows: x-equalities, y-equalities (zero cone), α ≤ ub, −α ≤ −lb (nonnegative cone).
    A new Clarabel solver per QP: ``DefaultSolver.update`` would keep state from the data it was
    built with (its equilibration), so a result would depend on what that solver saw before.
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
        # residual i touches these six variables, in the order of _J_KEYS
        self._vars = np.stack([a_ + idx, a_ + up, mx + idx, mx + up, my + idx, my + up])
        pr, pc = [], []
        for k in range(6):
            for l in range(k, 6):
                r, c = self._vars[k], self._vars[l]
                pr.append(np.minimum(r, c))
                pc.append(np.maximum(r, c))
        self._p = _Assembler(np.concatenate(pr), np.concatenate(pc), (3 * n, 3 * n))
        self.cones = [clarabel.ZeroConeT(2 * n), clarabel.NonnegativeConeT(2 * n)]

    def solve(self, qd: _QpData):
        n = self.n
        ones = np.ones(n)
        a_data = self._a.data(np.concatenate([
            qd.gx[0], qd.gx[1], qd.gx[2], qd.t_lo, qd.t_di, qd.t_up,
            qd.gy[0], qd.gy[1], qd.gy[2], qd.t_lo, qd.t_di, qd.t_up, ones, -ones]))
        # (e + Σ_k J_k z_k)² = ½ zᵀPz + qᵀz + eᵀe with P_kk = 2 J_k², P_kl = 2 J_k J_l (upper
        # triangle) and q_k = 2 J_k e; summed over the residual blocks (same variables)
        p_vals = sum(np.concatenate([2.0 * j[_J_KEYS[k]] * j[_J_KEYS[l]] for k in range(6) for l in range(k, 6)])
                     for j, _ in qd.blocks)
        p_data = self._p.data(p_vals)
        q_vals = sum(2.0 * np.stack([j[k] for k in _J_KEYS]) * e for j, e in qd.blocks)
        q = np.bincount(self._vars.ravel(), weights=q_vals.ravel(), minlength=3 * n)
        q[:n] += qd.q_alpha
        b = np.concatenate([qd.rx, qd.ry, qd.ub, -qd.lb])
        solver = clarabel.DefaultSolver(self._p.with_data(p_data), q, self._a.with_data(a_data), b,
                                        self.cones, _settings(self.qp_max_iter))
        sol = solver.solve()
        status = str(sol.status).split(".")[-1]
        x = np.asarray(sol.x)
        return x[:n], x[n: 2 * n], x[2 * n:], status, int(sol.iterations)


_J_KEYS = ("a0", "a1", "x0", "x1", "y0", "y1")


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


def _qp_for(backend: str, n: int, qp_max_iter: int):
    """The QP for (backend, N). Clarabel: built per call (keeping its sparsity pattern between
    calls saved 3 %, within the noise; reusing a solver through ``update`` saved nothing and made
    results depend on what ran before: docs/mincurv.md). cvxpy: the compiled DPP problem is
    kept per N (structure only, no solver state), since compiling costs more than a solve."""
    if backend == "clarabel":
        return _ClarabelQP(n, qp_max_iter)
    key = (backend, n, qp_max_iter)
    qp = _CACHE.get(key)
    if qp is None:
        qp = _CvxpyQP(n, qp_max_iter)
        _CACHE[key] = qp
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return qp


# ---------------------------------------------------------------------- the solve
MAX_STEP_HALVINGS = 12
"""Backtracking of an IQP step: 1, ½, ¼, ... of the QP's step, until the line's true Σκ² does
not rise; when none of these does, the IQP stops at the current line."""


def _true_cost(track: Track, alpha: np.ndarray, weighted: bool) -> tuple[Linearization, float]:
    lin = linearize(_points(track, alpha))
    return lin, line_cost(lin, weighted)


def min_curvature(
    track: Track,
    width_m: float,
    *,
    margin_m: float = 0.0,
    weighted: bool = DEFAULT_WEIGHTED,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    tol_radpm: float = DEFAULT_TOL_RADPM,
    backend: str = "clarabel",
    bounds_m: tuple[np.ndarray, np.ndarray] | None = None,
    qp_max_iter: int = DEFAULT_QP_MAX_ITER,
    min_spacing_ratio: float = DEFAULT_MIN_SPACING_RATIO,
    linearization: str = "exact",
) -> MinCurvResult:
    """The minimum-curvature line on ``track`` for a vehicle ``width_m`` wide.

    Each IQP iteration solves the QP linearized at the current line, then measures the true
    Σκ² of the result (the chord-length spline through its own points) and backtracks the step
    until that does not rise (:data:`MAX_STEP_HALVINGS`); so the objective never increases from
    the reference line's. ``max_iterations`` = 1 solves the single QP linearized at the
    reference line; more re-linearize until max |κ_k − κ_{k−1}| < ``tol_radpm``, or until no
    step lowers Σκ². ``linearization``: ``exact`` (the chord knots and first derivatives move
    with the line, :func:`curvature_jacobian`) or ``frozen`` (Heilmeier et al.: both frozen,
    which favours the inside of a corner: on a ring it stops where the frozen model says so).
    Raises :class:`InputError` for infeasible bounds or bad options, :class:`QpFailure` when
    Clarabel does not solve a QP. ``bounds_m`` = (lb, ub) replaces the bounds from
    ``width_m``/``margin_m`` (used to compare with another line inside that line's own limits);
    ``qp_max_iter`` is Clarabel's iteration limit per QP; ``min_spacing_ratio``: see
    :func:`frame_bounds`. The same inputs give bit-identical results whatever ran before.
    """
    if backend not in BACKENDS:
        raise InputError(f"unknown minimum-curvature backend '{backend}' (known: {', '.join(BACKENDS)})")
    if linearization not in LINEARIZATIONS:
        raise InputError(f"unknown minimum-curvature linearization '{linearization}' "
                         f"(known: {', '.join(LINEARIZATIONS)})")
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
    lin, cost = _true_cost(track, alpha, weighted)
    t0 = time.perf_counter()
    qp = _qp_for(backend, n, int(qp_max_iter))
    timings = {"setup": time.perf_counter() - t0, "linearize": 0.0, "qp": 0.0}
    history: list[dict[str, float]] = [
        {"iter": 0, "objective": cost, "dkappa_max_radpm": float("nan"),
         "lin_error_radpm": float("nan"), "qp_s": 0.0, "qp_iterations": 0, "step": 0.0}
    ]
    converged, status, k = False, "", 0
    exact = linearization == "exact"
    for k in range(1, int(max_iterations) + 1):
        t0 = time.perf_counter()
        qd = _qp_data(track, lin, alpha, lb, ub, weighted, exact=exact)
        timings["linearize"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        a_qp, mx, my, status, qp_iters = qp.solve(qd)
        dt = time.perf_counter() - t0
        timings["qp"] += dt
        if status not in _OK_STATUSES or a_qp is None:
            raise QpFailure(
                f"track {track.name}: Clarabel did not solve the minimum-curvature QP of IQP "
                f"iteration {k} (status {status})", status)
        a_qp = np.clip(a_qp, lb, ub)
        t0 = time.perf_counter()
        j, e = qd.blocks[0]
        kappa_pred = e + sum(j[key] * v for key, v in zip(
            _J_KEYS, (a_qp, np.roll(a_qp, -1), mx, np.roll(mx, -1), my, np.roll(my, -1))))
        kappa_pred = kappa_pred / np.sqrt(simpson_weights(lin.h_m, weighted)[0] if exact
                                          else (_weights(lin.h_m) if weighted else 1.0))
        step, a_new = 1.0, a_qp
        lin_new, cost_new = _true_cost(track, a_new, weighted)
        lin_error = float(np.max(np.abs(kappa_pred - lin_new.kappa_radpm)))
        dkappa = float(np.max(np.abs(lin_new.kappa_radpm - lin.kappa_radpm)))
        halvings = 0
        while not cost_new <= cost and halvings < MAX_STEP_HALVINGS:
            halvings += 1
            step *= 0.5
            a_new = alpha + step * (a_qp - alpha)
            lin_new, cost_new = _true_cost(track, a_new, weighted)
        timings["linearize"] += time.perf_counter() - t0
        accepted = cost_new <= cost
        dkappa_step = float(np.max(np.abs(lin_new.kappa_radpm - lin.kappa_radpm))) if accepted else 0.0
        history.append({
            "iter": k, "objective": cost_new if accepted else cost,
            "dkappa_max_radpm": dkappa_step if accepted else dkappa,
            "lin_error_radpm": lin_error, "qp_s": dt, "qp_iterations": qp_iters,
            "step": step if accepted else 0.0,
        })
        if not accepted:
            # no step along the QP's direction lowers the cost: the line is (numerically) stationary
            converged = dkappa < tol_radpm or np.max(np.abs(a_qp - alpha)) < 1e-6
            break
        alpha, lin, cost = a_new, lin_new, cost_new
        if dkappa_step < tol_radpm:
            converged = True
            break
    timings["total"] = time.perf_counter() - t_start
    return MinCurvResult(
        d_m=alpha, kappa_radpm=lin.kappa_radpm, objective=cost, iterations=k,
        converged=converged, solver_status=status, lower_m=lb, upper_m=ub, timings_s=timings,
        history=history,
    )


# ---------------------------------------------------------------------------- options
from racebench.options import Option  # noqa: E402  (kept beside the options it describes)

OPTIONS: tuple[Option, ...] = (
    Option("width_m", float, None, "vehicle width the line keeps from the borders [m] (default: the vehicle's optimization_width_m)", low=0),
    Option("margin_m", float, 0.0, "extra distance from each border [m]", low=0),
    Option("weighted", bool, DEFAULT_WEIGHTED, "true: minimize ∫κ²ds (a property of the line); false: Σκ² over the grid points"),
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
    weighted: bool = DEFAULT_WEIGHTED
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
