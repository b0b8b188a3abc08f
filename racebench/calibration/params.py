"""The vehicle parameters a calibration can fit, and ``name=low:high`` fit specifications.

Each parameter maps one number (in the unit its name carries) onto a :class:`Vehicle`. Aero
figures are fitted as the engineering quantities c·A [m²] and converted to the TOML's
0.5·ρ·c·A [kg/m] with ρ = 1.225 kg/m³; ``cl_m2`` scales front and rear downforce together and
keeps the aero balance, ``cl_front_m2`` / ``cl_rear_m2`` move one axle. Tyre ``fz0_n``/``eps``
act on both axles.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace
from typing import Callable

from racebench.errors import InputError
from racebench.vehicle import Vehicle

RHO_KGPM3 = 1.225
HALF_RHO = 0.5 * RHO_KGPM3


@dataclass(frozen=True)
class Parameter:
    """One fittable quantity: read from and written into a vehicle, with its TOML home."""

    name: str
    unit: str
    help: str
    get: Callable[[Vehicle], float]
    set: Callable[[Vehicle, float], Vehicle]
    toml_keys: tuple[str, ...]
    """The dotted TOML fields this parameter writes."""


def _set_cl(v: Vehicle, cl_m2: float) -> Vehicle:
    total = v.lift_coeff_kgpm
    share_front = v.lift_coeff_front_kgpm / total if total > 0 else 0.45
    kgpm = HALF_RHO * cl_m2
    return replace(v, lift_coeff_front_kgpm=share_front * kgpm, lift_coeff_rear_kgpm=(1 - share_front) * kgpm)


def _set_tyres(v: Vehicle, **changes) -> Vehicle:
    return replace(v, tyre_front=replace(v.tyre_front, **changes), tyre_rear=replace(v.tyre_rear, **changes))


PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("mu", "-", "tyre peak friction coefficient μ (both axles)",
              lambda v: v.mu, lambda v, x: replace(v, mu=x), ("tyres.mu",)),
    Parameter("cl_m2", "m²", "total downforce c_l·A, aero balance kept",
              lambda v: v.lift_coeff_kgpm / HALF_RHO, _set_cl,
              ("aero.lift_coeff_front_kgpm", "aero.lift_coeff_rear_kgpm")),
    Parameter("cl_front_m2", "m²", "front-axle downforce c_l·A",
              lambda v: v.lift_coeff_front_kgpm / HALF_RHO,
              lambda v, x: replace(v, lift_coeff_front_kgpm=HALF_RHO * x), ("aero.lift_coeff_front_kgpm",)),
    Parameter("cl_rear_m2", "m²", "rear-axle downforce c_l·A",
              lambda v: v.lift_coeff_rear_kgpm / HALF_RHO,
              lambda v, x: replace(v, lift_coeff_rear_kgpm=HALF_RHO * x), ("aero.lift_coeff_rear_kgpm",)),
    Parameter("cd_m2", "m²", "drag c_d·A",
              lambda v: v.drag_coeff_kgpm / HALF_RHO,
              lambda v, x: replace(v, drag_coeff_kgpm=HALF_RHO * x), ("aero.drag_coeff_kgpm",)),
    Parameter("power_kw", "kW", "maximum drive power at the wheels",
              lambda v: v.power_max_w / 1000.0, lambda v, x: replace(v, power_max_w=1000.0 * x),
              ("powertrain.power_max_w",)),
    Parameter("mass_kg", "kg", "mass with driver (and fuel)",
              lambda v: v.mass_kg, lambda v, x: replace(v, mass_kg=x), ("chassis.mass_kg",)),
    Parameter("fz0_n", "N", "tyre nominal load F_z0 of the load sensitivity (both axles)",
              lambda v: v.tyre_front.fz0_n, lambda v, x: _set_tyres(v, fz0_n=x),
              ("tyres.front.fz0_n", "tyres.rear.fz0_n")),
    Parameter("eps", "-", "tyre load sensitivity ε: D = μ·F_z·(1 + ε·F_z/F_z0) (both axles)",
              lambda v: v.tyre_front.eps, lambda v, x: _set_tyres(v, eps=x),
              ("tyres.front.eps", "tyres.rear.eps")),
)}


@dataclass(frozen=True)
class FitSpec:
    """A parameter to fit, between ``low`` and ``high`` (in the parameter's unit)."""

    parameter: Parameter
    low: float
    high: float

    @property
    def name(self) -> str:
        return self.parameter.name


def lookup(name: str) -> Parameter:
    """The parameter ``name``; one-line InputError naming it (and the closest known) otherwise."""
    if name in PARAMETERS:
        return PARAMETERS[name]
    close = difflib.get_close_matches(name, list(PARAMETERS), n=1)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise InputError(f"--fit {name}: the vehicle has no parameter '{name}' "
                     f"(fittable: {', '.join(PARAMETERS)}){hint}")


def parse_fit(text: str) -> FitSpec:
    """``name=low:high`` → FitSpec; bad syntax, unknown names and inconsistent bounds are one line."""
    name, eq, bounds = text.partition("=")
    name = name.strip()
    if not eq or ":" not in bounds:
        raise InputError(f"--fit {text}: write NAME=LOW:HIGH (for example mu=1.4:2.1)")
    param = lookup(name)
    lo_text, _, hi_text = bounds.partition(":")
    try:
        low, high = float(lo_text), float(hi_text)
    except ValueError:
        raise InputError(f"--fit {text}: bounds of '{name}' must be numbers") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise InputError(f"--fit {text}: bounds of '{name}' must be finite")
    if not low < high:
        raise InputError(f"--fit {text}: lower bound {low:g} of '{name}' must be below the upper bound {high:g}")
    return FitSpec(param, low, high)


def check_specs(specs: list[FitSpec], vehicle: Vehicle) -> None:
    """Each name once; the bounds admit a valid vehicle (positive where the loader needs it)."""
    seen = set()
    for s in specs:
        if s.name in seen:
            raise InputError(f"--fit {s.name}: given twice")
        seen.add(s.name)
        if s.name != "eps" and s.low <= 0:
            raise InputError(f"--fit {s.name}={s.low:g}:{s.high:g}: '{s.name}' must stay > 0 (lower bound {s.low:g})")
    if {"cl_m2"} & seen and {"cl_front_m2", "cl_rear_m2"} & seen:
        raise InputError("--fit cl_m2 cannot be combined with cl_front_m2/cl_rear_m2 (they set the same fields)")


def apply(vehicle: Vehicle, specs: list[FitSpec], values) -> Vehicle:
    """``vehicle`` with each fitted parameter set to its value (in order)."""
    return set_values(vehicle, [s.parameter for s in specs], values)


def set_values(vehicle: Vehicle, params: list[Parameter], values) -> Vehicle:
    """``vehicle`` with each parameter set to its value (``--set NAME=VALUE``)."""
    for p, x in zip(params, values):
        vehicle = p.set(vehicle, float(x))
    return vehicle
