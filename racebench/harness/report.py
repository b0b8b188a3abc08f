"""``bench report``: the study's tables, figures and a Markdown/LaTeX report from a run folder.

Reads only what a run stored (``runs/*.json`` rows, ``lines/<key>.parquet``,
``lines/<key>.seed.parquet``, ``history/<key>.parquet``); nothing is solved again. The statistics
are in :mod:`racebench.harness.stats`; this module formats them. The same files give the same
``report.md`` and ``tables.tex`` byte for byte (no clock time enters them).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from racebench.errors import Notice
from racebench.harness import stats
from racebench.harness.results import ResultStore, atomic_write_bytes
from racebench.vehicle import split_variant

STUDY = "Efficient Trajectory Optimization for Autonomous Racing via Formula-1 Data-Driven Initialization"
STUDY_TABLE_II = {
    "cl": {"iterations": (521.6, 149.0), "solve_time_s": (149.5, None), "init_time_s": (None, None),
           "lap_time_s": (85.2, None)},
    "mc": {"iterations": (483.1, 112.1), "solve_time_s": (136.2, None), "init_time_s": (121.4, None),
           "lap_time_s": (85.2, None)},
    "f1nn": {"iterations": (434.5, 103.1), "solve_time_s": (123.4, None), "init_time_s": (0.63, None),
             "lap_time_s": (85.2, None)},
    "gt": {"iterations": (400.1, 67.6), "solve_time_s": (112.3, None), "init_time_s": (None, None),
           "lap_time_s": (85.2, None)},
}
"""The study's published Table II (theirs: their machine, their solver set-up); lap times are
"about 85.2 s" for every seed. Shown only beside rows of :data:`STUDY_SOLVER`."""
STUDY_SOLVER = "mintime"
"""The solver the study's Table II measured (IPOPT on the minimum-time problem)."""
STUDY_TABLE_I = {"cl": ((3.07, 0.61), (2.57, 0.55)), "mc": ((3.12, 0.72), (2.57, 0.61)),
                 "f1nn": ((3.02, 0.69), (2.45, 0.63))}
"""The study's published Table I: (RMSE, MAE) [m] of the seed lines against the expert line, mean ± std."""
NAMES = {"cl": "CL", "mc": "MC", "f1nn": "F1-NN", "gt": "GT"}
ORDER = ["cl", "mc", "f1nn", "gt"]
"""The study's row order; other initializers follow by name."""


MODE_ORDER = ["geometry", "full"]
"""The study's seed mode first."""


def _order(init: str) -> tuple:
    return (ORDER.index(init), "") if init in ORDER else (len(ORDER), str(init))


def _mode_order(mode: str) -> tuple:
    return (MODE_ORDER.index(mode), "") if mode in MODE_ORDER else (len(MODE_ORDER), str(mode))
HELD_OUT_COLUMNS = ("seed_checkpoint", "seed_fold")
"""Row columns that say which checkpoint made a learned line (f1nn: the fold that held the track out)."""
METRIC_LABELS = {"iterations": "iterations", "solve_time_s": "opt. time [s]", "init_time_s": "gen. time [s]",
                 "total_time_s": "total [s]", "lap_time_s": "lap time [s]"}
METRIC_FORMATS = {"iterations": ".1f", "solve_time_s": ".2f", "init_time_s": ".3f", "total_time_s": ".2f",
                  "lap_time_s": ".3f"}


@dataclass
class Report:
    """Everything ``bench report`` shows and writes (see :func:`build_report`)."""

    run_dir: Path
    out: Path
    baseline: str
    frame: pd.DataFrame
    table2: pd.DataFrame
    errors: pd.DataFrame
    table1: pd.DataFrame
    warnings: list[str] = field(default_factory=list)
    table1_note: str = ""
    """Why Table I is empty ('' where it has rows)."""
    plots: list[Path] = field(default_factory=list)
    markdown: str = ""
    latex: str = ""

    @property
    def with_study(self) -> bool:
        """The study's Table II is shown only where this run has rows of its solver."""
        return STUDY_SOLVER in set(self.frame.solver)

    @property
    def references(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys([self.baseline, "mc"]))

    def markers(self) -> dict[str, str]:
        return {ref: mark for ref, mark in zip(self.references, ("†", "‡"))}


PACKED_COLUMNS = {"line": ("s_m", "x_m", "y_m", "d_m", "vx_mps"), "seed": ("s_m", "x_m", "y_m", "d_m")}
"""The line columns the report reads (optimized line, seed line); :func:`pack` keeps only these
(x, y, v as float32: they only draw figures)."""


