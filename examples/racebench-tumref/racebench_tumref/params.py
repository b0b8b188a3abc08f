"""The reference's parameters: its own ``params/racecar.ini``, with a racebench vehicle mapped on.

racebench's double-track model was transcribed from the reference, so every field of a vehicle
TOML has a counterpart among the reference's ``veh_params``, ``vehicle_params_mintime``,
``tire_params_mintime`` and ``optim_opts_mintime`` (:data:`VEHICLE_KEYS`). One does not: the
reference has one nominal tyre load ``f_z0`` for both axles, so a vehicle whose axles differ
there cannot be mapped (:func:`vehicle_pars` names the field). Everything else (curvature
preview, spline regression, penalties, the powertrain model, switched off) stays the ini's.
"""

from __future__ import annotations

import configparser
import json
from pathlib import Path

from racebench.errors import InputError
from racebench.vehicle import Vehicle

GENERAL = ("stepsize_opts", "reg_smooth_opts", "veh_params", "vel_calc_opts", "curv_calc_opts")
"""Keys of the ini's ``[GENERAL_OPTIONS]`` the minimum-time path reads."""
OPTIMIZATION = {"optim_opts": "optim_opts_mintime", "vehicle_params_mintime": "vehicle_params_mintime",
                "tire_params_mintime": "tire_params_mintime", "pwr_params_mintime": "pwr_params_mintime"}
"""``pars`` key → key of the ini's ``[OPTIMIZATION_OPTIONS]``, as its main_globaltraj.py reads them."""

VEHICLE_KEYS: tuple[tuple[str, str, str], ...] = (
    ("mass_kg", "veh_params", "mass"),
    ("width_m", "veh_params", "width"),
    ("drag_coeff_kgpm", "veh_params", "dragcoeff"),
    ("v_max_mps", "veh_params", "v_max"),
    ("optimization_width_m", "optim_opts", "width_opt"),
    ("mu", "optim_opts", "mue"),
    ("cog_to_front_m", "vehicle_params_mintime", "wheelbase_front"),
    ("cog_to_rear_m", "vehicle_params_mintime", "wheelbase_rear"),
    ("track_width_front_m", "vehicle_params_mintime", "track_width_front"),
    ("track_width_rear_m", "vehicle_params_mintime", "track_width_rear"),
    ("cog_height_m", "vehicle_params_mintime", "cog_z"),
    ("yaw_inertia_kgm2", "vehicle_params_mintime", "I_z"),
    ("lift_coeff_front_kgpm", "vehicle_params_mintime", "liftcoeff_front"),
    ("lift_coeff_rear_kgpm", "vehicle_params_mintime", "liftcoeff_rear"),
    ("brake_share_front", "vehicle_params_mintime", "k_brake_front"),
    ("drive_share_front", "vehicle_params_mintime", "k_drive_front"),
    ("roll_share_front", "vehicle_params_mintime", "k_roll"),
    ("t_steer_s", "vehicle_params_mintime", "t_delta"),
    ("t_drive_s", "vehicle_params_mintime", "t_drive"),
    ("t_brake_s", "vehicle_params_mintime", "t_brake"),
    ("power_max_w", "vehicle_params_mintime", "power_max"),
    ("drive_force_max_n", "vehicle_params_mintime", "f_drive_max"),
    ("brake_force_max_n", "vehicle_params_mintime", "f_brake_max"),
    ("steer_max_rad", "vehicle_params_mintime", "delta_max"),
    ("rolling_resistance", "tire_params_mintime", "c_roll"),
)
"""(racebench vehicle field, ``pars`` section, reference key); the tyres follow in :func:`vehicle_pars`."""
TYRE_KEYS = (("B", "B"), ("C", "C"), ("E", "E"), ("eps", "eps"))
"""(racebench tyre field, reference key stem: ``B_front``, ``B_rear``, ...)."""


def read_ini(path: Path) -> dict:
    """``pars`` as the reference's main_globaltraj.py builds it for ``opt_type = 'mintime'``:
    constant friction, no warm start, ``wheelbase`` derived."""
    parser = configparser.ConfigParser()
    if not parser.read(path):
        raise InputError(f"{path}: cannot be read (the reference's vehicle parameters)")
    try:
        pars = {k: json.loads(parser.get("GENERAL_OPTIONS", k)) for k in GENERAL}
        pars.update({k: json.loads(parser.get("OPTIMIZATION_OPTIONS", v)) for k, v in OPTIMIZATION.items()})
    except (configparser.Error, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: {str(exc).splitlines()[0]}") from None
    pars["optim_opts"].update(var_friction=None, warm_start=False)
    _derive(pars)
    return pars


def _derive(pars: dict) -> None:
    veh = pars["vehicle_params_mintime"]
    veh["wheelbase"] = veh["wheelbase_front"] + veh["wheelbase_rear"]


def check_vehicle(vehicle: Vehicle) -> None:
    """InputError naming the vehicle's field that the reference cannot take (its one ``f_z0``)."""
    if vehicle.tyre_front.fz0_n != vehicle.tyre_rear.fz0_n:
        raise InputError(
            f"tumref: vehicle '{vehicle.name}': tyres.front.fz0_n = {vehicle.tyre_front.fz0_n:g} and "
            f"tyres.rear.fz0_n = {vehicle.tyre_rear.fz0_n:g} differ; the reference has one f_z0 for both axles")


def vehicle_pars(base: dict, vehicle: Vehicle) -> dict:
    """``base`` (from :func:`read_ini`) with the vehicle's values where the reference has the
    field; a vehicle field it cannot take is an InputError naming the field (:func:`check_vehicle`)."""
    check_vehicle(vehicle)
    pars = json.loads(json.dumps(base))
    for field, section, key in VEHICLE_KEYS:
        pars[section][key] = float(getattr(vehicle, field))
    tire = pars["tire_params_mintime"]
    tire["f_z0"] = float(vehicle.tyre_front.fz0_n)
    for axle, tyre in (("front", vehicle.tyre_front), ("rear", vehicle.tyre_rear)):
        for field, stem in TYRE_KEYS:
            tire[f"{stem}_{axle}"] = float(getattr(tyre, field))
    _derive(pars)
    return pars


def differences(a: dict, b: dict) -> list[str]:
    """``section.key`` of every value that differs between two ``pars`` (for the row: which of
    the ini's values the vehicle changed)."""
    return sorted(f"{s}.{k}" for s in a if isinstance(a[s], dict)
                  for k in a[s] if a[s][k] != b.get(s, {}).get(k))
