"""Build one track's expert line: session → selection → cleaning → registration → averaging → files."""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import racebench
from racebench.dataset.averaging import Average, LapLine, fit_lap, robust_average
from racebench.dataset.choices import LOSS_CHOICES
from racebench.dataset.cleaning import CleanLap, clean_lap, path_length
from racebench.dataset.model import Session
from racebench.dataset.quality import line_errors, mc_line
from racebench.dataset.registration import ReferenceLine, Registration, register, register_corridor
from racebench.dataset.selection import Selection, SelectionRules, select_laps
from racebench.errors import InputError
from racebench.track import Track


@dataclass(frozen=True)
class BuildOptions:
    """Everything that shapes a build (recorded in the dataset metadata)."""

    keep: str = "raw"
    """``raw``: only raw position fixes; ``all``: also the interpolated points."""
    scale: str = "free"
    """``free``: estimate σ; ``fixed``: σ = the source's units."""
    loss: str = "auto"
    """``centerline``, ``corridor`` or ``auto`` (see :func:`choose_loss`)."""
    step_m: float = 2.0
    margin_m: float = 0.0
    """Keep the expert line this far inside the borders."""
    smooth_m: float = 40.0
    """Smoothing cutoff: waves of d(s) shorter than this are damped (sampling artefacts)."""
    displacement_m: float = 150.0
    """Cutoff of the displacement that moves the line into the corridor (0: clip instead)."""
    max_residual_m: float = 6.0
    """A mean distance to the centre line above this means the telemetry is not of this track."""
    lap_residual_factor: float = 2.0
    """A lap whose residual exceeds this × the median lap (and the median + 1.5 m) is dropped."""
    path_tolerance: float = 0.1
    """A lap whose path length is off the median lap by more than this share is dropped."""
    rules: SelectionRules = SelectionRules()
    driver: str | None = None
    session: str = "Race"
    mc_width_m: float | None = None
    """Vehicle width of the min-curvature line the quality table compares with (None: TUM's line)."""


@dataclass
class Candidate:
    """One registration loss carried through to the averaged line."""

    registration: Registration
    lines: list[LapLine]
    average: Average


@dataclass
class TrackBuild:
    track: Track
    session: Session
    selection: Selection
    laps: dict[int, CleanLap]
    candidates: dict[str, Candidate]
    chosen: str
    quality: dict
    warnings: list[str] = field(default_factory=list)

    @property
    def result(self) -> Candidate:
        return self.candidates[self.chosen]


def choose_loss(candidates: dict[str, Candidate]) -> str:
    """``corridor`` if it lowers the border residual without widening the lap-to-lap spread by
    more than 10 % (+1 cm); else ``centerline``."""
    cl, co = candidates["centerline"], candidates["corridor"]
    better_border = co.registration.border_residual_m < cl.registration.border_residual_m
    spread_ok = co.average.mean_spread_m <= 1.1 * cl.average.mean_spread_m + 0.01
    return "corridor" if better_border and spread_ok else "centerline"


def build_track(session: Session, track: Track, options: BuildOptions = BuildOptions(),
                progress: Callable[[str], None] | None = None) -> TrackBuild:
    """Run the pipeline for one session on one track (nothing is written)."""
    say = progress or (lambda _msg: None)
    warnings: list[str] = []
    say("selecting laps")
    sel = select_laps(session.timing, options.rules, options.driver)
    say(f"loading {len(sel.laps)} laps of {sel.driver}")
    laps: dict[int, CleanLap] = {}
    for lap in list(sel.laps):
        try:
            laps[lap] = clean_lap(session.load_lap(sel.driver, lap), options.keep, session.units_m)
        except InputError as exc:
            sel.reject(lap, str(exc))
            warnings.append(f"lap {lap} skipped: {exc}")
    _drop_odd_lengths(laps, sel, options.path_tolerance, warnings)
    _need_laps(laps, sel, track, options)

    say("registering")
    ref = ReferenceLine(track)
    pts = {lap: c.xy for lap, c in laps.items()}
    reg = _register_with_outliers(ref, pts, laps, sel, session, track, options, warnings)
    _need_laps(laps, sel, track, options)
    pts = {lap: c.xy for lap, c in laps.items()}
    regs = {"centerline": reg, "corridor": register_corridor(ref, pts, reg.transform, scale=options.scale)}

    say("averaging")
    candidates = {}
    for name, r in regs.items():
        lines = []
        for lap, p in pts.items():
            try:
                lines.append(fit_lap(track, lap, r.transform.apply(p)))
            except InputError as exc:
                warnings.append(f"lap {lap} ({name} registration) skipped: {exc}")
        candidates[name] = Candidate(r, lines, robust_average(
            track, lines, options.margin_m, cutoff_m=options.smooth_m,
            displacement_cutoff_m=options.displacement_m))
    chosen = choose_loss(candidates) if options.loss == "auto" else options.loss
    if chosen not in candidates:
        raise InputError(f"loss must be one of {', '.join(LOSS_CHOICES)} (got '{options.loss}')")
    fitted = {ln.lap for ln in candidates[chosen].lines}
    for lap in [lap for lap in sel.laps if lap not in fitted]:
        sel.reject(lap, "could not be projected onto the track (see warnings)")
        laps.pop(lap, None)
    for lap, why in candidates[chosen].average.rejected.items():
        sel.reject(lap, why)
        laps.pop(lap, None)
    quality = _quality(track, sel, candidates, chosen, options)
    return TrackBuild(track=track, session=session, selection=sel, laps=laps, candidates=candidates,
                      chosen=chosen, quality=quality, warnings=warnings)