def pack(run_dir: Path | str, dest: Path | str, solutions: bool = False) -> int:
    """A slim copy of a run folder with everything the report reads and nothing else: the plan,
    the rows, the convergence histories and the report's line columns (no CSV copies), so a run
    can be committed beside its report and ``bench report DEST`` gives the same tables.
    ``solutions`` also copies the stored solvers' states (``lines/*.solution.npz``, what ``warm``
    starts from; the report does not read them). Returns the bytes written."""
    import shutil

    src, dest = Path(run_dir), Path(dest)
    written = 0
    for sub in ("runs", "history"):
        for f in sorted((src / sub).glob("*")):
            (dest / sub).mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, dest / sub / f.name)
            written += f.stat().st_size
    if (src / "plan.json").is_file():
        shutil.copyfile(src / "plan.json", dest / "plan.json")
    for f in sorted((src / "lines").glob("*.parquet")):
        cols = PACKED_COLUMNS["seed" if f.name.endswith(".seed.parquet") else "line"]
        frame = pd.read_parquet(f)
        out = dest / "lines" / f.name
        out.parent.mkdir(parents=True, exist_ok=True)
        frame = frame[[c for c in cols if c in frame]]
        # s and d feed Table I at full precision; x, y and v only the figures
        frame = frame.astype({c: "float32" for c in frame if c not in ("s_m", "d_m")})
        frame.to_parquet(out, index=False, compression="zstd")
        written += out.stat().st_size
    for f in sorted((src / "lines").glob("*.solution.npz")) if solutions else ():
        shutil.copyfile(f, dest / "lines" / f.name)
        written += f.stat().st_size
    return written


def load_frame(store: ResultStore) -> pd.DataFrame:
    """The run's rows (sorted by run key, so the order never depends on the file system)."""
    frame = pd.DataFrame(store.rows())
    if frame.empty:
        return frame
    return stats.with_seed_mode(frame.sort_values("run_key").reset_index(drop=True))


def timing_warnings(frame: pd.DataFrame) -> list[str]:
    """Timings that mix hosts or worker counts are not comparable."""
    out = []
    for col, what in (("machine", "hosts"), ("workers", "worker counts")):
        values = frame.loc[frame.status == "ok", col].dropna().unique() if col in frame else []
        if len(values) > 1:
            out.append(f"the timings mix {what} ({', '.join(map(str, sorted(map(str, values))))}): "
                       f"compare times only within one")
    return out


def build_report(run_dir: Path | str, out: Path | str | None = None, baseline: str = "cl", plots: bool = True,
                 track_loader: Callable | None = None) -> Report:
    """Read a run folder and make its tables, figures and texts (nothing is written but the PNGs).

    ``track_loader(track, step_m)`` gives a :class:`~racebench.track.Track` for the borders in the
    line plots and for the ``gt`` line of tracks without a ``gt`` run (default: the installed track
    plugins; a track that cannot be loaded is drawn without borders)."""
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / "report"
    store = ResultStore(run_dir)
    frame = load_frame(store)
    if frame.empty:
        raise ValueError(f"{run_dir}: no runs recorded")
    loader = track_loader if track_loader is not None else _default_loader()
    warns = timing_warnings(frame)
    plan = store.read_plan() or {}
    missing = sorted(set(plan.get("keys", [])) - set(frame.run_key))
    if missing:
        warns.append(f"{len(missing)} planned runs have no row (interrupted?): finish them with bench run --resume")
    references = tuple(dict.fromkeys([baseline, "mc"]))
    table2 = stats.table_ii(frame, references=references, baseline=baseline)
    errors = seed_errors(store, frame, loader)
    table1 = stats.table_i(errors)
    rep = Report(run_dir=run_dir, out=out, baseline=baseline, frame=frame, table2=table2, errors=errors,
                 table1=table1, warnings=warns, table1_note=table1_note(frame, errors))
    if plots:
        rep.plots = write_plots(store, frame, table2, out / "plots", loader)
    rep.markdown = markdown(rep)
    rep.latex = latex(rep)
    return rep


def write_report(rep: Report) -> list[Path]:
    """report.md, tables.tex and the tables as CSV into the report folder."""
    files = {"report.md": rep.markdown, "tables.tex": rep.latex,
             "table2.csv": rep.table2.to_csv(index=False, float_format="%.6g"),
             "table1.csv": rep.errors.to_csv(index=False, float_format="%.6g")}
    out = []
    for name, text in files.items():
        atomic_write_bytes(rep.out / name, text.encode())
        out.append(rep.out / name)
    return out


