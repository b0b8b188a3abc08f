"""Default settings of the minimum-curvature solve."""

from __future__ import annotations


BACKENDS = ("piqp", "clarabel", "cvxpy")
DEFAULT_BACKEND = "piqp"
"""PIQP for each QP (Clarabel for one it does not solve): ~37 % less time than Clarabel alone over the
21 TUM tracks (idle), lines within 2.4 mm of its (docs/mincurv.md, "PIQP")."""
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
DEFAULT_SCREEN_M = 0.5
"""QPs after the first get only the bounds within this distance, plus the last step, of the
current line; the answer is checked against the rest (docs/mincurv.md)."""
DEFAULT_EARLY_TOL = 1e-4
"""Clarabel's gap and feasibility tolerance for the IQP's early QPs (its own is 1e-8): the line is
re-linearized after them anyway, so they need not be exact (docs/mincurv.md)."""
DEFAULT_EARLY_STEP_M = 1.0
"""QPs after a step that moved the line by more than this are early (inexact); the first one after
a smaller step, and all later ones, are solved to 1e-8."""
DEFAULT_REUSE_SOLVER = False
"""True: one Clarabel solver serves a call's later QPs with the same (or a few fewer) rows through
its data update. Off: it saved ≤ 3 % CPU and moved Shanghai's line by up to 2.3 cm (docs/mincurv.md)."""
DEFAULT_ACTIVE_GUESS = False
"""True: an exact QP after an exact one is first solved as the equality QP of the last answer's
active bounds (2 Clarabel iterations), kept if it is the full QP's optimum. Off: 6 % fewer
Clarabel iterations but more solver builds, no CPU gain (docs/mincurv.md)."""
_OK_STATUSES = {"Solved", "AlmostSolved"}
_CVXPY_STATUS = {"optimal": "Solved", "optimal_inaccurate": "AlmostSolved"}