def _drop_odd_lengths(laps: dict[int, CleanLap], sel: Selection, tol: float, warnings: list[str]) -> None:
    """Laps whose path is much shorter or longer than the others: frozen or missing positions."""
    if len(laps) < 3:
        return
    lengths = {lap: path_length(c.xy) for lap, c in laps.items()}
    med = float(np.median(list(lengths.values())))
    for lap, length in lengths.items():
        if abs(length / med - 1.0) > tol:
            why = (f"{laps[lap].file}: path length {length / med:.0%} of the median lap "
                   f"(frozen, missing or off-track positions)")
            sel.reject(lap, why)
            warnings.append(f"lap {lap} skipped: {why}")
            del laps[lap]


def _need_laps(laps: dict, sel: Selection, track: Track, options: BuildOptions) -> None:
    if len(laps) < options.rules.min_laps:
        reasons = "; ".join(f"lap {k}: {v}" for k, v in sorted(sel.rejected.items()))
        raise InputError(f"track {track.name}: only {len(laps)} usable laps of {sel.driver} "
                         f"(need {options.rules.min_laps}); rejected: {reasons}")


def _register_with_outliers(ref, pts, laps, sel, session, track, options, warnings) -> Registration:
    """Register, drop laps that do not fit like the others, register again; check the residual."""
    reg = register(ref, pts, units_m=session.units_m, scale=options.scale)
    for _ in range(2):
        med = float(np.median(list(reg.lap_residual_m.values())))
        limit = max(options.lap_residual_factor * med, med + 1.5)
        bad = [lap for lap, r in reg.lap_residual_m.items() if r > limit]
        if not bad or len(pts) - len(bad) < options.rules.min_laps:
            break
        for lap in bad:
            why = (f"{laps[lap].file}: registration residual {reg.lap_residual_m[lap]:.2f} m, "
                   f"above {limit:.2f} m (median lap {med:.2f} m)")
            sel.reject(lap, why)
            warnings.append(f"lap {lap} skipped: {why}")
            del laps[lap], pts[lap]
        reg = register(ref, pts, units_m=session.units_m, scale=options.scale)
    if reg.residual_m > options.max_residual_m or reg.share_trimmed > 0.25:
        raise InputError(
            f"track {track.name}: registration residual {reg.residual_m:.1f} m (limit "
            f"{options.max_residual_m:.1f} m), {reg.share_trimmed:.0%} of the points far off the "
            f"track: the telemetry in {session.location} does not match {track.source or track.name} "
            f"(another circuit?)")
    return reg


def _quality(track: Track, sel: Selection, candidates: dict[str, Candidate], chosen: str,
             options: BuildOptions) -> dict:
    best = candidates[chosen]
    mc, mc_source = mc_line(track, options.mc_width_m)
    m = best.average.measured
    rmse_cl, mae_cl = line_errors(best.average.d_m[m], 0.0)
    rmse_mc, mae_mc = line_errors(best.average.d_m[m], mc[m]) if mc is not None else (None, None)
    tf = best.registration.transform
    q = {
        "track": track.name.removeprefix("tum:"), "driver": sel.driver,
        "laps": f"{len(sel.laps)}/{len(sel.rejected)}", "loss": chosen,
        "theta_deg": float(np.rad2deg(tf.theta_rad)), "scale": tf.scale,
        "residual_m": best.registration.residual_m,
        "border_residual_m": best.registration.border_residual_m,
        "share_points_outside": best.registration.share_outside,
        "share_expert_outside": best.average.share_outside,
        "share_bridged": best.average.share_bridged,
        "bridged_sections_m": best.average.bridged_sections(track.s_m),
        "share_points_trimmed": best.registration.share_trimmed,
        "spread_m": best.average.mean_spread_m,
        "spread_p95_m": float(np.nanpercentile(best.average.spread_m, 95)),
        "rmse_cl_m": rmse_cl, "mae_cl_m": mae_cl, "rmse_mc_m": rmse_mc, "mae_mc_m": mae_mc,
        "mc_line": mc_source,
        "losses": {},
    }
    for name, c in candidates.items():
        r = c.registration
        q["losses"][name] = {"residual_m": r.residual_m, "border_residual_m": r.border_residual_m,
                             "share_points_outside": r.share_outside, "share_trimmed": r.share_trimmed,
                             "spread_m": c.average.mean_spread_m, "share_bridged": c.average.share_bridged,
                             "share_expert_outside": c.average.share_outside,
                             "theta_deg": float(np.rad2deg(r.transform.theta_rad)), "scale": r.transform.scale}
    return q