# ---------------------------------------------------------------------------- Table I
def _default_loader():
    cache: dict = {}

    def load(track: str, step_m: float):
        key = (track, round(float(step_m), 6))
        if key not in cache:
            try:
                from racebench.harness.cli import registry
                from racebench.harness.planning import TrackResolver

                with warnings.catch_warnings():  # the run told its notices (a figure-eight's crossover)
                    warnings.simplefilter("ignore", Notice)
                    cache[key] = TrackResolver(registry()).load(track, float(step_m))
            except Exception:  # noqa: BLE001 - a track that cannot be loaded is drawn without borders
                cache[key] = None
        return cache[key]

    return load


def seed_errors(store: ResultStore, frame: pd.DataFrame, loader: Callable | None = None) -> pd.DataFrame:
    """RMSE and MAE [m] of each stored seed line against the expert line on its track and grid.

    The expert line is the stored seed line of the track's ``gt`` run (the same vehicle and grid),
    else the track's own ``gt`` line (``loader``). One row per track, vehicle, grid and
    initializer (the first run of each by run key: the seed line does not depend on the solver)."""
    cols = ["track", "vehicle", "step_m", "initializer", "rmse_m", "mae_m", "expert", *HELD_OUT_COLUMNS]
    if "seed_file" not in frame:
        return pd.DataFrame(columns=cols)
    seeded = frame[frame.seed_file.notna()].sort_values("run_key")
    rows = []
    for (track, vehicle, step), block in seeded.groupby(["track", "vehicle", "step_m"], sort=True):
        expert, source = None, ""
        gt = block[block.initializer == "gt"]
        if len(gt):
            expert, source = pd.read_parquet(store.row_path(gt.iloc[0], "seed_file")), "gt run"
        elif loader is not None:
            track_obj = loader(track, block.grid_m.iloc[0])
            d = getattr(track_obj, "lines", {}).get("gt") if track_obj is not None else None
            if d is not None:
                expert, source = pd.DataFrame({"s_m": track_obj.s_m, "d_m": d}), "track gt line"
        if expert is None:
            continue
        for init, runs in block.groupby("initializer", sort=True):
            if init == "gt":
                continue
            r = runs.iloc[0]
            seed = pd.read_parquet(store.row_path(r, "seed_file"))
            rmse, mae = stats.line_error(seed.d_m, expert.d_m, seed.s_m, expert.s_m)
            rows.append({"track": track, "vehicle": vehicle, "step_m": step, "initializer": init, "rmse_m": rmse,
                         "mae_m": mae, "expert": source,
                         **{c: _text(r.get(c)) for c in HELD_OUT_COLUMNS}})
    return pd.DataFrame(rows, columns=cols)


def table1_note(frame: pd.DataFrame, errors: pd.DataFrame) -> str:
    """Why Table I has no rows, in one sentence ('' where it has some)."""
    if len(errors):
        return ""
    seeded = frame[frame.seed_file.notna()] if "seed_file" in frame else frame.iloc[:0]
    if seeded.empty:
        return "Table I is empty: no run of this folder stored a seed line."
    if set(seeded.initializer) <= {"gt"}:
        return "Table I is empty: the only seed lines are the expert's own (gt), so there is nothing to score."
    return ("Table I is empty: no track of this run has an expert line to score the seed lines against "
            "(neither a gt run nor the track's own gt line; the expert lines come from Formula 1 telemetry "
            "of real circuits, so generated tracks such as builtin:* have none).")


def _text(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


# ---------------------------------------------------------------------------- cells
def _num(value, fmt: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)) or pd.isna(value):
        return "–"
    return f"{value:{fmt}}"


def _pm(mean, std, fmt: str) -> str:
    if mean is None or pd.isna(mean):
        return "–"
    return f"{mean:{fmt}} ± {_num(std, fmt)}" if not pd.isna(std) else f"{mean:{fmt}}"


def _pct(value, digits: int = 1) -> str:
    if value is None or pd.isna(value):
        return "–"
    value = round(100 * value, digits) + 0.0  # no "-0.0"
    return f"{value:+.{digits}f} %"


def _name(init: str) -> str:
    return NAMES.get(init, init)


def _mode(row) -> str:
    return row.seed_mode or "–"


def _setting(row) -> str:
    return "" if row.setting in ("", "{}") else row.setting


