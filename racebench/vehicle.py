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
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from racebench import limits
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
    allow_outside_range: tuple[str, ...] = field(default=(), repr=False, compare=False)
    """Fields this car may have outside their plausible range (:data:`PLAUSIBLE`); not in the repr,
    so it leaves the vehicle's digest (and run keys) alone."""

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


# (section, key, dataclass field, rule, plausible range) — rule: "pos" > 0, "nonneg" ≥ 0, "share" in [0, 1],
# "any"; the range spans 1:43 models to heavy trucks and is checked unless the file lists the field in
# ``allow_outside_range`` (docs/vehicles.md).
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

PLAUSIBLE: dict[str, tuple[float, float]] = {
    "chassis.mass_kg": (0.1, 50_000.0),
    "chassis.yaw_inertia_kgm2": (1e-5, 1e6),
    "chassis.cog_to_front_m": (0.01, 10.0),
    "chassis.cog_to_rear_m": (0.01, 10.0),
    "chassis.track_width_front_m": (0.01, 5.0),
    "chassis.track_width_rear_m": (0.01, 5.0),
    "chassis.cog_height_m": (0.0, 5.0),
    "chassis.width_m": (0.01, 5.0),
    "chassis.optimization_width_m": (0.01, 10.0),
    "aero.drag_coeff_kgpm": (0.0, 100.0),
    "aero.lift_coeff_front_kgpm": (0.0, 100.0),
    "aero.lift_coeff_rear_kgpm": (0.0, 100.0),
    "powertrain.power_max_w": (1.0, 1e7),
    "powertrain.drive_force_max_n": (0.01, 1e6),
    "powertrain.brake_force_max_n": (0.01, 1e6),
    "powertrain.rolling_resistance": (0.0, 0.5),
    "powertrain.v_max_mps": (0.1, 200.0),
    "steering.steer_max_rad": (0.01, 1.5),
    "actuators.t_steer_s": (1e-4, 10.0),
    "actuators.t_drive_s": (1e-4, 10.0),
    "actuators.t_brake_s": (1e-4, 10.0),
    "tyres.mu": (0.01, 5.0),
    "tyres.*.B": (0.1, 100.0),
    "tyres.*.C": (0.1, 5.0),
    "tyres.*.E": (-10.0, 10.0),
    "tyres.*.fz0_n": (0.01, 1e6),
    "tyres.*.eps": (-1.0, 1.0),
}
"""Plausible range [low, high] of each field (``tyres.*`` for both axles); a value outside is an
error naming the field and its range unless the field is listed in ``allow_outside_range``."""
OVERRIDE_KEY = "allow_outside_range"


def _plausible(field_name: str) -> tuple[float, float] | None:
    parts = field_name.split(".")
    return PLAUSIBLE.get(field_name) or (PLAUSIBLE.get(f"tyres.*.{parts[-1]}") if len(parts) == 3 else None)


def _check_range(where: str, field_name: str, value: float, allowed: frozenset[str]) -> None:
    bounds = _plausible(field_name)
    if bounds is None or field_name in allowed or bounds[0] <= value <= bounds[1]:
        return
    raise InputError(f"{where}: field '{field_name}' = {value:g} is outside the plausible range "
                     f"[{bounds[0]:g}, {bounds[1]:g}] (list it in {OVERRIDE_KEY} for an unusual car, docs/vehicles.md)")


def _overrides(data: dict, where: str) -> frozenset[str]:
    """The fields the file allows outside their plausible range; each must be a known field."""
    value = data.get(OVERRIDE_KEY, [])
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise InputError(f"{where}: field '{OVERRIDE_KEY}' must be a list of field names such as \"chassis.mass_kg\"")
    known = {f"{s}.{k}" for s, k, *_ in _SCHEMA} | {f"tyres.{a}.{k}" for a in ("front", "rear") for k, _ in _TYRE_SCHEMA}
    for name in value:
        if name not in known:
            raise InputError(f"{where}: {OVERRIDE_KEY}: unknown field '{name}'")
    return frozenset(value)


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
    known_sections = {s for s, *_ in _SCHEMA} | {"name", "description", "source", OVERRIDE_KEY}
    outside = _overrides(data, where)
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
        _check_range(where, f"{section}.{key}", values[attr], outside)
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
            _check_range(where, f"tyres.{axle}.{key}", tyre[key], outside)
        values[f"tyre_{axle}"] = Tyre(**tyre)
    if values["optimization_width_m"] < values["width_m"]:
        raise InputError(f"{where}: field 'chassis.optimization_width_m' must be ≥ chassis.width_m")
    return Vehicle(name=name, description=str(data.get("description", "")), source=str(data.get("source", "")),
                   allow_outside_range=tuple(sorted(outside)), **values)


