"""Calibration (issue 13): a synthetic fit recovers a known car; bad requests are one clear line;
a calibrated TOML round-trips through the vehicle loader."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from racebench.calibration.fit import calibrate, residuals
from racebench.qss_axles import cornering_speed_limit, lap_time_s, speed_profile
from racebench.calibration.params import PARAMETERS, apply, check_specs, parse_fit
from racebench.calibration.targets import LapTarget, race_lap_time_s
from racebench.calibration.writer import write_calibrated
from racebench.errors import InputError
from racebench.harness.plugins import load_registry
from racebench.qss import speed_profile as qss_profile
from racebench.raceline import Raceline
from racebench.vehicle import G_MPS2, load_vehicle
from tests.conftest import VEHICLES


@pytest.fixture(scope="module")
def f1():
    return load_vehicle(VEHICLES / "f1.toml")


@pytest.fixture(scope="module")
def lines():
    provider = load_registry().track_providers["builtin"]
    out = []
    for name in ("hairpin", "chicane", "sweepers"):
        track = provider.load(name, 4.0)
        out.append(Raceline(track, np.zeros(track.n_points)))
    return out


def _known_targets(lines, car):
    return [LapTarget(line.track.name, line, lap_time_s(line, car), "synthetic") for line in lines]


def test_fit_recovers_known_parameters(f1, lines):
    truth = apply(f1, [parse_fit("mu=1:3"), parse_fit("cl_m2=1:8"), parse_fit("power_kw=300:1000")], [1.85, 4.6, 700.0])
    targets = _known_targets(lines, truth)
    specs = [parse_fit("mu=1.2:2.4"), parse_fit("cl_m2=2:7"), parse_fit("power_kw=500:900")]
    result = calibrate(f1, specs, targets, race_factor=1.0)
    assert result.values == pytest.approx([1.85, 4.6, 700.0], rel=2e-3)
    assert all(abs(p.ratio - 1) < 1e-4 for p in result.predictions)


def test_race_factor_scales_the_target(f1, lines):
    targets = _known_targets(lines, f1)
    assert np.allclose(residuals(f1, targets, race_factor=1.0), 0.0)
    assert np.allclose(residuals(f1, targets, race_factor=0.95), 1 / 0.95 - 1)


def test_without_load_sensitivity_the_cornering_limit_is_qss(f1, lines):
    """eps = 0 and a point-mass aero balance equal to the static balance: qss's v limit."""
    car = PARAMETERS["eps"].set(f1, 0.0)
    share_front = car.cog_to_rear_m / car.wheelbase_m
    car = replace(car, lift_coeff_front_kgpm=share_front * car.lift_coeff_kgpm,
                  lift_coeff_rear_kgpm=(1 - share_front) * car.lift_coeff_kgpm)
    kappa = np.array([0.0, 1e-3, 0.01, 0.05])
    mu, m, cl = car.mu, car.mass_kg, car.lift_coeff_kgpm
    with np.errstate(divide="ignore"):
        expected = np.minimum(np.sqrt(np.where(m * kappa > mu * cl, mu * m * G_MPS2 / (m * kappa - mu * cl), np.inf)),
                              car.v_max_mps)
    assert cornering_speed_limit(kappa, car) == pytest.approx(expected, rel=1e-9)
    # and load sensitivity (eps < 0) only ever slows the car
    assert np.all(cornering_speed_limit(kappa, f1) <= cornering_speed_limit(kappa, PARAMETERS["eps"].set(f1, 0.0)) + 1e-9)
    # drive and brake split like the static load, no rolling resistance (qss takes it on the
    # aero load too, mintime on m·g only): the whole profile is qss's
    car = replace(car, drive_share_front=share_front, brake_share_front=share_front, rolling_resistance=0.0)
    line = lines[0]
    v_qss, _ = qss_profile(line.kappa_radpm, line.ds_m, car)
    v_cal, _ = speed_profile(line.kappa_radpm, line.ds_m, car)
    assert v_cal == pytest.approx(v_qss, rel=1e-7)  # the same forward–backward passes, float order aside


def test_calibrated_toml_round_trips(f1, lines, tmp_path):
    targets = _known_targets(lines, f1)
    result = calibrate(f1, [parse_fit("mu=1.2:2.0"), parse_fit("cd_m2=0.8:1.5")], targets[:2], targets[2:],
                       race_factor=1.0, max_nfev=20)
    path = write_calibrated(result, tmp_path / "car.toml", name="f1-test")
    loaded = load_vehicle(path)
    assert loaded.name == "f1-test"
    assert replace(loaded, name=result.vehicle.name, description=result.vehicle.description,
                   source=result.vehicle.source) == result.vehicle
    text = path.read_text()
    assert "held out" in text and "mu [-]" in text and "fitted: mu" in text