def table2_rows(rep: Report) -> list[dict]:
    """Table II as cells (strings), one dict per row, with the significance markers appended."""
    marks = rep.markers()
    out = []
    base = rep.baseline
    one_mode = rep.table2.seed_mode.nunique() <= 1
    for _, r in _ordered(rep.table2).iterrows():
        if not r.planned:  # skipped on every track: said under the table (skipped_note)
            continue
        cells = {"solver": r.solver, "vehicle": r.vehicle, "grid [m]": _num(r.grid_m, "g"), "setting": _setting(r),
                 "seed mode": _mode(r), "init": _name(r.initializer),
                 "success": f"{r.ok}/{r.planned}" + (f" ({100 * r.success_rate:.0f} %)" if r.planned else "")}
        for m in stats.TABLE_II_METRICS:
            if f"{m}_mean" not in r:
                continue
            mark = "".join(sym for ref, sym in marks.items() if r.get(f"sig_{m}_vs_{ref}", False))
            cells[METRIC_LABELS[m]] = _pm(r[f"{m}_mean"], r[f"{m}_std"], METRIC_FORMATS[m]) + (f" {mark}" if mark else "")
        cells["worst iter."] = _num(r.get("iterations_max"), ".0f")
        cells["worst total [s]"] = _num(r.get("total_time_s_max"), ".2f")
        for m, short, digits in (("iterations", "iter.", 1), ("total_time_s", "total", 1), ("lap_time_s", "lap", 2)):
            if one_mode:  # one seed mode: the two references are one
                cells[f"Δ{short} vs {_name(base)}"] = _pct(r.get(f"rel_{m}_vs_{base}"), digits)
                continue
            cells[f"Δ{short} vs {_name(base)} geometry"] = _pct(r.get(f"rel_{m}_vs_{base}_geometry"), digits)
            cells[f"Δ{short} vs {_name(base)} same mode"] = _pct(r.get(f"rel_{m}_vs_{base}"), digits)
        out.append(cells)
    return _drop_empty(out)


def _drop_empty(rows: list[dict], keep=("solver", "vehicle", "init", "success")) -> list[dict]:
    """Columns with no value in any row ("–" everywhere: iterations of a solver without any) are left out."""
    empty = {c for c in (rows[0] if rows else {}) if c not in keep and all(r[c] in ("–", "") for r in rows)}
    return [{k: v for k, v in r.items() if k not in empty} for r in rows]


def skipped_note(rep: Report) -> str:
    """The seeds left out of Table II since every track of a row's group skipped them, with a reason."""
    never = rep.table2[rep.table2.planned == 0]
    if never.empty:
        return ""
    skipped = rep.frame[rep.frame.status == "skipped"]
    parts = []
    for init in sorted(dict.fromkeys(never.initializer), key=_order):
        reasons = skipped.loc[skipped.initializer == init, "message"].dropna()
        parts.append(f"{_name(init)} (e.g. {reasons.iloc[0]})" if len(reasons) else _name(init))
    return "Left out where every track skipped them: " + "; ".join(parts) + "."


def _ordered(table: pd.DataFrame) -> pd.DataFrame:
    """Rows in the study's order of seeds within each group (a stable, deterministic order)."""
    if table.empty:
        return table
    keys = [c for c in ("solver", "vehicle", "grid_m", "setting") if c in table]
    table = table.assign(_mode=table.seed_mode.map(_mode_order), _rank=table.initializer.map(_order))
    return table.sort_values(keys + ["_mode", "_rank"], kind="stable").drop(columns=["_mode", "_rank"])


def _drop_constant(rows: list[dict], cols=("solver", "vehicle", "grid [m]", "setting")) -> tuple[list[dict], dict]:
    """Columns with one value for all rows move to a caption (a one-solver run reads simply)."""
    const = {c: rows[0][c] for c in cols if rows and c in rows[0] and len({r[c] for r in rows}) == 1}
    return [{k: v for k, v in r.items() if k not in const} for r in rows], const


def significance_rows(rep: Report) -> list[dict]:
    """The p-values behind the markers (and against the baseline's geometry seed)."""
    out = []
    base = rep.baseline
    one_mode = rep.table2.seed_mode.nunique() <= 1
    refs = (*rep.references, *(() if one_mode else (f"{base}_geometry",)))
    for _, r in _ordered(rep.table2).iterrows():
        for m in ("iterations", "total_time_s", "solve_time_s", "lap_time_s"):
            cells = {"solver": r.solver, "seed mode": _mode(r), "init": _name(r.initializer), "metric": METRIC_LABELS[m]}
            any_p = False
            for ref in refs:
                label = f"{_name(ref)} same mode" if ref != f"{base}_geometry" else f"{_name(base)} geometry"
                w, t = r.get(f"p_wilcoxon_{m}_vs_{ref}"), r.get(f"p_ttest_{m}_vs_{ref}")
                any_p |= not (pd.isna(w) and pd.isna(t))
                cells[f"p vs {label} (W / t)"] = f"{_num(w, '.3g')} / {_num(t, '.3g')}"
            if any_p:
                out.append(cells)
    return out


