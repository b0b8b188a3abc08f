"""A racebench vehicle on the reference's parameters: every field has its counterpart, or an error names it."""

from dataclasses import fields, replace

import pytest

from racebench.errors import InputError
from racebench.vehicle import Tyre, Vehicle, load_vehicle
from racebench_tumref.params import TYRE_KEYS, VEHICLE_KEYS, differences, read_ini, vehicle_pars
from tests.conftest import VEHICLES

SKELETON = {"veh_params": {"g": 9.81}, "optim_opts": {"penalty_F": 0.01}, "vehicle_params_mintime": {},
            "tire_params_mintime": {}, "stepsize_opts": {"stepsize_reg": 3.0}}


def test_every_vehicle_field_has_a_counterpart_in_the_reference():
    """A field added to racebench's vehicles fails here until it is mapped (or refused by name)."""
    numeric = {f.name for f in fields(Vehicle) if f.type in ("float", float)}
    assert numeric == {f for f, _, _ in VEHICLE_KEYS}
    assert {f.name for f in fields(Tyre)} == {f for f, _ in TYRE_KEYS} | {"fz0_n"}  # f_z0: one for both axles


def test_f1_values_land_in_the_reference_keys(f1):
    pars = vehicle_pars(SKELETON, f1)
    veh, tire = pars["vehicle_params_mintime"], pars["tire_params_mintime"]
    assert veh["power_max"] == f1.power_max_w and veh["I_z"] == f1.yaw_inertia_kgm2
    assert veh["wheelbase"] == pytest.approx(f1.cog_to_front_m + f1.cog_to_rear_m)
    assert pars["optim_opts"] == {"penalty_F": 0.01, "width_opt": f1.optimization_width_m, "mue": f1.mu}
    assert tire["B_rear"] == f1.tyre_rear.B and tire["f_z0"] == f1.tyre_front.fz0_n
    assert pars["veh_params"]["g"] == 9.81 and SKELETON["veh_params"] == {"g": 9.81}  # the rest kept, the base untouched


def test_a_nominal_load_per_axle_is_refused_by_name(f1):
    car = replace(f1, tyre_rear=replace(f1.tyre_rear, fz0_n=4000.0))
    with pytest.raises(InputError, match=r"tyres.front.fz0_n = 3000 and tyres.rear.fz0_n = 4000 differ"):
        vehicle_pars(SKELETON, car)


def test_tum_racecar_is_the_reference_car(reference_dir):
    """racebench's tum-racecar mapped onto racecar.ini changes none of its values."""
    base = read_ini(reference_dir / "params" / "racecar.ini")
    assert differences(base, vehicle_pars(base, load_vehicle(VEHICLES / "tum-racecar.toml"))) == []
    assert differences(base, vehicle_pars(base, load_vehicle(VEHICLES / "f1.toml")))  # and f1 changes some
