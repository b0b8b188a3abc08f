"""The whole pipeline: synthetic telemetry with known answers, bad lap files, the real Sakhir
testing session, and telemetry from the wrong circuit."""

import json

import numpy as np
import pytest

from racebench.dataset.build import BuildOptions, build_track, dataset_payload
from racebench.dataset.files import load_expert_line, write_dataset
from racebench.errors import InputError
from racebench.plugins.telemetry.f1race import F1RaceLaps
from racebench.plugins.telemetry.tracinginsights import TracingInsightsLaps


@pytest.fixture(scope="module")
def synthetic_build(syn, sweepers, tmp_path_factory):
    """Eight good laps from random starts, one lap with a 15 m excursion, four broken files."""
    root = tmp_path_factory.mktemp("telemetry")
    rng = np.random.default_rng(11)
    laps = [syn.synthetic_lap(sweepers, lap, rng) for lap in range(10, 18)]
    laps.append(syn.synthetic_lap(sweepers, 18, rng, extra_d=syn.excursion(sweepers)))
    broken = [syn.synthetic_lap(sweepers, lap, rng) for lap in (19, 20, 21, 22)]
    folder = syn.write_f1race_layout(root, "Synthetic", laps + broken, units_m=None)
    data = {"x": broken[0].x.tolist(), "y": broken[0].y[:-5].tolist()}
    (folder / "lap_19.json").write_text(json.dumps(data))                      # unequal lengths
    y = broken[1].y.copy()
    y[40] = np.nan
    (folder / "lap_20.json").write_text(json.dumps({"x": broken[1].x.tolist(), "y": y.tolist()}))  # NaN
    text = (folder / "lap_21.json").read_text()
    (folder / "lap_21.json").write_text(text[: len(text) // 2])                # truncated
    frozen = {"x": [broken[3].x[0]] * 500, "y": [broken[3].y[0]] * 500}     # positions stuck
    (folder / "lap_22.json").write_text(json.dumps(frozen))
    session = F1RaceLaps().session("Synthetic", str(root))
    return build_track(session, sweepers, BuildOptions()), folder


@pytest.mark.slow
def test_transform_and_line_come_back(syn, sweepers, synthetic_build):
    build, _ = synthetic_build
    tf = build.result.registration.transform
    assert build.chosen == "corridor"
    assert abs(np.rad2deg(tf.theta_rad) - syn.THETA_DEG) < 0.1
    assert abs(tf.scale / syn.SCALE - 1.0) < 0.005
    d_true = syn.true_offset(sweepers, sweepers.s_m)
    rmse = np.sqrt(np.mean((build.result.average.d_m - d_true) ** 2))
    assert rmse < 0.3


@pytest.mark.slow
def test_bad_laps_are_rejected_with_the_file_named(synthetic_build):
    build, folder = synthetic_build
    rej = build.selection.rejected
    assert sorted(build.selection.laps) == list(range(10, 18))
    assert "lap_19.json" in rej[19] and "x has" in rej[19] and "but y has" in rej[19]
    assert "lap_20.json" in rej[20] and "y[40] is not a finite number" in rej[20]
    assert "lap_21.json" in rej[21] and "not valid JSON" in rej[21]
    assert "lap_22.json" in rej[22] and "distinct position points" in rej[22]
    assert "RMS from the median" in rej[18] or "registration residual" in rej[18]


@pytest.mark.slow
def test_dataset_files_serve_the_line(syn, sweepers, synthetic_build, tmp_path):
    build, _ = synthetic_build
    columns, meta, laps = dataset_payload(build, BuildOptions())
    write_dataset("Synthetic", columns, meta, laps, tmp_path)
    stored = json.loads((tmp_path / "Synthetic.json").read_text())
    assert stored["laps_used"] == list(range(10, 18))
    assert set(stored["laps_rejected"]) == {"18", "19", "20", "21", "22"}
    assert stored["registration"]["chosen"] == "corridor"
    assert {"centerline", "corridor"} <= set(stored["registration"])
    d = load_expert_line(sweepers, "Synthetic", tmp_path)
    np.testing.assert_allclose(d, build.result.average.d_m, atol=1e-6)
    coarse = sweepers.resampled(5.0)
    d5 = load_expert_line(coarse, "Synthetic", tmp_path)
    d_true = syn.true_offset(coarse, coarse.s_m)
    assert np.sqrt(np.mean((d5 - d_true) ** 2)) < 0.3


@pytest.mark.slow
def test_telemetry_of_another_circuit_is_refused(synthetic_build, chicane):
    _, folder = synthetic_build
    session = F1RaceLaps().session("Synthetic", str(folder.parent))
    with pytest.raises(InputError, match=r"registration residual [0-9.]+ m .*another circuit"):
        build_track(session, chicane, BuildOptions())


@pytest.fixture(scope="module")
def testing_session(syn):
    if not syn.has_data("telemetry/tracinginsights-2026-sakhir-testing"):
        pytest.skip("needs the shared Sakhir testing session")
    from racebench.plugins.tracks.tum import TumTracks

    src = TracingInsightsLaps()
    session = src.session("Sakhir", src.default_location())
    return session, TumTracks().load("Sakhir", 2.0)


@pytest.fixture(scope="module")
def testing_build(testing_session):
    session, track = testing_session
    return build_track(session, track, BuildOptions())


@pytest.mark.slow
def test_real_testing_session_builds(testing_build):
    """2026 Sakhir testing, VER: the 9-lap HARD run (laps 87-95) is chosen and the laps
    register with a small residual."""
    build = testing_build
    sel = build.selection
    assert sel.laps == list(range(87, 96))
    assert sel.stint == 14.0
    assert "pit in-lap" in sel.rejected[96] and "pit out-lap" in sel.rejected[86]
    assert "track status 12" in sel.rejected[15]
    q = build.quality
    assert q["residual_m"] < 3.5          # the line is not the centre line: ~3 m
    assert q["border_residual_m"] < 0.1
    assert q["spread_m"] < 0.2
    assert abs(q["theta_deg"]) < 0.5 and abs(q["scale"] / 0.1 - 1) < 0.01
    assert 2.0 < q["rmse_cl_m"] < 4.5


@pytest.mark.slow
def test_two_drivers_two_seasons_agree(syn, testing_session, testing_build):
    """VER in 2026 testing and PIA in the 2025 race drive Sakhir within a few decimetres."""
    if not syn.has_data("telemetry/f1-2025-race/Sakhir"):
        pytest.skip("needs the shared race telemetry")
    session, track = testing_session
    src = F1RaceLaps()
    race = build_track(src.session("Sakhir", src.default_location()), track, BuildOptions())
    diff = race.result.average.d_m - testing_build.result.average.d_m
    assert np.sqrt(np.mean(diff ** 2)) < 0.5
