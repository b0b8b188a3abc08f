"""PNG plots: a track with its borders and lines (and their curvature), speed profiles, convergence curves."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from racebench.figures import save_figure  # noqa: E402
from racebench.raceline import Raceline  # noqa: E402
from racebench.track import Track  # noqa: E402


def plot_track(track: Track, path: Path | str, lines: dict[str, np.ndarray] | None = None) -> Path:
    """Borders, reference line and every named line d(s) (default: the track's own lines)."""
    lines = track.lines if lines is None else lines
    left, right = track.borders()
    fig, ax = plt.subplots(figsize=(9, 8))
    ax.fill(np.r_[left[:, 0], right[::-1, 0]], np.r_[left[:, 1], right[::-1, 1]], color="0.92", lw=0)
    ax.plot(*np.vstack([left, left[:1]]).T, color="0.3", lw=0.8, label="borders")
    ax.plot(*np.vstack([right, right[:1]]).T, color="0.3", lw=0.8)
    ax.plot(np.r_[track.x_m, track.x_m[0]], np.r_[track.y_m, track.y_m[0]], "--", color="0.5", lw=0.7,
            label="reference line")
    for i, (name, d) in enumerate(lines.items()):
        x, y = track.to_cartesian(track.s_m, d)
        ax.plot(np.r_[x, x[0]], np.r_[y, y[0]], label=name, **_style(i, name))
    ax.plot(track.x_m[0], track.y_m[0], "k>", ms=8, label="start")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{track.name}: {track.length_m:.0f} m, {track.n_points} points @ {track.step_m:.2f} m")
    ax.legend(loc="best", fontsize=8)
    return save_figure(fig, path, dpi=130)


SEED_COLORS = {"cl": "tab:gray", "mc": "tab:blue", "gt": "tab:red", "f1nn": "tab:green",
               "tum-raceline": "tab:purple", "shortest": "tab:brown"}
_DASHES = ["-", "--", "-.", ":"]


def seed_color(label: str) -> str:
    """One colour per seed in every figure (label ``"mc (81.2 s)"`` → the colour of ``mc``)."""
    name = label.split(" ", 1)[0]
    if name in SEED_COLORS:
        return SEED_COLORS[name]
    palette = plt.get_cmap("tab20").colors
    return matplotlib.colors.to_hex(palette[sum(map(ord, name)) % len(palette)])


def _style(i: int, label: str) -> dict:
    """Colour by seed; dashes and widths differ so that lines that coincide stay visible."""
    return {"color": seed_color(label), "ls": _DASHES[i % len(_DASHES)], "lw": 1.6 - 0.3 * (i % 4)}


def plot_sweep(series: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]], path: Path | str, xlabel: str,
               title: str = "") -> Path:
    """A setup sweep: one panel per metric (lap time, iterations, ...), one line per seed.

    ``series``: ``{metric label: {seed label: (values of the varied field, metric)}}``."""
    fig, axes = plt.subplots(len(series), 1, figsize=(7, 2.8 * len(series) + 0.6), sharex=True, squeeze=False)
    for ax, (metric, lines) in zip(axes[:, 0], series.items()):
        for i, (label, (x, y)) in enumerate(lines.items()):
            order = np.argsort(x)
            ax.plot(np.asarray(x)[order], np.asarray(y)[order], marker="o", ms=4, label=label, **_style(i, label))
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
    axes[0, 0].set_title(title)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel(xlabel)
    return save_figure(fig, path, dpi=130)


def plot_speed_profiles(profiles: dict[str, tuple[np.ndarray, np.ndarray]], path: Path | str,
                        title: str = "") -> Path:
    """v(s) of several runs: ``{label: (s_m, v_mps)}``."""
    fig, ax = plt.subplots(figsize=(10, 4))
    for i, (label, (s, v)) in enumerate(profiles.items()):
        ax.plot(s, np.asarray(v) * 3.6, label=label, **_style(i, label))
    ax.set_xlabel("s [m]")
    ax.set_ylabel("v [km/h]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=130)


def plot_convergence(histories: dict[str, "object"], path: Path | str, title: str = "",
                     iteration: str = "IPOPT iteration") -> Path:
    """Per-iteration objective and infeasibilities (the panels that have data): ``{label: DataFrame}``."""
    panels = [(c, t) for c, t in [("objective", "objective"), ("inf_pr", "primal infeasibility"),
                                  ("inf_du", "dual infeasibility"), ("dkappa_max_radpm", "max |Δκ| [rad/m]")]
              if any(c in h for h in histories.values())]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.7 * len(panels), 4), squeeze=False)
    for ax, (col, name) in zip(axes[0], panels):
        for i, (label, h) in enumerate(histories.items()):
            if col in h:
                it = h["iteration"] if "iteration" in h else np.arange(len(h))
                ax.plot(it, h[col], label=label, **_style(i, label))
        ax.set_xlabel(iteration)
        ax.set_title(name)
        if col != "objective":
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path, dpi=100)


