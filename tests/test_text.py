"""Table cells: templates and bare specs, missing values."""

import math

from racebench.text import format_cell


def test_format_cell():
    assert format_cell(3.14159, "{:.2f}") == format_cell(3.14159, ".2f") == "3.14"
    assert format_cell(None, ".2f") == format_cell(math.nan, ".2f") == "–"
    assert format_cell(None, "d", missing="") == ""
    assert format_cell("Monza", ".2f") == "Monza"
