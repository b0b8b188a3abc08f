"""The seed inside the reference's initial point: where n and ξ sit in its decision vector w.

The reference (TUM ``opt_mintime``) builds w interval by interval (Gauss-Legendre collocation,
degree d = 3)::

    w = [X_0, (U_0, X_0,1 .. X_0,d, X_1), (U_1, X_1,1 .. X_1,d, X_2), ..., (U_N-1, ..., X_N)]

with nx = 5 scaled states per X (v, β, ω_z, n, ξ: v/v_s, ..., n/n_s, ξ/ξ_s) and nu = 4 controls
per U (δ, F_drive, F_brake, γ_y). X_k sits at step k of its reference line, the collocation
state X_k,j at step k + τ_j (τ the Legendre points in (0, 1)), X_N at step N, which is step 0
again (a closed lap). The grid states carry finite bounds on n (the track widths), the
collocation states none: :func:`state_offsets` checks that pattern on the bounds the reference
passes to its solver, so a reference that changed its layout is an error, never a wrong seed.

n is the lateral offset from the reference line, positive to the left (racebench's d has the
same sign), ξ the heading of the path relative to the reference line. Everything here is
numpy only.
"""

from __future__ import annotations

import numpy as np

NX, NU, DEGREE = 5, 4, 3
"""States, controls and collocation degree of the reference without powertrain states."""
N_INDEX, XI_INDEX = 3, 4
"""Where n and ξ sit in a state vector X."""


class LayoutError(ValueError):
    """The reference's decision vector is not laid out as this module expects."""


def state_offsets(n_w: int, lbx: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The start of every state vector in w, in order along the lap, and its step position.

    Returns ``offsets`` (N(d+1) + 1,) and ``steps`` (same shape: 0, k + τ_j, k + 1, ..., N).
    ``n_w`` is the length of w, ``lbx`` its lower bounds: the grid states' n is bounded (finite),
    the collocation states' is not. Raises :class:`LayoutError` where either check fails.
    """
    d = len(tau)
    block = NU + (d + 1) * NX
    intervals, rest = divmod(n_w - NX, block)
    if d != DEGREE or rest or intervals < 1:
        raise LayoutError(f"w has {n_w} entries: not {NX} + N·{block} (nx = {NX}, nu = {NU}, d = {DEGREE})")
    k = np.arange(intervals)[:, None]
    starts = NX + k * block + NU + np.arange(d + 1) * NX  # X_k,1 .. X_k,d, X_k+1 of interval k
    offsets = np.concatenate([[0], starts.ravel()])
    steps = np.concatenate([[0.0], (k + np.append(tau, 1.0)).ravel()])
    grid = np.isfinite(lbx[offsets + N_INDEX])
    expected = np.concatenate([[True], np.tile(np.arange(d + 1) == d, intervals)])
    if not np.array_equal(grid, expected):
        raise LayoutError("the bounds on n are not finite exactly at the grid states X_k "
                          "(and free at the collocation states): the reference's w layout changed")
    return offsets, steps


def periodic_at(values: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Values given at steps 0..N-1 of a closed lap, linearly interpolated at fractional steps."""
    n = len(values)
    return np.interp(np.mod(steps, n), np.arange(n + 1), np.append(values, values[0]))


def scale_of(physical: np.ndarray, scaled: np.ndarray, what: str) -> float:
    """The constant c with physical = c · scaled (the reference's n_s, ξ_s), checked on every pair."""
    use = np.abs(scaled) > 1e-9
    if not use.any():
        raise LayoutError(f"cannot infer the scale of {what}: every scaled bound is 0")
    ratios = physical[use] / scaled[use]
    scale = float(np.median(ratios))
    if not np.allclose(ratios, scale, rtol=1e-6, atol=0.0):
        raise LayoutError(f"the bounds on {what} do not follow one scale (from {ratios.min():.6g} to {ratios.max():.6g})")
    return scale


def seeded_x0(x0: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, tau: np.ndarray, n_m: np.ndarray,
              xi_rad: np.ndarray, n_max_m: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """The reference's initial point with n and ξ of every state (grid and collocation) from the
    seed; v, β, ω_z and the controls stay as the reference set them (the study's geometry seed).

    ``n_m``, ``xi_rad``: the seed on the reference's N grid points; ``n_max_m``: the physical
    upper bound on n there (w_left − width_opt / 2), from which the reference's n_s is inferred
    (its ξ_s from the bound ±π/2). Returns the new x0 and what was inferred.
    """
    x0 = np.array(x0, float).ravel()
    lbx, ubx = np.asarray(lbx, float).ravel(), np.asarray(ubx, float).ravel()
    offsets, steps = state_offsets(len(x0), lbx, np.asarray(tau, float))
    n_points = int(round(steps[-1]))
    if len(n_m) != n_points or len(xi_rad) != n_points or len(n_max_m) != n_points:
        raise LayoutError(f"the seed has {len(n_m)} points, the reference's grid {n_points}")
    grid = offsets[np.isfinite(lbx[offsets + N_INDEX])][:n_points]
    n_s = scale_of(np.asarray(n_max_m, float), ubx[grid + N_INDEX], "n")
    xi_s = scale_of(np.full(n_points, np.pi / 2), ubx[grid + XI_INDEX], "ξ")
    x0[offsets + N_INDEX] = periodic_at(np.asarray(n_m, float), steps) / n_s
    x0[offsets + XI_INDEX] = periodic_at(np.asarray(xi_rad, float), steps) / xi_s
    return x0, {"n_scale_m": n_s, "xi_scale_rad": xi_s, "states_seeded": float(len(offsets))}
