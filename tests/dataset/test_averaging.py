"""Frenet projection, per-lap splines, robust mean, bridging and clipping."""

import numpy as np
import pytest

from racebench.dataset.averaging import fit_lap, robust_average
from racebench.errors import InputError


def _lap_xy(track, d_fn, s0=123.0, spacing_m=15.0, gap=None):
    s = s0 + np.arange(0.0, track.length_m, spacing_m)
    if gap:
        s = s[(np.mod(s, track.length_m) < gap[0]) | (np.mod(s, track.length_m) > gap[1])]
    x, y = track.to_cartesian(np.mod(s, track.length_m), d_fn(np.mod(s, track.length_m)))
    return np.column_stack([x, y])


def test_a_lap_spline_reproduces_a_smooth_line(syn, sweepers):
    d_true = lambda s: syn.true_offset(sweepers, s)  # noqa: E731
    line = fit_lap(sweepers, 1, _lap_xy(sweepers, d_true))
    err = line.d_grid_m - d_true(sweepers.s_m)
    assert np.isfinite(err).all()
    assert np.sqrt(np.mean(err ** 2)) < 0.02


def test_gaps_stay_empty(syn, sweepers):
    d_true = lambda s: syn.true_offset(sweepers, s)  # noqa: E731
    line = fit_lap(sweepers, 1, _lap_xy(sweepers, d_true, gap=(1000.0, 1400.0)))
    inside = (sweepers.s_m > 1020) & (sweepers.s_m < 1380)
    assert np.isnan(line.d_grid_m[inside]).all()
    assert np.isfinite(line.d_grid_m[(sweepers.s_m < 980) | (sweepers.s_m > 1420)]).all()


def test_a_lap_driven_backwards_is_refused(sweepers):
    xy = _lap_xy(sweepers, lambda s: 0.0 * s)[::-1]
    with pytest.raises(InputError, match="against the direction"):
        fit_lap(sweepers, 7, xy)


def test_robust_mean_drops_the_odd_lap_and_keeps_the_spread(sweepers):
    base = lambda s: 2.0 * np.sin(2 * np.pi * 3 * s / sweepers.length_m)  # noqa: E731
    lines = [fit_lap(sweepers, k, _lap_xy(sweepers, lambda s, k=k: base(s) + 0.1 * (k - 3), s0=40.0 * k))
             for k in range(1, 6)]
    lines.append(fit_lap(sweepers, 9, _lap_xy(sweepers, lambda s: base(s) + 3.0)))
    avg = robust_average(sweepers, lines)
    assert list(avg.rejected) == [9]
    np.testing.assert_allclose(avg.d_m, base(sweepers.s_m), atol=0.02)
    # the five kept laps sit at -0.2, -0.1, 0, 0.1, 0.2 m: standard deviation 0.158 m
    assert avg.mean_spread_m == pytest.approx(np.std([-0.2, -0.1, 0, 0.1, 0.2], ddof=1), abs=0.01)
    assert avg.share_bridged == 0.0


def test_a_layout_change_is_bridged_and_the_line_clipped(sweepers):
    """Laps 20 m outside over 200 m (a chicane the reference does not have): bridged, flagged."""
    def d(s):
        return 1.0 + 20.0 * np.exp(-0.5 * ((s - 2000.0) / 60.0) ** 2) + 5.5 * np.exp(-0.5 * ((s - 500.0) / 30.0) ** 2)
    lines = [fit_lap(sweepers, k, _lap_xy(sweepers, d, s0=30.0 * k)) for k in range(3)]
    avg = robust_average(sweepers, lines, margin_m=0.5)
    sections = avg.bridged_sections(sweepers.s_m)
    assert len(sections) == 1 and 1800 < sections[0][0] < 2000 < sections[0][1] < 2200
    assert not avg.measured[np.argmin(np.abs(sweepers.s_m - 2000))]
    assert avg.d_m.max() <= 6.0 - 0.5 + 1e-9
    assert 0.0 < avg.share_outside < 0.05  # near s = 500 the line is 0.5 m past the border