def table1_rows(rep: Report) -> list[dict]:
    """Ours, then the study's published rows (only beside rows of ours: nothing to compare otherwise)."""
    rows = []
    for _, r in rep.table1.assign(_rank=rep.table1.initializer.map(_order)).sort_values("_rank").iterrows():
        rows.append({"init": _name(r.initializer), "tracks": str(r.tracks),
                     "RMSE [m]": _pm(r.rmse_m_mean, r.rmse_m_std, ".2f"), "MAE [m]": _pm(r.mae_m_mean, r.mae_m_std, ".2f"),
                     "who": "ours"})
    for init, (rmse, mae) in STUDY_TABLE_I.items() if rows else ():
        rows.append({"init": _name(init), "tracks": "17", "RMSE [m]": f"{rmse[0]:.2f} ± {rmse[1]:.2f}",
                     "MAE [m]": f"{mae[0]:.2f} ± {mae[1]:.2f}", "who": "theirs (study, published)"})
    return rows


def per_track_rows(rep: Report) -> list[dict]:
    return [{"track": r.track, "vehicle": r.vehicle, "grid [m]": _num(r.step_m, ".4g"), "init": _name(r.initializer),
             "RMSE [m]": _num(r.rmse_m, ".3f"), "MAE [m]": _num(r.mae_m, ".3f"), "expert": r.expert,
             "checkpoint (held out)": r.seed_checkpoint + (f", fold {r.seed_fold}" if r.seed_fold else "")}
            for _, r in rep.errors.assign(_rank=rep.errors.initializer.map(_order))
            .sort_values(["track", "vehicle", "step_m", "_rank"]).iterrows()]


def study_rows() -> list[dict]:
    rows = []
    for init, vals in STUDY_TABLE_II.items():
        cell = {"init": _name(init)}
        for m, (mean, std) in vals.items():
            fmt = ".1f" if m == "iterations" else "g"
            cell[METRIC_LABELS[m]] = "–" if mean is None else (f"{mean:{fmt}} ± {std:{fmt}}" if std is not None
                                                                else f"{mean:{fmt}}")
        cell["who"] = "theirs (study, published)"
        rows.append(cell)
    return rows


def legend(rep: Report) -> str:
    marks = rep.markers()
    parts = [f"{sym} vs {_name(ref)}" for ref, sym in marks.items()]
    return (f"Mean ± sample std across tracks over the successful runs (repetitions averaged per track first). "
            f"Markers: {', '.join(parts)} (same solver setting and seed mode): both the Wilcoxon signed-rank "
            f"test over tracks and the paired t-test give p < {stats.ALPHA:g}. Success = optimal solves / planned "
            f"runs (a failed or non-optimal solve counts against its initializer; skipped runs are not planned). "
            f"Worst = the maximum over tracks. Δ = relative change of the mean over the tracks both have, against "
            f"{_name(rep.baseline)} with the geometry seed (the study's reference) and against "
            f"{_name(rep.baseline)} in the same seed mode. Total = generation + optimization time; Δlap shows "
            f"whether the seeds reach the same lap time. A seed that failed on some tracks has its means over "
            f"fewer tracks: compare it through Δ. Δ of a time is – where the reference's mean is under "
            f"{stats.MIN_BASE_TIME_S:g} s (overhead and timer jitter, no base for a percentage: compare the "
            f"seconds).")


# ---------------------------------------------------------------------------- Markdown
def md_table(rows: list[dict]) -> str:
    if not rows:
        return "(no rows)\n"
    cols = list(rows[0])
    esc = [[str(r.get(c, "")).replace("|", "\\|") for c in cols] for r in rows]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in esc]
    return "\n".join(lines) + "\n"


def _run_facts(frame: pd.DataFrame) -> list[str]:
    facts = []
    stamps = sorted(str(t) for t in frame.get("timestamp", pd.Series(dtype=str)).dropna() if t)
    if stamps:
        facts.append(f"runs recorded from {stamps[0][:19]} to {stamps[-1][:19]} (UTC, from the rows)")
    for col, what in (("machine", "host"), ("cpu", "CPU"), ("code_version", "code version"), ("workers", "workers")):
        if col in frame:
            values = sorted({str(v) for v in frame[col].dropna() if str(v)})
            if values:
                facts.append(f"{what}: {', '.join(values)}")
    counts = frame.status.value_counts()
    facts.append("rows: " + ", ".join(f"{int(counts[s])} {s}" for s in sorted(counts.index)))
    return facts


FIGURES = [("box", "Iterations and times per seed (box plots over tracks)"),
           ("convergence", "Convergence per track (objective, primal and dual infeasibility)"),
           ("lines", "Each seed's line and the optimum it led to (speed as colour)"),
           ("speed", "Speed profiles of the optima"),
           ("sweep", "Setup sweeps (--vary): lap time and iterations against the varied field")]


