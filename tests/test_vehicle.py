"""Vehicle TOML loading and validation: every bad field is named."""

import tomllib

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.vehicle import Vehicle, load_vehicle, vehicle_from_dict
from tests.conftest import VEHICLES


@pytest.mark.parametrize("name", ["f1", "roboracer", "tum-racecar"])
def test_builtin_vehicles_load(name):
    v = load_vehicle(VEHICLES / f"{name}.toml")
    assert isinstance(v, Vehicle) and v.name == name
    assert v.wheelbase_m > 0 and v.optimization_width_m >= v.width_m


def test_reference_parameter_set_matches_tum_file():
    v = load_vehicle(VEHICLES / "tum-racecar.toml")
    assert (v.mass_kg, v.yaw_inertia_kgm2, v.power_max_w, v.optimization_width_m) == (1200, 1200, 230000, 3.4)
    assert (v.tyre_front.B, v.tyre_front.C, v.tyre_front.E, v.tyre_front.eps) == (10.0, 2.5, 1.0, -0.1)


def base() -> dict:
    return tomllib.loads((VEHICLES / "f1.toml").read_text())


@pytest.mark.parametrize(
    "section, key, value, message",
    [
        ("chassis", "mass_kg", -800.0, r"field 'chassis.mass_kg' must be > 0 \(got -800.0\)"),
        ("chassis", "mass_kg", "heavy", r"field 'chassis.mass_kg' must be a number \(got 'heavy'\)"),
        ("powertrain", "brake_share_front", 1.4, r"'powertrain.brake_share_front' must be between 0 and 1"),
        ("aero", "drag_coeff_kgpm", -0.1, r"'aero.drag_coeff_kgpm' must be ≥ 0"),
        ("chassis", "width_m", True, r"'chassis.width_m' must be a number"),
    ],
)
def test_bad_field_is_named(section, key, value, message):
    data = base()
    data[section][key] = value
    with pytest.raises(InputError, match=message):
        vehicle_from_dict(data, where="car.toml")


def test_missing_and_unknown_fields():
    data = base()
    del data["steering"]["steer_max_rad"]
    with pytest.raises(InputError, match=r"missing field 'steering.steer_max_rad'"):
        vehicle_from_dict(data)
    data = base()
    data["chassis"]["mass_lb"] = 1700
    with pytest.raises(InputError, match=r"unknown field 'chassis.mass_lb'"):
        vehicle_from_dict(data)
    data = base()
    del data["tyres"]["rear"]["B"]
    with pytest.raises(InputError, match=r"missing field 'tyres.rear.B'"):
        vehicle_from_dict(data)
    data = base()
    del data["aero"]
    with pytest.raises(InputError, match=r"missing table \[aero\]"):
        vehicle_from_dict(data)


def test_bad_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_vehicle(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[chassis\nmass_kg = 3")
    with pytest.raises(InputError, match=r"bad.toml: not valid TOML"):
        load_vehicle(bad)


def test_the_tightest_curvature_is_the_kinematic_steering_limit():
    veh = load_vehicle(VEHICLES / "f1.toml")  # δ_max 0.3 rad, wheelbase 3.6 m
    assert veh.max_curvature_radpm == pytest.approx(np.tan(0.3) / 3.6, rel=1e-12)
    assert 1.0 / veh.max_curvature_radpm == pytest.approx(11.64, abs=0.01)


@pytest.mark.parametrize("key, value", [("mass_kg", 1e308), ("mass_kg", 1e-300), ("cog_height_m", 40.0)])
def test_implausible_values_are_named_with_their_range(key, value):
    data = base()
    data["chassis"][key] = value
    with pytest.raises(InputError, match=rf"car.toml: field 'chassis.{key}' = .* outside the plausible range "
                                         r"\[.*\] \(list it in allow_outside_range"):
        vehicle_from_dict(data, where="car.toml")


def test_an_unusual_car_lists_its_fields_outside_the_range():
    data = base()
    data["chassis"]["mass_kg"] = 80_000.0  # a road train
    data["allow_outside_range"] = ["chassis.mass_kg"]
    car = vehicle_from_dict(data, where="car.toml")
    assert car.mass_kg == 80_000.0 and car.allow_outside_range == ("chassis.mass_kg",)
    data["chassis"]["mass_kg"] = -1.0  # the hard rules still hold
    with pytest.raises(InputError, match="'chassis.mass_kg' must be > 0"):
        vehicle_from_dict(data, where="car.toml")
    data["allow_outside_range"] = ["chassis.mas_kg"]
    with pytest.raises(InputError, match="allow_outside_range: unknown field 'chassis.mas_kg'"):
        vehicle_from_dict(data, where="car.toml")


def test_a_vehicle_path_that_is_a_pipe_is_refused_unread(tmp_path):
    import os

    fifo = tmp_path / "car.toml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="car.toml: not a regular file"):
        load_vehicle(fifo)


def test_a_variant_is_the_vehicle_with_its_fields_changed_and_checked(f1):
    from racebench.vehicle import numeric_fields, split_variant, variant_name, vehicle_from_dict, vehicle_to_dict, with_values

    assert vehicle_from_dict(vehicle_to_dict(f1)) == f1  # the TOML layout round-trips
    name = variant_name("f1", {"tyres.rear.eps": -0.1, "chassis.mass_kg": 850.0})
    assert name == "f1@tyres.rear.eps=-0.1,chassis.mass_kg=850"
    assert split_variant(name) == ("f1", {"tyres.rear.eps": -0.1, "chassis.mass_kg": 850.0})
    assert split_variant("cars/my@car.toml") == ("cars/my@car.toml", {})
    car = with_values(f1, split_variant(name)[1], name)
    assert car.name == name and car.mass_kg == 850.0 and car.tyre_rear.eps == -0.1 and car.tyre_front == f1.tyre_front
    assert "aero.cl_a_m2" in numeric_fields() and "tyres.front.B" in numeric_fields()
    with pytest.raises(InputError, match=r"vehicle 'x': unknown field 'aero.cl'"):
        with_values(f1, {"aero.cl": 1.0}, "x")
    with pytest.raises(InputError, match=r"field 'chassis.mass_kg' must be > 0"):
        with_values(f1, {"chassis.mass_kg": -1.0}, "x")
