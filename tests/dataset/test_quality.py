"""Quality metrics and the quality table."""

import numpy as np
import pytest

from racebench.dataset.quality import line_errors, markdown_table, mc_line


def test_line_errors_known_values():
    rmse, mae = line_errors(np.array([3.0, -3.0, 1.0, -1.0]), 0.0)
    assert rmse == pytest.approx(np.sqrt(5.0)) and mae == pytest.approx(2.0)
    assert line_errors(np.ones(3), np.ones(3)) == (0.0, 0.0)


def test_markdown_table_has_summary_and_study_rows():
    rows = [{"track": "A", "rmse_cl_m": 3.0, "mae_cl_m": 2.0, "residual_m": 2.0, "spread_m": 0.1},
            {"track": "B", "rmse_cl_m": 4.0, "mae_cl_m": 3.0, "residual_m": 3.0, "spread_m": 0.2}]
    md = markdown_table(rows)
    assert "| A |" in md and "3.50 ± 0.71" in md
    assert "study Table I (17)" in md and "3.07 ± 0.61" in md and "3.12 ± 0.72" in md


def test_mc_line_falls_back_to_the_tum_raceline(sweepers):
    line, what = mc_line(sweepers)
    assert line is None and what == "none"