def markdown(rep: Report) -> str:
    rows2, const = _drop_constant(table2_rows(rep))
    caption = ", ".join(f"{k} {v}" for k, v in const.items() if v)
    parts = [f"# Report: {rep.run_dir.name}\n",
             "Made by `bench report` from the stored results of the run folder (nothing was solved again).\n",
             "\n".join(f"- {f}" for f in _run_facts(rep.frame)) + "\n"]
    if rep.warnings:
        parts.append("\n".join(f"> **warning:** {w}" for w in rep.warnings) + "\n")
    skipped = skipped_note(rep)
    parts += ["## Table II: solver effort and lap time per seed\n",
              (f"Ours ({caption}).\n" if caption else "Ours.\n"), md_table(rows2),
              *([f"\n{skipped}\n"] if skipped else []), f"\n{legend(rep)}\n"]
    if rep.with_study:
        parts += ["\n### The study's published Table II (theirs)\n",
                  f"From *{STUDY}*: {STUDY_SOLVER}, their machine and solver set-up, geometry seed; lap times "
                  f"about 85.2 s for every seed. Not comparable in absolute times with ours.\n", md_table(study_rows())]
    parts += ["\n### Paired tests (p-values: Wilcoxon signed-rank / paired t-test, over tracks)\n",
              md_table(significance_rows(rep)),
              "\n## Table I: seed lines against the expert line\n"]
    if rep.table1_note:
        parts.append(f"{rep.table1_note}\n")
    else:
        parts += ["RMSE and MAE of d(s) of each run's stored seed line against the expert line (the `gt` seed "
                  "line on the same track and grid), mean ± sample std over tracks. `f1nn` lines come from the "
                  "checkpoint that held the track out (see the per-track table).\n", md_table(table1_rows(rep)),
                  "\n### Per track\n", md_table(per_track_rows(rep))]
    if rep.plots:
        parts.append("\n## Figures\n")
        for kind, heading in FIGURES:
            shown = [p for p in rep.plots if p.name.startswith(f"{kind}-")]
            if shown:
                parts.append(f"### {heading}\n")
            for p in shown:
                rel = p.relative_to(rep.out) if p.is_relative_to(rep.out) else p
                parts.append(f"![{p.stem}]({rel.as_posix()})\n")
    return "\n".join(parts)


# ---------------------------------------------------------------------------- LaTeX
def _tex(text: str) -> str:
    """Plain text as LaTeX (special characters escaped; ±, †, ‡, Δ as math)."""
    special = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "_": r"\_", "#": r"\#", "$": r"\$",
               "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
               "±": r"$\pm$", "†": r"$^\dagger$", "‡": r"$^\ddagger$", "Δ": r"$\Delta$", "–": "--", "·": r"$\cdot$"}
    import re

    text = "".join(special.get(ch, ch) for ch in str(text))
    return re.sub(r"(?<![\w.])-(?=\d)", r"$-$", text)  # a minus sign, not a hyphen


def tex_table(rows: list[dict], caption: str, label: str, wide: bool = False) -> str:
    """A booktabs table; ``wide``: across both columns (``table*``), scaled to the text width."""
    if not rows:
        return f"% {label}: no rows\n"
    cols = list(rows[0])
    env = "table*" if wide else "table"
    tabular = [r"\begin{tabular}{" + "l" * 2 + "r" * (len(cols) - 2) + "}", r"\toprule",
               " & ".join(_tex(c) for c in cols) + r" \\", r"\midrule"]
    tabular += [" & ".join(_tex(r[c]) for c in cols) + r" \\" for r in rows]
    tabular += [r"\bottomrule", r"\end{tabular}"]
    if wide:
        tabular = [r"\resizebox{\textwidth}{!}{%", *tabular, "}"]
    lines = [rf"\begin{{{env}}}[t]", r"\centering", r"\footnotesize", rf"\caption{{{_tex(caption)}}}",
             rf"\label{{{label}}}", *tabular, rf"\end{{{env}}}", ""]
    return "\n".join(lines)


