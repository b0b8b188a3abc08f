"""n and ξ of the seed in the reference's decision vector, on a w laid out as its opt_mintime lays it out."""

import numpy as np
import pytest

from racebench_tumref.seedmap import NU, NX, LayoutError, seeded_x0, state_offsets

TAU = np.array([0.5 - np.sqrt(15) / 10, 0.5, 0.5 + np.sqrt(15) / 10])  # Legendre points on (0, 1), d = 3
N_S, XI_S, V_GUESS = 5.0, 1.0, 20.0 / 50


def reference_w(n_intervals: int, n_max_m: np.ndarray):
    """w0, lbx, ubx in the reference's order (opt_mintime.py: X0, then U_k, X_k,1..3, X_k+1 per
    interval): grid states with bounds on n, collocation states free, w0 = (v_guess, 0, ...)."""
    x0, lbx, ubx = [], [], []

    def state(k, bounded):
        x0.append([V_GUESS, 0, 0, 0, 0])
        if bounded:
            lbx.append([1 / 50, -np.pi, -np.pi / 2, -n_max_m[k % n_intervals] / N_S, -np.pi / 2 / XI_S])
            ubx.append([70 / 50, np.pi, np.pi / 2, n_max_m[k % n_intervals] / N_S, np.pi / 2 / XI_S])
        else:
            lbx.append([-np.inf] * NX)
            ubx.append([np.inf] * NX)

    state(0, True)
    for k in range(n_intervals):
        x0.append([0.0] * NU)
        lbx.append([-1, 0, -1, -np.inf])
        ubx.append([1, 1, 0, np.inf])
        for _ in TAU:
            state(k, False)
        state(k + 1, True)
    return (np.concatenate(x0).astype(float), np.concatenate(lbx).astype(float), np.concatenate(ubx).astype(float))


def test_the_seed_sets_n_and_xi_at_every_state_and_nothing_else():
    n_int = 6
    n_max = np.full(n_int, 4.3)
    x0, lbx, ubx = reference_w(n_int, n_max)
    n_m = np.array([0.0, 1.0, 2.0, 3.0, -1.0, -2.0])
    xi = np.array([0.1, 0.0, -0.1, 0.2, 0.0, 0.05])
    out, info = seeded_x0(x0, lbx, ubx, TAU, n_m, xi, n_max)
    assert info == {"n_scale_m": N_S, "xi_scale_rad": XI_S, "states_seeded": 1 + n_int * 4}
    offsets, steps = state_offsets(len(x0), lbx, TAU)
    # grid states: the seed itself (scaled); X_N is X_0 again
    grid = offsets[np.isclose(steps, np.round(steps))]
    assert np.allclose(out[grid + 3] * N_S, np.append(n_m, n_m[0]))
    assert np.allclose(out[grid + 4] * XI_S, np.append(xi, xi[0]))
    # the middle collocation state of interval 1 sits at step 1.5: halfway between n_1 and n_2
    assert out[offsets[1 + 4 * 1 + 1] + 3] * N_S == pytest.approx(1.5)
    # the first of the last interval (step 5 + τ_1) between n_5 and n_0 (the lap closes)
    assert out[offsets[1 + 4 * 5] + 3] * N_S == pytest.approx(-2.0 * (1 - TAU[0]))
    # everything else is the reference's own guess
    seeded = np.zeros(len(x0), bool)
    seeded[offsets + 3] = seeded[offsets + 4] = True
    assert np.array_equal(out[~seeded], x0[~seeded])
    assert np.all(out[offsets] == V_GUESS)


def test_a_w_of_another_layout_is_an_error():
    x0, lbx, ubx = reference_w(4, np.full(4, 3.0))
    with pytest.raises(LayoutError, match="not 5 \\+ N·24"):
        state_offsets(len(x0) + 1, np.append(lbx, 0), TAU)
    bounded_colloc = lbx.copy()
    bounded_colloc[5 + 4 + 3] = -1.0  # n of the first collocation state bounded: not the reference's layout
    with pytest.raises(LayoutError, match="grid states"):
        state_offsets(len(x0), bounded_colloc, TAU)


def test_n_bounds_that_follow_no_one_scale_are_an_error():
    n_max = np.array([3.0, 4.0, 5.0, 6.0])
    x0, lbx, ubx = reference_w(4, n_max)
    with pytest.raises(LayoutError, match="one scale"):
        seeded_x0(x0, lbx, ubx, TAU, np.zeros(4), np.zeros(4), n_max * np.array([1, 1, 1, 2]))
    with pytest.raises(LayoutError, match="3 points, the reference's grid 4"):
        seeded_x0(x0, lbx, ubx, TAU, np.zeros(3), np.zeros(3), n_max[:3])