def test_the_writer_never_writes_a_vehicle_the_loader_rejects(f1, lines, tmp_path):
    targets = _known_targets(lines, f1)
    result = calibrate(f1, [parse_fit("mu=1.2:2.0")], targets[:1], [], race_factor=1.0, max_nfev=5)
    broken = replace(result, vehicle=replace(result.vehicle, mass_kg=-5.0))
    with pytest.raises(InputError, match=r"car.toml \(not written\): field 'chassis.mass_kg' must be > 0"):
        write_calibrated(broken, tmp_path / "car.toml")
    assert not (tmp_path / "car.toml").exists()
    unusual = replace(result, vehicle=replace(result.vehicle, mass_kg=80_000.0, allow_outside_range=("chassis.mass_kg",)))
    assert load_vehicle(write_calibrated(unusual, tmp_path / "truck.toml")).mass_kg == 80_000.0


@pytest.mark.parametrize("text, message", [
    ("muu=1:2", "has no parameter 'muu'"),
    ("mu=2:1", "lower bound 2 of 'mu' must be below the upper bound 1"),
    ("mu=1.5", "write NAME=LOW:HIGH"),
    ("mu=a:2", "bounds of 'mu' must be numbers"),
])
def test_bad_fit_specs(text, message):
    with pytest.raises(InputError, match=message):
        parse_fit(text)


def test_bounds_that_admit_no_valid_vehicle(f1):
    with pytest.raises(InputError, match="'cd_m2' must stay > 0"):
        check_specs([parse_fit("cd_m2=-1:1")], f1)
    with pytest.raises(InputError, match="cannot be combined"):
        check_specs([parse_fit("cl_m2=3:5"), parse_fit("cl_front_m2=1:2")], f1)


def test_race_lap_data(shared_data):
    lap, source = race_lap_time_s("Monza")
    assert lap == pytest.approx(82.727) and "VER" in source
    with pytest.raises(InputError, match="track 'Nuerburgring': no race lap data"):
        race_lap_time_s("Nuerburgring")


@pytest.mark.parametrize("args, message", [
    (["--fit", "muu=1:2"], "no parameter 'muu'"),
    (["--fit", "mu=2:1"], "must be below the upper bound"),
    (["--fit", "mu=1:2", "--track", "Nuerburgring"], "no race lap data"),
    (["--fit", "mu=1:2", "--target", "trace", "--track", "Monza"], "no speed trace data"),
    (["--fit", "mu=1:2", "--track", "Monza", "--hold-out", "Monza"], "also in --track"),
    (["--fit", "mu=1:2", "--set", "mass_kg=-5"], "--set mass_kg=-5: field 'chassis.mass_kg' must be > 0 (got -5.0)"),
    (["--fit", "mu=1:2", "--set", "mass_kg=1e9"], "field 'chassis.mass_kg' = 1e+09 is outside the plausible range"),
    (["--fit", "mass_kg=100:1e9"], "--fit mass_kg=100:1e+09 at the upper bound: field 'chassis.mass_kg' = 1e+09"),
])
def test_cli_bad_requests_are_one_line(shared_data, tmp_path, args, message):
    from racebench.harness.cli import main

    result = CliRunner().invoke(main, ["calibrate", *args, "--out", str(tmp_path / "x.toml")])
    assert result.exit_code == 2
    assert message in result.output
    assert len([line for line in result.output.splitlines() if line.startswith("error")]) == 1


def test_every_option_of_calibrate_and_dataset_has_help():
    import click

    from racebench.plugins.commands.calibrate import calibrate_cmd
    from racebench.plugins.commands.dataset import dataset

    commands = [calibrate_cmd, *dataset.commands.values()]
    missing = [f"{c.name} {o.opts[0]}" for c in commands for o in c.params if isinstance(o, click.Option) and not o.help]
    assert not missing and len(commands) == 3
    help_text = CliRunner().invoke(calibrate_cmd, ["--help"]).output
    assert "--step FLOAT RANGE" in help_text and "arc-length step" in help_text and "evaluations" in help_text


