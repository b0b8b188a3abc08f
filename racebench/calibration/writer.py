"""The calibrated vehicle as a TOML file the vehicle loader reads back unchanged.

Every field of the vehicle is written (fitted ones marked), and a comment block before the
tables records the fit: parameters with start value, bounds and result, the factor, the targets
with real and model lap times, the held-out circuits and the cost. Comments keep the file a
valid vehicle (the loader rejects unknown keys); the text is validated by the loader before it is
written, so a written file always loads.
"""

from __future__ import annotations

import tomllib
from datetime import datetime, timezone
from pathlib import Path

from racebench.calibration.fit import FitResult
from racebench.vehicle import OVERRIDE_KEY, Vehicle, _SCHEMA, _TYRE_SCHEMA, vehicle_from_dict


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _num(x: float) -> str:
    return repr(float(x))


def vehicle_toml(vehicle: Vehicle, header: list[str] = (), fitted_keys: dict[str, str] | None = None) -> str:
    """TOML text of ``vehicle``; ``fitted_keys`` (dotted field → note) adds a comment per field."""
    fitted_keys = fitted_keys or {}
    lines = [f"# {h}" if h else "#" for h in header]
    lines += [f"name = {_q(vehicle.name)}", f"description = {_q(vehicle.description)}",
              f"source = {_q(vehicle.source)}"]
    if vehicle.allow_outside_range:
        lines.append(f"{OVERRIDE_KEY} = [{', '.join(_q(f) for f in vehicle.allow_outside_range)}]")
    section = None
    for sec, key, attr, _ in _SCHEMA:
        if sec != section:
            lines += ["", f"[{sec}]"]
            section = sec
        note = fitted_keys.get(f"{sec}.{key}")
        lines.append(f"{key} = {_num(getattr(vehicle, attr))}" + (f"  # {note}" if note else ""))
    for axle in ("front", "rear"):
        tyre = getattr(vehicle, f"tyre_{axle}")
        lines += ["", f"[tyres.{axle}]"]
        for key, _ in _TYRE_SCHEMA:
            note = fitted_keys.get(f"tyres.{axle}.{key}")
            lines.append(f"{key} = {_num(getattr(tyre, key))}" + (f"  # {note}" if note else ""))
    return "\n".join(lines) + "\n"


def check_vehicle(vehicle: Vehicle, where: str) -> Vehicle:
    """``vehicle`` as the loader reads it back from :func:`vehicle_toml`: what is written is what
    ``bench run`` accepts, else one InputError naming ``where`` and the field."""
    return vehicle_from_dict(tomllib.loads(vehicle_toml(vehicle)), where=where)


def fit_header(result: FitResult, command: str = "") -> list[str]:
    """The comment block describing a fit."""
    h = [f"Calibrated by racebench.calibration on {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC"
         + (f": {command}" if command else ""),
         "Speed profile in the loop: point-mass QSS with mintime's tyre load sensitivity, per axle",
         "(racebench/qss_axles.py); scipy.optimize.least_squares with bounds.",
         f"race-to-qualifying factor f = {result.race_factor:g} (model lap fitted to f x fastest race lap);"
         f" prior = {result.prior:g}; cost = {result.cost:.3e}; evaluations = {result.nfev}; {result.status}",
         "fitted parameter: start -> value [low, high]"]
    for s, x0, x in zip(result.specs, result.start, result.values):
        flag = "  AT BOUND" if s.name in result.at_bound else ""
        h.append(f"  {s.name} [{s.parameter.unit}]: {x0:.4g} -> {x:.4g} [{s.low:g}, {s.high:g}]{flag}")
    h.append("fitted on: track, real lap [s], target [s], model lap [s], model/real")
    for p in result.predictions:
        h.append(_row(p))
    if result.held_out:
        h.append("held out (not fitted): track, real lap [s], target [s], model lap [s], model/real")
        h += [_row(p) for p in result.held_out]
    return h


def _row(p) -> str:
    extra = f", trace rms {p.trace_rms_mps:.2f} m/s" if p.trace_rms_mps is not None else ""
    return f"  {p.track}: {p.real_lap_s:.3f}, {p.target_lap_s:.3f}, {p.model_lap_s:.3f}, {p.ratio:.4f}{extra}"


def write_calibrated(result: FitResult, path: Path | str, name: str | None = None, command: str = "",
                     source_note: str = "", notes: list[str] = ()) -> Path:
    """Write the fitted vehicle (renamed to ``name`` if given) with its fit record, and any further
    comment ``notes`` (the grip envelope of a trace fit), to ``path``."""
    from dataclasses import replace

    veh = result.vehicle
    tracks = ", ".join(p.track for p in result.predictions)
    suffix = f" - calibrated on {tracks}"
    description = veh.description if veh.description.endswith(suffix) else (veh.description + suffix).strip(" -")
    veh = replace(veh, name=name or veh.name, description=description,
                  source=(veh.source + ("; " + source_note if source_note else "")))
    keys = {}
    for s, x in zip(result.specs, result.values):
        for k in s.parameter.toml_keys:
            keys[k] = f"fitted: {s.name} = {x:.4g} {s.parameter.unit} in [{s.low:g}, {s.high:g}]"
    path = Path(path)
    text = vehicle_toml(veh, fit_header(result, command) + list(notes), keys)
    vehicle_from_dict(tomllib.loads(text), where=f"{path} (not written)")  # never a file bench run rejects
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path
