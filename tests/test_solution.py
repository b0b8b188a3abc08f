"""Stored solutions: the .npz round trip, a damaged file, and the distance between two cars."""

from dataclasses import replace

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.solution import StoredSolution, parameter_distance, vehicle_params


def test_a_stored_solution_round_trips(tmp_path):
    sol = StoredSolution({"w": np.linspace(0, 1, 7), "narrow_idx": np.array([2, 5])},
                         {"solver": "mintime", "step_m": 3.0, "settings": {"path_points": "all"}})
    path = tmp_path / "k.solution.npz"
    path.write_bytes(sol.to_bytes())
    back = StoredSolution.load(path, source_key="k")
    assert back.meta == sol.meta and back.source_key == "k" and back.solver == "mintime"
    assert set(back.arrays) == {"w", "narrow_idx"}
    np.testing.assert_array_equal(back.arrays["w"], sol.arrays["w"])
    assert back.arrays["narrow_idx"].dtype == np.int64


def test_a_file_that_is_no_stored_solution_is_one_error_naming_it(tmp_path):
    path = tmp_path / "bad.solution.npz"
    path.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="bad.solution.npz: not a stored solution"):
        StoredSolution.load(path)
    with pytest.raises(InputError, match="cannot be read"):
        StoredSolution.load(tmp_path / "missing.npz")


def test_the_distance_of_two_cars_is_the_sum_of_relative_differences(f1):
    params = vehicle_params(f1)
    assert params["mass_kg"] == 800.0 and "tyre_front.B" in params
    assert parameter_distance(params, params) == 0.0
    heavier = vehicle_params(replace(f1, mass_kg=1000.0))
    assert parameter_distance(params, heavier) == pytest.approx(0.2)