def test_lateral_limit_matches_mintime_closed_form(f1):
    """Without aero, the profile's axle model (load sensitivity + lateral transfer) gives the
    same steady-state lateral acceleration as mintime's closed form."""
    from racebench.qss_axles import lateral_limit_g
    from racebench.mintime.model import steady_state_lateral_accel

    car = f1.with_aero()
    assert lateral_limit_g(car, 30.0) == pytest.approx(steady_state_lateral_accel(car) / G_MPS2, rel=1e-6)
    kappa = np.array([0.02])
    v = cornering_speed_limit(kappa, car)[0]
    assert v**2 * kappa[0] / G_MPS2 == pytest.approx(steady_state_lateral_accel(car) / G_MPS2, rel=1e-6)


def test_trace_comparison_finds_apexes_and_top_speed():
    from racebench.calibration.compare import compare_traces

    d = np.linspace(0.0, 3000.0, 601)
    real = 80.0 - 50.0 * np.exp(-(((d - 1000.0) / 60.0) ** 2)) - 30.0 * np.exp(-(((d - 2200.0) / 80.0) ** 2))
    model = 1.1 * np.roll(real, 4)  # 10 % faster everywhere, 20 m late
    c = compare_traces(d, real, model, 60.0, 57.0)
    assert [round(a.distance_m) for a in c.apexes] == [1000, 2200]
    assert [a.error for a in c.apexes] == pytest.approx([0.1, 0.1], abs=1e-9)
    assert c.top_error == pytest.approx(0.1) and c.lap_error == pytest.approx(-0.05)
    assert [a.kind for a in c.apexes] == ["slow", "medium"]


def test_grip_envelope_is_the_bands_quantile(f1):
    """101 samples at 70 km/h with |acc_y| 0, 0.01, ..., 1.00 g (either sign): the 90th percentile
    is 0.90 g; a band with too few samples and a missing sample are left out."""
    from racebench.calibration.envelope import grip_bands
    from racebench.qss_axles import lateral_limit_g

    ay_g = np.linspace(0.0, 1.0, 101) * np.where(np.arange(101) % 2, -1.0, 1.0)
    v = np.r_[np.full(101, 70.0), np.full(10, 90.0), 70.0] / 3.6
    ay = np.r_[ay_g, np.full(10, 0.5), np.nan] * G_MPS2
    (band,) = grip_bands(v, ay, f1)
    assert (band.low_kmh, band.high_kmh, band.samples) == (60.0, 80.0, 101)
    assert band.real_g == pytest.approx(0.90, abs=1e-12)
    assert band.model_g == pytest.approx(lateral_limit_g(f1, 70.0 / 3.6), rel=1e-12)
    with pytest.raises(ValueError, match="differ in length"):
        grip_bands(v[:-1], ay, f1)


def test_grip_warning_names_the_bands_below_the_real_car():
    from racebench.calibration.envelope import GripBand, grip_warning

    level = [GripBand(60, 80, 100, 2.0, 2.0), GripBand(80, 100, 100, 2.5, 2.4)]
    assert grip_warning(level) is None
    low = [GripBand(60, 80, 100, 2.0, 1.4), GripBand(80, 100, 100, 2.5, 2.0), GripBand(220, 240, 100, 3.0, 1.0)]
    message = grip_warning(low)
    assert "20%–30% below" in message and "60–100 km/h" in message  # the 220 km/h band is not judged


@pytest.mark.slow
def test_trace_calibration_reports_the_real_grip_envelope(shared_data, tmp_path):
    """A trace fit on the 2026 Sakhir test prints and records the real car's |acc_y| envelope; the
    committed f1-2026 is below it at low speed, and a recalibrated car's description is not doubled."""
    from racebench.harness.cli import main

    out = tmp_path / "f1-2026.toml"
    result = CliRunner().invoke(main, ["calibrate", "--vehicle", "f1-2026", "--target", "trace", "--fit", "mu=1.4:2.5",
                                       "--max-evals", "5", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "lateral grip" in result.output and "below the real car's" in result.output
    assert "done 1/1: line Sakhir (" in result.output and "done 1/5: fit: cost " in result.output  # a log's lines
    text = out.read_text()
    assert "#   60-80: 401, 2.25, " in text and "# WARNING: the car's lateral limit" in text
    car = load_vehicle(out)
    assert car.description.count("calibrated on Sakhir") == 1


def test_model_speed_is_read_at_the_real_samples_scaled_to_the_line():
    """A real lap of 50 m against a 100 m line whose speed equals its arc length: the real sample
    at 20 m reads the line at 40 m, and the lap's end wraps to the line's start."""
    from racebench.calibration.compare import speed_at_real_samples

    s_line = np.arange(0.0, 100.0, 10.0)
    v = speed_at_real_samples(s_line, s_line.copy(), 100.0, np.array([0.0, 20.0, 47.5, 50.0]))
    assert v == pytest.approx([0.0, 40.0, 45.0, 0.0])