def load_vehicle(path: Path | str) -> Vehicle:
    """Read and validate a vehicle TOML file (a regular file of at most
    :data:`limits.MAX_VEHICLE_FILE_BYTES`: a pipe or device is refused, never read)."""
    path = Path(path)
    data = limits.read_capped(path, limits.MAX_VEHICLE_FILE_BYTES, "vehicle file", "MAX_VEHICLE_FILE_BYTES")
    try:
        doc = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (a vehicle is a UTF-8 TOML file)") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    return vehicle_from_dict(doc, where=str(path))


def parameter_hash(vehicle: Vehicle) -> str:
    """A short hash of every parameter (the vehicle part of a run key; a stored solution's car)."""
    import hashlib

    return hashlib.sha256(repr(vehicle).encode()).hexdigest()[:12]


VARIANT_MARK = "@"
"""A variant's name: the base vehicle, then ``@field=value,field=value`` (``f1@aero.drag_coeff_kgpm=0.8``)."""


RHO_AIR_KGPM3 = 1.225
"""Air density of the aero coefficients (0.5·ρ·c·A [kg/m])."""
DERIVED = {"aero.cl_a_m2": "c_l·A [m²]: both lift coefficients, their front/rear balance kept",
           "aero.cd_a_m2": "c_d·A [m²]: the drag coefficient"}
"""Fields a variant may set that the TOML holds in another form (set through :func:`_derived`)."""


def numeric_fields() -> list[str]:
    """Every numeric field of a vehicle TOML, dotted as in the file (``aero.drag_coeff_kgpm``,
    ``tyres.front.B``), and the :data:`DERIVED` ones: what a ``--vary`` sweep may change."""
    return ([f"{s}.{k}" for s, k, *_ in _SCHEMA] + [f"tyres.{a}.{k}" for a in ("front", "rear") for k, _ in _TYRE_SCHEMA]
            + list(DERIVED))


def _derived(doc: dict, field_name: str, value: float) -> dict[str, float]:
    """The TOML fields behind a :data:`DERIVED` field set to ``value``."""
    aero = doc["aero"]
    if field_name == "aero.cd_a_m2":
        return {"aero.drag_coeff_kgpm": 0.5 * RHO_AIR_KGPM3 * value}
    total = aero["lift_coeff_front_kgpm"] + aero["lift_coeff_rear_kgpm"]
    front = aero["lift_coeff_front_kgpm"] / total if total > 0 else 0.5
    lift = 0.5 * RHO_AIR_KGPM3 * value
    return {"aero.lift_coeff_front_kgpm": front * lift, "aero.lift_coeff_rear_kgpm": (1.0 - front) * lift}


def vehicle_to_dict(vehicle: Vehicle) -> dict:
    """The vehicle as a parsed TOML document (the inverse of :func:`vehicle_from_dict`)."""
    doc: dict = {"name": vehicle.name, "description": vehicle.description, "source": vehicle.source,
                 OVERRIDE_KEY: list(vehicle.allow_outside_range)}
    for section, key, attr, _rule in _SCHEMA:
        doc.setdefault(section, {})[key] = getattr(vehicle, attr)
    for axle in ("front", "rear"):
        tyre = getattr(vehicle, f"tyre_{axle}")
        doc["tyres"][axle] = {k: getattr(tyre, k) for k, _ in _TYRE_SCHEMA}
    return doc


def variant_name(base: str, values: dict[str, float]) -> str:
    """``base@field=value,...`` in the given order (values as ``%g`` would lose digits: repr)."""
    return base + VARIANT_MARK + ",".join(f"{k}={_short(v)}" for k, v in values.items())


def _short(value: float) -> str:
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def split_variant(spec: str) -> tuple[str, dict[str, float]]:
    """``base@field=value,...`` → (base, {field: value}); a spec without a variant → (spec, {})."""
    base, mark, rest = spec.rpartition(VARIANT_MARK)
    if not mark or "=" not in rest:
        return spec, {}
    values = {}
    for pair in rest.split(","):
        key, eq, value = pair.partition("=")
        try:
            values[key.strip()] = float(value)
        except ValueError:
            raise InputError(f"vehicle '{spec}': '{pair}' is no field=number") from None
        if not eq:
            raise InputError(f"vehicle '{spec}': '{pair}' is no field=number")
    return base, values


def with_values(vehicle: Vehicle, values: dict[str, float], name: str) -> Vehicle:
    """The vehicle with some TOML fields changed, named ``name``, validated like a file (a value
    out of its rule or plausible range is one error naming the field)."""
    doc = vehicle_to_dict(vehicle)
    known = set(numeric_fields())
    plain: dict[str, float] = {}
    for field_name, value in values.items():
        if field_name not in known:
            raise InputError(f"vehicle '{name}': unknown field '{field_name}'")
        plain.update(_derived(doc, field_name, value) if field_name in DERIVED else {field_name: value})
    for field_name, value in plain.items():
        *tables, key = field_name.split(".")
        table = doc
        for t in tables:
            table = table[t]
        table[key] = value
    doc["name"] = name
    return vehicle_from_dict(doc, where=f"vehicle '{name}'")


def vehicle_fields() -> list[str]:
    return [f.name for f in fields(Vehicle)]
