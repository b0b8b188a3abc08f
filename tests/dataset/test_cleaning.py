"""Cleaning: raw fixes told from interpolated points, duplicates dropped."""

import numpy as np
import pytest

from racebench.dataset.cleaning import clean_lap, path_length, raw_fix_mask
from racebench.dataset.model import lap_positions
from racebench.errors import InputError


def test_whole_numbers_are_the_raw_fixes(syn, sweepers):
    lap = syn.synthetic_lap(sweepers, 3, np.random.default_rng(0))
    pos = lap_positions("SYN", 3, lap.x, lap.y, "lap_3.json")
    np.testing.assert_array_equal(raw_fix_mask(pos), lap.raw)
    clean = clean_lap(pos, "raw", 0.1)
    assert clean.kept == "raw" and clean.n_raw == lap.raw.sum() == len(clean.x)
    everything = clean_lap(pos, "all", 0.1)
    assert everything.kept == "all" and len(everything.x) == len(lap.x)


def test_interpolated_points_add_no_path(syn, sweepers):
    """Interpolated points lie on the chords between fixes: the path is as long without them."""
    lap = syn.synthetic_lap(sweepers, 3, np.random.default_rng(1))
    pos = lap_positions("SYN", 3, lap.x, lap.y, "lap_3.json")
    raw, full = clean_lap(pos, "raw", 0.1), clean_lap(pos, "all", 0.1)
    assert path_length(full.xy) == pytest.approx(path_length(raw.xy), rel=1e-6)


def test_consecutive_duplicates_are_dropped():
    x = np.repeat(np.arange(30.0) * 10, 2)  # every point twice (car stationary between samples)
    y = np.zeros_like(x)
    clean = clean_lap(lap_positions("A", 1, x, y, "f"), "all", 0.1)
    assert len(clean.x) == 30 and clean.n_duplicates == 30


def test_all_whole_numbers_cannot_be_told_apart():
    x, y = np.arange(40.0) * 50, np.arange(40.0) * 3
    pos = lap_positions("A", 1, x, y, "f")
    assert raw_fix_mask(pos) is None
    clean = clean_lap(pos, "raw", 0.1)
    assert clean.kept == "all" and clean.n_raw is None and len(clean.x) == 40


def test_source_flags_win_over_whole_numbers():
    x = np.arange(40.0) * 50 + 0.5
    raw = np.arange(40) % 2 == 0
    clean = clean_lap(lap_positions("A", 1, x, x, "f", raw=raw), "raw", 0.1)
    assert len(clean.x) == 20


def test_bad_keep_and_frozen_laps_are_errors():
    pos = lap_positions("A", 1, np.zeros(30), np.zeros(30), "lap_1.json")
    with pytest.raises(InputError, match="keep must be one of raw, all"):
        clean_lap(pos, "some", 0.1)
    with pytest.raises(InputError, match=r"lap_1.json: only 1 distinct position points"):
        clean_lap(pos, "all", 0.1)
