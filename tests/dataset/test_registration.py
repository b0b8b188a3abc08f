"""Registration recovers a known similarity transform (37°, 1/10 m units, a large offset)."""

import numpy as np
import pytest

from racebench.dataset.cleaning import clean_lap
from racebench.dataset.model import lap_positions
from racebench.dataset.registration import ReferenceLine, Transform, evaluate, register, register_corridor
from racebench.errors import InputError



THETA_DEG, SCALE, OFFSET_M = 37.0, 0.1, np.array([-3000.0, 8000.0])  # as in conftest


def _points(syn, track, n_laps, seed, outlier=True):
    rng = np.random.default_rng(seed)
    laps = [syn.synthetic_lap(track, i, rng) for i in range(1, n_laps + 1)]
    if outlier:
        laps.append(syn.synthetic_lap(track, 99, rng, extra_d=syn.excursion(track)))
    return {lap.lap: clean_lap(lap_positions("SYN", lap.lap, lap.x, lap.y, "synthetic"), "raw", None).xy
            for lap in laps}


@pytest.fixture(scope="module")
def fitted(syn, sweepers):
    pts = _points(syn, sweepers, 6, seed=7)
    ref = ReferenceLine(sweepers)
    cl = register(ref, pts, units_m=None, scale="free")
    return ref, pts, cl, register_corridor(ref, pts, cl.transform, scale="free")


def test_transform_round_trip(syn):
    t = Transform(np.deg2rad(THETA_DEG), OFFSET_M[0], OFFSET_M[1], SCALE)
    xy = np.array([[10.0, -5.0], [1234.5, 678.9]])
    np.testing.assert_allclose(t.apply(syn.to_source(xy)), xy, atol=1e-9)


def test_corridor_loss_recovers_the_transform(fitted):
    _, pts, _, co = fitted
    assert abs(np.rad2deg(co.transform.theta_rad) - THETA_DEG) < 0.1
    assert abs(co.transform.scale / SCALE - 1.0) < 0.005
    # Where the points land: within a metre of where the true transform puts them.
    truth = Transform(np.deg2rad(THETA_DEG), OFFSET_M[0], OFFSET_M[1], SCALE)
    p = np.vstack(list(pts.values()))
    assert np.max(np.linalg.norm(co.transform.apply(p) - truth.apply(p), axis=1)) < 1.0


def test_centerline_loss_is_biased_toward_the_centre_line(fitted):
    """The expert line is not the centre line: the centre-line loss finds the scale but
    rotates the laps by a few tenths of a degree, and puts more points outside the borders."""
    _, _, cl, co = fitted
    assert abs(cl.transform.scale / SCALE - 1.0) < 0.005
    assert abs(np.rad2deg(cl.transform.theta_rad) - THETA_DEG) < 1.0
    assert co.border_residual_m < cl.border_residual_m


def test_fixed_scale_uses_the_units(syn, sweepers):
    pts = _points(syn, sweepers, 3, seed=3, outlier=False)
    reg = register(ReferenceLine(sweepers), pts, units_m=SCALE, scale="fixed")
    assert reg.transform.scale == SCALE
    assert abs(np.rad2deg(reg.transform.theta_rad) - THETA_DEG) < 1.0


def test_outlier_lap_has_the_largest_residual(fitted):
    _, _, cl, _ = fitted
    assert max(cl.lap_residual_m, key=cl.lap_residual_m.get) == 99


@pytest.mark.slow
def test_another_circuit_gives_a_large_residual(syn, sweepers, chicane):
    """Sweepers telemetry on the chicane track: nothing fits, the residual says so."""
    pts = _points(syn, sweepers, 3, seed=5, outlier=False)
    right = register(ReferenceLine(sweepers), pts, units_m=SCALE, scale="fixed")
    wrong = register(ReferenceLine(chicane), pts, units_m=SCALE, scale="fixed")
    assert right.residual_m < 4.0
    assert wrong.residual_m > 15.0


def test_evaluate_counts_points_outside(sweepers):
    ref = ReferenceLine(sweepers)
    x, y = sweepers.to_cartesian(sweepers.s_m[::10], np.full(len(sweepers.s_m[::10]), 7.0))  # 1 m outside
    ident = Transform(0.0, 0.0, 0.0, 1.0)
    res = evaluate(ref, {1: np.column_stack([x, y])}, ident, "test")
    assert res.share_outside == 1.0
    assert res.border_residual_m == pytest.approx(1.0, abs=0.02)
    assert res.residual_m == pytest.approx(7.0, abs=0.05)


def test_fixed_scale_needs_units(sweepers):
    with pytest.raises(InputError, match="scale=fixed needs"):
        register(ReferenceLine(sweepers), {1: np.zeros((30, 2))}, units_m=None, scale="fixed")
