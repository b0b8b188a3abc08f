"""PNG of driven laps against the planned line, with the lateral error along the run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racebench.bridge.drive import DriveResult
from racebench.track import Track


def plot_drive(result: DriveResult, path: Path | str, title: str = "", track: Track | None = None) -> Path:
    """Left: the planned line(s), the borders (the track's if given, else drawn from the line's
    d_left/d_right room along its own normal: approximate) and every driven lap; right: lateral
    error over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, (ax, ax_e) = plt.subplots(1, 2, figsize=(14, 6), gridspec_kw={"width_ratios": [1.3, 1]})
    for k, msg in enumerate(result.lines):
        c = msg.columns
        x, y, psi = c["x_m"], c["y_m"], c["psi_rad"]
        nx, ny = -np.sin(psi), np.cos(psi)
        if k == 0 and track is not None:
            for b, lab in zip(track.borders(), ("borders", None)):
                ax.plot(np.r_[b[:, 0], b[0, 0]], np.r_[b[:, 1], b[0, 1]], color="0.3", lw=0.8, label=lab)
        elif k == 0:
            for room, sign in ((c["d_left_m"], 1.0), (c["d_right_m"], -1.0)):
                bx, by = x + sign * room * nx, y + sign * room * ny
                ax.plot(np.r_[bx, bx[0]], np.r_[by, by[0]], color="0.3", lw=0.8,
                        label="borders (approx.)" if sign > 0 else None)
        ax.plot(np.r_[x, x[0]], np.r_[y, y[0]], "k--", lw=1.0, label=f"planned line {k + 1}" if len(result.lines) > 1
                else "planned line")
    tr = result.trace
    cmap = plt.get_cmap("viridis")
    n_laps = max(int(tr["lap"].max()) + 1, 1) if len(tr["lap"]) else 1
    for lap in range(n_laps):
        sel = tr["lap"] == lap
        ax.plot(tr["x_m"][sel], tr["y_m"][sel], lw=0.8, color=cmap(lap / max(n_laps - 1, 1)),
                label="driven laps" if lap == 0 else None)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "driven laps vs planned line")
    ax_e.plot(tr["t_s"], tr["lat_err_m"], lw=0.7)
    ax_e.set_xlabel("t [s]")
    ax_e.set_ylabel("lateral error [m] (left +)")
    s = result.summary()
    if s:
        ax_e.set_title(f"{s['laps']} laps: {s['lap_time_mean_s']:.3f} ± {s['lap_time_std_s']:.3f} s, "
                       f"|e| {s['lat_err_mean_m']:.3f} ± {s['lat_err_std_m']:.3f} m"
                       + (f" — {result.aborted}" if result.aborted else ""), fontsize=9)
    ax_e.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
