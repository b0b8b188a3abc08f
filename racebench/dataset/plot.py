"""``bench dataset show``: the track, the registered laps and the expert line as a PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench.dataset.files import ExpertDataset
from racebench.figures import save_figure


def plot_dataset(ds: ExpertDataset, out_png: Path | str, mc_d_m: np.ndarray | None = None) -> Path:
    """Map (borders, centre line, lap points, expert line) above d(s) with spread and laps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = ds.columns
    s, x, y, d = c["s_m"], c["x_m"], c["y_m"], c["d_m"]
    heading = np.unwrap(np.arctan2(np.gradient(np.r_[y, y[:1]])[:-1], np.gradient(np.r_[x, x[:1]])[:-1]))
    nx, ny = -np.sin(heading), np.cos(heading)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 13), gridspec_kw={"height_ratios": [3, 1.2]})
    for w, sign in ((c["w_left_m"], 1), (c["w_right_m"], -1)):
        ax.plot(_closed(x + sign * w * nx), _closed(y + sign * w * ny), color="0.3", lw=0.8)
    ax.plot(_closed(x), _closed(y), color="0.6", lw=0.6, ls="--", label="centre line c(s)")
    if ds.laps is not None and len(ds.laps["lap"]):
        for lap in np.unique(ds.laps["lap"]):
            m = ds.laps["lap"] == lap
            ax.plot(ds.laps["x_m"][m], ds.laps["y_m"][m], ".", ms=1.5, alpha=0.6)
    ax.plot(_closed(c["x_race_m"]), _closed(c["y_race_m"]), color="crimson", lw=1.2, label="expert line")
    ax.set_aspect("equal")
    ax.legend(loc="best")
    meta = ds.meta
    q = meta.get("quality", {})
    title = (f"{ds.name}: {meta.get('event', '')} {meta.get('season', '')} {meta.get('driver', '')}, "
             f"laps {meta.get('laps_used', '')}")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")

    ax2.fill_between(s, -c["w_right_m"], c["w_left_m"], color="0.92", label="corridor")
    if ds.laps is not None and len(ds.laps["lap"]):
        ax2.plot(ds.laps["s_m"], ds.laps["d_m"], ".", ms=1, color="0.5", label="lap points")
    spread = np.nan_to_num(c["d_spread_m"])
    ax2.fill_between(s, d - 2 * spread, d + 2 * spread, color="crimson", alpha=0.3, label="±2 spread")
    ax2.plot(s, d, color="crimson", lw=1, label="expert d(s)")
    if mc_d_m is not None and len(mc_d_m) == len(s):
        ax2.plot(s, mc_d_m, color="tab:blue", lw=0.8, label="min-curvature line")
    off = c["measured"] < 0.5
    if off.any():
        edges = np.flatnonzero(np.diff(np.r_[0, off.astype(int), 0]))
        for i, (a, b) in enumerate(zip(edges[::2], edges[1::2])):
            ax2.axvspan(s[a], s[b - 1], color="gold", alpha=0.3, label="bridged (layout differs)" if i == 0 else None)
    wmax = float(max(c["w_left_m"].max(), c["w_right_m"].max()))
    ax2.set_ylim(-wmax - 3.0, wmax + 3.0)
    ax2.set_xlabel("s [m]")
    ax2.set_ylabel("d [m] (left +)")
    ax2.legend(loc="upper right", fontsize=8, ncol=5)
    if q:
        ax2.set_title(f"residual {q.get('residual_m', np.nan):.2f} m, border residual "
                      f"{q.get('border_residual_m', np.nan):.3f} m, spread {q.get('spread_m', np.nan):.3f} m, "
                      f"RMSE vs CL {q.get('rmse_cl_m', np.nan):.2f} m", fontsize=9)
    return save_figure(fig, out_png, dpi=130)


def _closed(a: np.ndarray) -> np.ndarray:
    return np.r_[a, a[:1]]