def latex(rep: Report) -> str:
    """Booktabs tables (``\\usepackage{booktabs}``): Table II, Table I and the per-track errors."""
    rows2, const = _drop_constant(table2_rows(rep))
    rows2 = [{k: v for k, v in r.items() if not k.endswith("same mode")} for r in rows2]  # the paper's width
    caption = ", ".join(f"{k} {v}" for k, v in const.items() if v)
    per_track = [{k: v for k, v in r.items() if k != "expert"} for r in per_track_rows(rep)]
    skipped = skipped_note(rep)
    table1 = ([f"% tab:seed-errors: {rep.table1_note}\n"] if rep.table1_note else [
        tex_table(table1_rows(rep), "Seed lines against the expert line: RMSE and MAE of d(s), mean ± std over "
                  "tracks; the study's rows are theirs.", "tab:seed-errors"),
        tex_table(per_track, "Seed-line errors per track (f1nn: the checkpoint that held the track out).",
                  "tab:seed-errors-per-track")])
    return "\n".join([
        f"% bench report {rep.run_dir.name}: needs \\usepackage{{booktabs}} and \\usepackage{{graphicx}}",
        tex_table(rows2, f"Solver effort and lap time per seed ({caption}). {skipped + ' ' if skipped else ''}"
                  f"{legend(rep)}", "tab:seeds", wide=True),
        *table1,
    ])


# ---------------------------------------------------------------------------- terminal
def rich_tables(rep: Report) -> list:
    """The report's tables for the terminal (rich)."""
    from rich.markup import escape
    from rich.table import Table

    def table(title, rows, caption=None):
        t = Table(title=escape(title), title_justify="left", caption=escape(caption) if caption else None,
                  caption_justify="left")
        for col in rows[0] if rows else ["(no rows)"]:
            t.add_column(escape(col), overflow="fold")
        for r in rows:
            t.add_row(*(escape(str(v)) for v in r.values()))
        return t

    rows2, const = _drop_constant(table2_rows(rep))
    caption = ", ".join(f"{k} {v}" for k, v in const.items() if v)
    skipped = skipped_note(rep)
    out = [table(f"Table II: mean ± std across tracks, over ok runs ({caption})", rows2,
                 f"{skipped}\n{legend(rep)}" if skipped else legend(rep))]
    if rep.with_study:
        out.append(table(f"the study's published Table II (theirs, {STUDY_SOLVER})", study_rows()))
    sig = significance_rows(rep)
    if sig:
        out.append(table(f"paired against '{rep.baseline}' and 'mc' over tracks (p: Wilcoxon / t-test)", sig))
    out.append(escape(rep.table1_note) if rep.table1_note
               else table("Table I: seed lines against the expert line", table1_rows(rep)))
    return out


# ---------------------------------------------------------------------------- figures
def _stem(*parts) -> str:
    return "-".join(str(p) for p in parts if p != "").replace(":", "-").replace("/", "_").replace(" ", "_")


def _label(row, modes: int) -> str:
    return f"{row.initializer} · {row.seed_mode}" if modes > 1 and row.seed_mode else str(row.initializer)


