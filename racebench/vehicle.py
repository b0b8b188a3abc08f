"""Vehicle parameters: a typed, validated record loaded from TOML.

Every parameter that the QSS and minimum-time models use lives here, so a user can reproduce a
published parameter set with a TOML file of their own (``--vehicle path/to/car.toml``).
The TOML has one table per group; each key carries its unit in its name::

    name = "my-car"
    [chassis]     mass_kg, yaw_inertia_kgm2, cog_to_front_m, cog_to_rear_m, track_width_front_m,
                  track_width_rear_m, cog_height_m, width_m, optimization_width_m
    [aero]        drag_coeff_kgpm, lift_coeff_front_kgpm, lift_coeff_rear_kgpm   (0.5·ρ·c·A)
    [powertrain]  power_max_w, drive_force_max_n, brake_force_max_n, drive_share_front,
                  brake_share_front, rolling_resistance, v_max_mps
    [suspension]  roll_share_front
    [steering]    steer_max_rad
    [actuators]   t_steer_s, t_drive_s, t_brake_s            (first-order time constants)
    [tyres]       mu, and tables [tyres.front] / [tyres.rear] with B, C, E, fz0_n, eps
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from racebench.errors import InputError

G_MPS2 = 9.81


@dataclass(frozen=True)
class Tyre:
    """Simplified Pacejka magic formula with load sensitivity: D = μ·F_z·(1 + eps·F_z/F_z0)."""

    B: float
    C: float
    E: float
    fz0_n: float
    eps: float


@dataclass(frozen=True)
class Vehicle:
    name: str
    # chassis
    mass_kg: float
    yaw_inertia_kgm2: float
    cog_to_front_m: float
    cog_to_rear_m: float
    track_width_front_m: float
    track_width_rear_m: float
    cog_height_m: float
    width_m: float
    optimization_width_m: float
    # aero (0.5·rho·c·A, kg/m)
    drag_coeff_kgpm: float
    lift_coeff_front_kgpm: float
    lift_coeff_rear_kgpm: float
    # powertrain
    power_max_w: float
    drive_force_max_n: float
    brake_force_max_n: float
    drive_share_front: float
    brake_share_front: float
    rolling_resistance: float
    v_max_mps: float
    # suspension
    roll_share_front: float
    # steering
    steer_max_rad: float
    # actuators
    t_steer_s: float
    t_drive_s: float
    t_brake_s: float
    # tyres
    mu: float
    tyre_front: Tyre
    tyre_rear: Tyre
    description: str = ""
    source: str = ""

    @property
    def wheelbase_m(self) -> float:
        return self.cog_to_front_m + self.cog_to_rear_m

    @property
    def max_curvature_radpm(self) -> float:
        """The tightest path curvature the car can follow at all (kinematic: tan(δ_max) / wheelbase)."""
        return float(np.tan(self.steer_max_rad)) / self.wheelbase_m

    @property
    def lift_coeff_kgpm(self) -> float:
        return self.lift_coeff_front_kgpm + self.lift_coeff_rear_kgpm

    def with_aero(self, drag: float = 0.0, lift_front: float = 0.0, lift_rear: float = 0.0) -> "Vehicle":
        """A copy with other aero coefficients (e.g. aero off for analytic checks)."""
        from dataclasses import replace

        return replace(self, drag_coeff_kgpm=drag, lift_coeff_front_kgpm=lift_front, lift_coeff_rear_kgpm=lift_rear)


# (section, key, dataclass field, rule) — rule: "pos" > 0, "nonneg" ≥ 0, "share" in [0, 1], "any"
_SCHEMA: list[tuple[str, str, str, str]] = [
    ("chassis", "mass_kg", "mass_kg", "pos"),
    ("chassis", "yaw_inertia_kgm2", "yaw_inertia_kgm2", "pos"),
    ("chassis", "cog_to_front_m", "cog_to_front_m", "pos"),
    ("chassis", "cog_to_rear_m", "cog_to_rear_m", "pos"),
    ("chassis", "track_width_front_m", "track_width_front_m", "pos"),
    ("chassis", "track_width_rear_m", "track_width_rear_m", "pos"),
    ("chassis", "cog_height_m", "cog_height_m", "nonneg"),
    ("chassis", "width_m", "width_m", "pos"),
    ("chassis", "optimization_width_m", "optimization_width_m", "pos"),
    ("aero", "drag_coeff_kgpm", "drag_coeff_kgpm", "nonneg"),
    ("aero", "lift_coeff_front_kgpm", "lift_coeff_front_kgpm", "nonneg"),
    ("aero", "lift_coeff_rear_kgpm", "lift_coeff_rear_kgpm", "nonneg"),
    ("powertrain", "power_max_w", "power_max_w", "pos"),
    ("powertrain", "drive_force_max_n", "drive_force_max_n", "pos"),
    ("powertrain", "brake_force_max_n", "brake_force_max_n", "pos"),
    ("powertrain", "drive_share_front", "drive_share_front", "share"),
    ("powertrain", "brake_share_front", "brake_share_front", "share"),
    ("powertrain", "rolling_resistance", "rolling_resistance", "nonneg"),
    ("powertrain", "v_max_mps", "v_max_mps", "pos"),
    ("suspension", "roll_share_front", "roll_share_front", "share"),
    ("steering", "steer_max_rad", "steer_max_rad", "pos"),
    ("actuators", "t_steer_s", "t_steer_s", "pos"),
    ("actuators", "t_drive_s", "t_drive_s", "pos"),
    ("actuators", "t_brake_s", "t_brake_s", "pos"),
    ("tyres", "mu", "mu", "pos"),
]
_TYRE_SCHEMA = [("B", "pos"), ("C", "pos"), ("E", "any"), ("fz0_n", "pos"), ("eps", "any")]
_RULE_TEXT = {"pos": "must be > 0", "nonneg": "must be ≥ 0", "share": "must be between 0 and 1", "any": ""}


def _number(where: str, field_name: str, value, rule: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: field '{field_name}' must be a number (got {value!r})")
    v = float(value)
    ok = math.isfinite(v) and {
        "pos": v > 0, "nonneg": v >= 0, "share": 0 <= v <= 1, "any": True
    }[rule]
    if not ok:
        raise InputError(f"{where}: field '{field_name}' {_RULE_TEXT[rule] or 'must be finite'} (got {value!r})")
    return v


def vehicle_from_dict(data: dict, where: str = "vehicle") -> Vehicle:
    """Validate a parsed TOML document; the error names the file and the dotted field."""
    values: dict = {}
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise InputError(f"{where}: field 'name' must be a non-empty string")
    known_sections = {s for s, *_ in _SCHEMA} | {"name", "description", "source"}
    for key in data:
        if key not in known_sections:
            raise InputError(f"{where}: unknown field '{key}'")
    for section, key, attr, rule in _SCHEMA:
        table = data.get(section)
        if not isinstance(table, dict):
            raise InputError(f"{where}: missing table [{section}]")
        if key not in table:
            raise InputError(f"{where}: missing field '{section}.{key}'")
        values[attr] = _number(where, f"{section}.{key}", table[key], rule)
    for section in {s for s, *_ in _SCHEMA}:
        allowed = {k for s, k, *_ in _SCHEMA if s == section} | ({"front", "rear"} if section == "tyres" else set())
        for key in data[section]:
            if key not in allowed:
                raise InputError(f"{where}: unknown field '{section}.{key}'")
    for axle in ("front", "rear"):
        table = data["tyres"].get(axle)
        if not isinstance(table, dict):
            raise InputError(f"{where}: missing table [tyres.{axle}]")
        for key in table:
            if key not in dict(_TYRE_SCHEMA):
                raise InputError(f"{where}: unknown field 'tyres.{axle}.{key}'")
        tyre = {}
        for key, rule in _TYRE_SCHEMA:
            if key not in table:
                raise InputError(f"{where}: missing field 'tyres.{axle}.{key}'")
            tyre[key] = _number(where, f"tyres.{axle}.{key}", table[key], rule)
        values[f"tyre_{axle}"] = Tyre(**tyre)
    if values["optimization_width_m"] < values["width_m"]:
        raise InputError(f"{where}: field 'chassis.optimization_width_m' must be ≥ chassis.width_m")
    return Vehicle(name=name, description=str(data.get("description", "")), source=str(data.get("source", "")),
                   **values)


def load_vehicle(path: Path | str) -> Vehicle:
    """Read and validate a vehicle TOML file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such vehicle file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not a vehicle TOML file") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (a vehicle is a UTF-8 TOML file)") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    return vehicle_from_dict(data, where=str(path))


def vehicle_fields() -> list[str]:
    return [f.name for f in fields(Vehicle)]