def dataset_payload(build: TrackBuild, options: BuildOptions) -> tuple[dict, dict, dict]:
    """(line columns, metadata, lap points) for :func:`racebench.dataset.files.write_dataset`."""
    track, best, ses, sel = build.track, build.result, build.session, build.selection
    x_race, y_race = track.to_cartesian(track.s_m, best.average.d_m)
    columns = {
        "s_m": track.s_m, "x_m": track.x_m, "y_m": track.y_m, "kappa_radpm": track.kappa_radpm,
        "w_left_m": track.w_left_m, "w_right_m": track.w_right_m, "d_m": best.average.d_m,
        "d_spread_m": best.average.spread_m, "n_laps": best.average.n_laps,
        "measured": best.average.measured.astype(float),
        "x_race_m": x_race, "y_race_m": y_race,
    }
    used = [ln for ln in best.lines if ln.lap in sel.laps]
    lap_pts = {"lap": [], "x_m": [], "y_m": [], "s_m": [], "d_m": []}
    for ln in used:
        xy = best.registration.transform.apply(build.laps[ln.lap].xy)
        for key, vals in (("lap", np.full(len(xy), ln.lap)), ("x_m", xy[:, 0]), ("y_m", xy[:, 1]),
                          ("s_m", ln.s_m), ("d_m", ln.d_m)):
            lap_pts[key].append(vals)
    lap_pts = {k: np.concatenate(v) if v else np.zeros(0) for k, v in lap_pts.items()}
    meta = {
        "track_length_m": track.length_m, "step_m": track.step_m, "n_points": track.n_points,
        "reference_line": track.source,
        "source": ses.source, "location": ses.location, "season": ses.season, "event": ses.event,
        "session": ses.session, "driver": sel.driver, "stint": sel.stint, "units_m": ses.units_m,
        "laps_used": sorted(sel.laps),
        "laps_rejected": {str(k): v for k, v in sorted(sel.rejected.items())},
        "selection": {"rules": options.rules.__dict__, "checks": sel.checks, "candidates": sel.candidates,
                      "pace_s": {str(k): v for k, v in sel.pace_s.items()}},
        "cleaning": {"keep": options.keep, "laps": {str(k): {"points": c.n_points, "raw_fixes": c.n_raw,
                                                               "duplicates": c.n_duplicates, "kept": c.kept,
                                                               "used_points": len(c.x)}
                                                      for k, c in sorted(build.laps.items())}},
        "registration": {"chosen": build.chosen, "scale_mode": options.scale,
                         "transform": best.registration.transform.as_dict(),
                         **{name: c.registration.summary() for name, c in build.candidates.items()}},
        "quality": build.quality,
        "notes": ses.notes, "warnings": build.warnings,
        "options": {k: v for k, v in options.__dict__.items() if k != "rules"},
        "built": {"racebench": racebench.__version__,
                  "at": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")},
    }
    return columns, meta, lap_pts


def build_and_write(name: str, source, location: str, options: BuildOptions = BuildOptions(),
                    out=None, progress: Callable[[str], None] | None = None):
    """Build the expert line of TUM circuit ``name`` from a telemetry source and write its files.

    Returns (path of the line file, the :class:`TrackBuild`).
    """
    from racebench.dataset.files import write_dataset
    from racebench.tumdb import load_track

    say = progress or (lambda msg: None)
    say("loading track and session")
    track = load_track(name, options.step_m)
    ses = source.session(name, location, session=options.session, driver=options.driver)
    result = build_track(ses, track, options, progress=say)
    columns, meta, laps = dataset_payload(result, options)
    return write_dataset(name, columns, meta, laps, out), result
