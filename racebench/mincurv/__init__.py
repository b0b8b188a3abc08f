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
halves the step until that does not rise, so the cost never increases. The QPs after the first
get only the bounds near the line (``screen_m``) and are solved again if the answer crosses a
dropped one, so each answer is that of the QP with all bounds. While the line still moves by
metres the QPs are solved loosely (``early_tol``: it is re-linearized anyway); the later ones,
which decide where the IQP stops, to Clarabel's full tolerance. No solver state is kept
between QPs or calls (the opt-in ``reuse_solver`` and ``active_guess`` keep a solver or an active
set between the QPs of one call only): the same inputs give bit-identical results whatever ran
before. A cvxpy
formulation of the same QP (parameters, DPP: compiled once per N) is ``backend="cvxpy"``.
"""

from racebench.mincurv.defaults import (
    BACKENDS, DEFAULT_EARLY_STEP_M, DEFAULT_EARLY_TOL, DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_SPACING_RATIO,
    DEFAULT_QP_MAX_ITER, DEFAULT_SCREEN_M, DEFAULT_TOL_RADPM, DEFAULT_WEIGHTED,
)
from racebench.mincurv.options import OPTIONS, MinCurvOptions

_LAZY = {
    **dict.fromkeys(["Linearization", "_points", "closed_spline", "curvature_cost", "frame_bounds", "line_cost",
                     "line_curvature", "linearize", "offset_bounds", "simpson_weights", "spline_system"],
                    "racebench.mincurv.geometry"),
    **dict.fromkeys(["_CACHE", "QpFailure", "_weight_gradient", "curvature_jacobian"], "racebench.mincurv.qp"),
    **dict.fromkeys(["MinCurvResult", "min_curvature"], "racebench.mincurv.solve"),
}
"""Names whose modules import scipy and Clarabel: loaded on first use (PEP 562), so the options and
defaults (what a plugin registers) come without them."""


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BACKENDS", "DEFAULT_EARLY_STEP_M", "DEFAULT_EARLY_TOL", "DEFAULT_MAX_ITERATIONS", "DEFAULT_MIN_SPACING_RATIO", "DEFAULT_QP_MAX_ITER", "DEFAULT_SCREEN_M",
    "DEFAULT_TOL_RADPM",
    "DEFAULT_WEIGHTED", "Linearization", "MinCurvOptions", "MinCurvResult", "OPTIONS", "QpFailure", "closed_spline",
    "curvature_cost", "curvature_jacobian", "frame_bounds", "line_cost", "line_curvature", "linearize",
    "min_curvature", "offset_bounds", "simpson_weights", "spline_system", "_points", "_weight_gradient", "_CACHE",
]