def plot_lines(track: Track, lines: dict[str, np.ndarray], path: Path | str, *,
               title: str | None = None, zoom_s_m: tuple[float, float] | None = None) -> Path:
    """Write a PNG: the track (borders, reference line) with each line, and κ(s) of each line.

    ``lines`` maps a label to d(s) on the track grid (``track.lines`` fits as it is);
    ``zoom_s_m`` = (s0, s1) also draws that stretch enlarged.
    """
    n_rows = 3 if zoom_s_m else 2
    fig, axes = plt.subplots(n_rows, 1, figsize=(10, 4.5 * n_rows),
                             gridspec_kw={"height_ratios": [3] + [2] * (n_rows - 1)})
    left, right = track.borders()
    xy = {label: Raceline(track, np.asarray(d, float)).xy for label, d in lines.items()}

    def layout(ax, mask):
        for b in (left, right):
            ax.plot(*_closed(b, mask), color="0.3", lw=0.8)
        ax.plot(*_closed(np.column_stack([track.x_m, track.y_m]), mask), color="0.6", lw=0.6, ls="--",
                label="reference")
        for i, (label, pts) in enumerate(xy.items()):
            ax.plot(*_closed(pts, mask), label=label, **_style(i, label))
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")

    layout(axes[0], np.ones(track.n_points, bool))
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title or track.name)
    ax_k = axes[-1]
    for i, (label, d) in enumerate(lines.items()):
        ax_k.plot(track.s_m, Raceline(track, np.asarray(d, float)).kappa_radpm, label=label, **_style(i, label))
    ax_k.set_xlabel("s (m)")
    ax_k.set_ylabel("κ (rad/m)")
    ax_k.legend(loc="best", fontsize=8)
    if zoom_s_m:
        s0, s1 = zoom_s_m
        mask = (track.s_m >= s0) & (track.s_m <= s1)
        layout(axes[1], mask)
        axes[1].set_title(f"s = {s0:.0f} … {s1:.0f} m")
        ax_k.set_xlim(s0, s1)
    return save_figure(fig, path, dpi=110)


def _closed(points: np.ndarray, mask: np.ndarray):
    if mask.all():
        points = np.vstack([points, points[:1]])
    else:
        points = points[mask]
    return points[:, 0], points[:, 1]


def plot_boxes(groups: dict[str, "np.ndarray"], path: Path | str, ylabel: str, title: str = "") -> Path:
    """One box per group (``{label: values over tracks}``), the values themselves drawn on top."""
    labels = list(groups)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(labels) + 2), 4.2))
    data = [np.asarray(groups[k], float)[np.isfinite(np.asarray(groups[k], float))] for k in labels]
    box = ax.boxplot(data, patch_artist=True, showmeans=True)
    ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20, ha="right", fontsize=8)
    for patch, label in zip(box["boxes"], labels):
        patch.set_facecolor(seed_color(label))
        patch.set_alpha(0.35)
    for i, values in enumerate(data, start=1):
        ax.plot(np.full(len(values), i) + np.linspace(-0.08, 0.08, len(values)) if len(values) > 1
                else np.full(len(values), i), values, "k.", ms=4)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, path, dpi=130)


def plot_lines_speed(panels: dict[str, dict], path: Path | str, title: str = "",
                     borders: tuple[np.ndarray, np.ndarray] | None = None) -> Path:
    """One panel per seed: its seed line (dashed) and the optimum it led to, coloured by speed.

    ``panels``: ``{label: {"seed": (x, y) or None, "line": (x, y), "v_mps": v}}``; ``borders``: the
    track's (left, right) border points, drawn where given. The colour scale is shared.

    Laid out by hand (fixed margins, the colour bar in its own column): matplotlib's constrained
    layout measured every tick label again and took half of the figure's time."""
    from matplotlib.collections import LineCollection

    n = len(panels)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 5.0 * rows), squeeze=False)
    fig.subplots_adjust(left=0.07, right=0.86, bottom=0.65 / (5.0 * rows), top=1 - 0.9 / (5.0 * rows),
                        wspace=0.25, hspace=0.3)
    speeds = [np.asarray(p["v_mps"], float) * 3.6 for p in panels.values() if p.get("v_mps") is not None]
    lo = min(float(v.min()) for v in speeds) if speeds else 0.0
    hi = max(float(v.max()) for v in speeds) if speeds else 1.0
    norm = plt.Normalize(lo, hi if hi > lo else lo + 1.0)
    mappable = None
    for ax, (label, p) in zip(axes.flat, panels.items()):
        if borders is not None:
            for b in borders:
                ax.plot(*np.vstack([b, b[:1]]).T, color="0.3", lw=0.7)
        if p.get("seed") is not None:
            sx, sy = p["seed"]
            ax.plot(np.r_[sx, sx[:1]], np.r_[sy, sy[:1]], "--", color=seed_color(label), lw=1.0, label="seed line")
        x, y = (np.asarray(a, float) for a in p["line"])
        if p.get("v_mps") is not None:
            pts = np.column_stack([np.r_[x, x[:1]], np.r_[y, y[:1]]])
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            lc = LineCollection(segs, cmap="viridis", norm=norm, lw=2.0)
            lc.set_array(np.asarray(p["v_mps"], float) * 3.6)
            mappable = ax.add_collection(lc)
        else:
            ax.plot(np.r_[x, x[:1]], np.r_[y, y[:1]], color="k", lw=1.5)
        ax.plot([], [], color="tab:green", lw=2.0, label="optimum (speed colour)")
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(loc="best", fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    if mappable is not None:
        fig.colorbar(mappable, cax=fig.add_axes((0.89, 0.15, 0.018, 0.7)), label="v [km/h]")
    fig.suptitle(title)
    return save_figure(fig, path, dpi=80, tight=False)