def write_plots(store: ResultStore, frame: pd.DataFrame, table2: pd.DataFrame, folder: Path,
                loader: Callable | None = None) -> list[Path]:
    """Convergence and speed profiles per track, box plots per seed and seed mode, and each seed's
    line with its optimum coloured by speed. Returns the files, in a fixed order."""
    from racebench.harness.plots import plot_boxes, plot_convergence, plot_lines_speed, plot_speed_profiles

    out: list[Path] = []
    ok = frame[frame.success].sort_values(["track", "initializer", "seed_mode", "run_key"])
    for (track, solver, vehicle), block in ok.groupby(["track", "solver", "vehicle"], sort=True):
        modes = block.seed_mode.nunique()
        stem = _stem(track, solver, vehicle)
        title = f"{track} · {solver} · {vehicle}"
        profiles, histories = {}, {}
        for _, r in block.drop_duplicates(["initializer", "seed_mode"]).iterrows():
            label = _label(r, modes)
            if isinstance(r.get("line_file"), str):
                line = pd.read_parquet(store.row_path(r, "line_file"))
                if "vx_mps" in line:
                    profiles[f"{label} ({r.lap_time_s:.3f} s)"] = (line.s_m.to_numpy(), line.vx_mps.to_numpy())
        tried = frame[(frame.track == track) & (frame.solver == solver) & (frame.vehicle == vehicle)
                      & (frame.status != "skipped")].sort_values(["initializer", "seed_mode", "run_key"])
        for _, r in tried.drop_duplicates(["initializer", "seed_mode"]).iterrows():
            if isinstance(r.get("history_file"), str):  # failed solves too: how they went wrong
                label = _label(r, modes) + ("" if r.success else f" ({r.solver_status or r.status})")
                histories[label] = pd.read_parquet(store.row_path(r, "history_file"))
        if profiles:
            out.append(plot_speed_profiles(profiles, folder / f"speed-{stem}.png", title=title))
        if histories:
            out.append(plot_convergence(histories, folder / f"convergence-{stem}.png", title=title,
                                        iteration="IQP iteration" if solver == "mincurv" else "IPOPT iteration"))
        for mode in sorted(block.seed_mode.unique(), key=_mode_order):
            mblock = block[block.seed_mode == mode]
            panels = {}
            mblock = mblock.drop_duplicates("initializer")
            for _, r in mblock.iloc[sorted(range(len(mblock)), key=lambda i: _order(mblock.initializer.iloc[i]))].iterrows():
                if not isinstance(r.get("line_file"), str):
                    continue
                line = pd.read_parquet(store.row_path(r, "line_file"))
                seed = pd.read_parquet(store.row_path(r, "seed_file")) if isinstance(r.get("seed_file"), str) else None
                panels[f"{r.initializer} ({r.lap_time_s:.3f} s)"] = {
                    "seed": (seed.x_m.to_numpy(), seed.y_m.to_numpy()) if seed is not None else None,
                    "line": (line.x_m.to_numpy(), line.y_m.to_numpy()),
                    "v_mps": line.vx_mps.to_numpy() if "vx_mps" in line else None}
            if panels and any(p["seed"] is not None for p in panels.values()):
                trk = loader(track, r.grid_m) if loader is not None else None
                borders = trk.borders() if trk is not None else None
                out.append(plot_lines_speed(panels, folder / f"lines-{_stem(stem, mode)}.png",
                                            title=f"{title}{f' · {mode} seed' if mode else ''}: seed (dashed) "
                                                  f"and optimum (speed colour)", borders=borders))
    for metric, ylabel, name in (("iterations", "IPOPT iterations", "iterations"),
                                 ("total_time_s", "total time (generation + optimization) [s]", "total-time"),
                                 ("solve_time_s", "optimization time [s]", "solve-time")):
        per = stats.per_track(frame, metric)
        for solver, sblock in per.groupby(level="solver", sort=True):
            groups = {}
            for key, block in sblock.groupby(level=["vehicle", "grid_m", "setting", "seed_mode"], sort=True, dropna=False):
                for init in sorted(block.columns, key=_order):
                    values = block[init].dropna().to_numpy()
                    if len(values):
                        mode = key[-1]
                        groups[(_mode_order(mode), f"{init} · {mode}" if mode else str(init))] = values
            groups = {label: v for (_, label), v in sorted(groups.items(), key=lambda kv: kv[0][0])}
            if groups and sblock.notna().any().any():
                out.append(plot_boxes(groups, folder / f"box-{name}-{_stem(solver)}.png", ylabel,
                                      title=f"{solver}: {ylabel} per seed (over tracks)"))
    return out + sweep_plots(ok, folder)


SWEEP_METRICS = (("lap_time_s", "lap time [s]"), ("iterations", "iterations"), ("solve_time_s", "solve time [s]"))
"""What a sweep plot draws against the varied field (the columns a row has)."""


def sweep_plots(ok: pd.DataFrame, folder: Path) -> list[Path]:
    """Per track, solver, base vehicle and varied field of the ``--vary`` variants
    (``f1@field=value,...``): lap time, iterations and solve time against the field's value,
    one line per seed (and per value of the other varied fields)."""
    from racebench.harness.plots import plot_sweep

    if ok.empty:
        return []
    parsed = [split_variant(str(v)) for v in ok.vehicle]
    ok = ok.assign(sweep_base=[b for b, _ in parsed], sweep_values=[v for _, v in parsed])
    out: list[Path] = []
    varied = ok[[bool(v) for v in ok.sweep_values]]
    for (track, solver, base), block in varied.groupby(["track", "solver", "sweep_base"], sort=True):
        fields_ = sorted({f for v in block.sweep_values for f in v})
        for field_ in fields_:
            series: dict[str, dict] = {}
            for metric, label in SWEEP_METRICS:
                if metric not in block:
                    continue
                lines: dict[str, tuple[list, list]] = {}
                for _, r in block.sort_values("run_key").iterrows():
                    values = r.sweep_values
                    others = ", ".join(f"{k}={v:g}" for k, v in values.items() if k != field_)
                    name = _label(r, block.seed_mode.nunique()) + (f" · {others}" if others else "")
                    xs, ys = lines.setdefault(name, ([], []))
                    if field_ in values and pd.notna(r[metric]):
                        xs.append(values[field_])
                        ys.append(float(r[metric]))
                series[label] = {k: (np.array(x), np.array(y)) for k, (x, y) in lines.items() if x}
            series = {k: v for k, v in series.items() if v}
            if series:
                out.append(plot_sweep(series, folder / f"sweep-{_stem(track, solver, base, field_)}.png", field_,
                                      title=f"{track} · {solver} · {base}: sweep of {field_}"))
    return out
