"""Quality of an expert line: agreement metrics and the quality table (text and Markdown)."""

from __future__ import annotations

import numpy as np

from racebench.errors import RacebenchError
from racebench.text import format_cell
from racebench.track import Track

STUDY_TABLE_I = {
    "cl": {"rmse_m": (3.07, 0.61), "mae_m": (2.57, 0.55)},
    "mc": {"rmse_m": (3.12, 0.72), "mae_m": (2.57, 0.61)},
}
"""The study's Table I: expert vs centerline / min-curvature line over 17 tracks (mean ± std)."""

TABLE_COLUMNS = [
    ("track", "track", "{}"),
    ("driver", "driver", "{}"),
    ("laps", "laps used/rej.", "{}"),
    ("loss", "loss", "{}"),
    ("theta_deg", "θ [°]", "{:.3f}"),
    ("scale", "σ [m/unit]", "{:.5f}"),
    ("residual_m", "resid. CL [m]", "{:.2f}"),
    ("border_residual_m", "border resid. [m]", "{:.3f}"),
    ("share_points_outside", "pts out", "{:.1%}"),
    ("share_expert_outside", "expert out", "{:.1%}"),
    ("share_bridged", "bridged", "{:.1%}"),
    ("spread_m", "spread [m]", "{:.3f}"),
    ("rmse_cl_m", "RMSE CL", "{:.2f}"),
    ("mae_cl_m", "MAE CL", "{:.2f}"),
    ("rmse_mc_m", "RMSE MC", "{:.2f}"),
    ("mae_mc_m", "MAE MC", "{:.2f}"),
]


def line_errors(d_m: np.ndarray, ref_m: np.ndarray) -> tuple[float, float]:
    """(RMSE, MAE) of d(s) against a reference offset on the same grid (m)."""
    diff = np.asarray(d_m) - np.asarray(ref_m)
    return float(np.sqrt(np.mean(diff ** 2))), float(np.mean(np.abs(diff)))


def mc_line(track: Track, width_m: float | None = None) -> tuple[np.ndarray | None, str]:
    """The minimum-curvature line to compare with, and what it is.

    racebench's own minimum-curvature line for a vehicle of ``width_m`` (the ``mc`` seed's
    settings) when a width is given, else TUM's published min-curvature raceline that comes
    with the track.
    """
    note = ""
    if width_m is not None:
        from racebench.mincurv import min_curvature

        try:
            return min_curvature(track, width_m).d_m, "mc (racebench min-curvature)"
        except RacebenchError as exc:  # a failing solve must not stop the dataset build
            note = f"; mc failed: {exc}"
    if "tum-raceline" in track.lines:
        return track.lines["tum-raceline"], "tum-raceline (TUM's published min-curvature line)" + note
    return None, "none" + note


def summary_stats(rows: list[dict], key: str) -> tuple[float, float]:
    vals = np.array([r[key] for r in rows if r.get(key) is not None], float)
    return (float(vals.mean()), float(vals.std(ddof=1)) if len(vals) > 1 else 0.0) if len(vals) else (np.nan, np.nan)


def markdown_table(rows: list[dict]) -> str:
    """The quality table as Markdown, with the mean ± std row and the study's Table I."""
    head = "| " + " | ".join(h for _, h, _ in TABLE_COLUMNS) + " |"
    sep = "|" + "|".join("---" for _ in TABLE_COLUMNS) + "|"
    lines = [head, sep]
    for r in rows:
        lines.append("| " + " | ".join(format_cell(r.get(k), f) for k, _, f in TABLE_COLUMNS) + " |")
    if len(rows) > 1:
        cells = []
        for k, _, f in TABLE_COLUMNS:
            if k == "track":
                cells.append(f"**mean ± std ({len(rows)})**")
            elif k in ("rmse_cl_m", "mae_cl_m", "rmse_mc_m", "mae_mc_m", "residual_m", "spread_m"):
                m, s = summary_stats(rows, k)
                cells.append(f"{m:.2f} ± {s:.2f}")
            else:
                cells.append("")
        lines.append("| " + " | ".join(cells) + " |")
    study = {"rmse_cl_m": STUDY_TABLE_I["cl"]["rmse_m"], "mae_cl_m": STUDY_TABLE_I["cl"]["mae_m"],
             "rmse_mc_m": STUDY_TABLE_I["mc"]["rmse_m"], "mae_mc_m": STUDY_TABLE_I["mc"]["mae_m"]}
    lines.append("| " + " | ".join("study Table I (17)" if k == "track" else
                                   (f"{study[k][0]:.2f} ± {study[k][1]:.2f}" if k in study else "")
                                   for k, _, _ in TABLE_COLUMNS) + " |")
    return "\n".join(lines)
