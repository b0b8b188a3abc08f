"""Formatting numbers for tables: one helper for the terminal and Markdown tables alike."""

from __future__ import annotations

import math


def format_cell(value, fmt: str, missing: str = "–") -> str:
    """``value`` formatted with ``fmt`` (a ``"{:.2f}"`` template or a bare ``".2f"`` spec);
    None and NaN give ``missing``; a value the format does not fit is shown as it is."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return missing
    try:
        return fmt.format(value) if "{" in fmt else format(value, fmt)
    except (ValueError, TypeError):
        return str(value)
