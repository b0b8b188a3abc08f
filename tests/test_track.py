"""The track model: geometry with known answers, Frenet round trips, and bad input."""

import numpy as np
import pytest

from racebench.errors import InputError
from racebench.track import Track, read_track_csv
from tests.conftest import circle_points


def test_circle_geometry_is_exact(circle_track):
    t = circle_track
    assert t.length_m == pytest.approx(2 * np.pi * 100.0, rel=1e-5)
    assert np.allclose(np.diff(t.s_m), t.step_m)
    assert t.step_m == pytest.approx(2.0, rel=0.01)
    assert np.allclose(t.kappa_radpm, 1 / 100.0, rtol=1e-4)
    assert np.allclose(np.hypot(t.x_m, t.y_m), 100.0, atol=1e-3)
    # heading of a counter-clockwise circle is the polar angle + 90°
    assert np.allclose(np.diff(t.heading_rad), t.step_m / 100.0, rtol=1e-4)


def test_normal_points_left_and_borders(circle_track):
    left, right = circle_track.borders()
    assert np.allclose(np.hypot(*left.T), 95.0, atol=1e-3)  # CCW: left is inside
    assert np.allclose(np.hypot(*right.T), 105.0, atol=1e-3)


def test_frenet_round_trip_circle(circle_track):
    t = circle_track
    rng = np.random.default_rng(0)
    s = rng.uniform(0, t.length_m, 1000)
    d = rng.uniform(-4, 4, 1000)
    x, y = t.to_cartesian(s, d)
    assert np.allclose(np.hypot(x, y), 100.0 - d, atol=1e-6)
    s2, d2 = t.to_frenet(x, y)
    gap = np.abs((s2 - s + t.length_m / 2) % t.length_m - t.length_m / 2)
    assert gap.max() < 1e-6 and np.abs(d2 - d).max() < 1e-6


def test_frenet_wraps_at_start_finish(circle_track):
    t = circle_track
    s = np.array([t.length_m - 0.3, 0.0, 0.2, t.length_m + 0.5, -0.5])
    x, y = t.to_cartesian(s, np.zeros_like(s))
    s2, _ = t.to_frenet(x, y)
    assert np.allclose(s2, np.mod(s, t.length_m), atol=1e-6)
    assert np.all((s2 >= 0) & (s2 < t.length_m))


def test_all_tum_tracks_load_and_round_trip(shared_data):
    folder = shared_data / "tracks" / "tum-racetrack-database" / "tracks"
    paths = sorted(folder.glob("*.csv"))
    assert len(paths) == 21
    rng = np.random.default_rng(1)
    for path in paths:
        t = read_track_csv(path)
        assert np.allclose(np.diff(t.s_m), 2.0, rtol=0.01), path.name
        s = rng.uniform(0, t.length_m, 500)
        d = rng.uniform(-0.8, 0.8, 500) * np.minimum(t.interp(t.w_left_m, s), t.interp(t.w_right_m, s))
        x, y = t.to_cartesian(s, d)
        s2, d2 = t.to_frenet(x, y)
        x2, y2 = t.to_cartesian(s2, d2)
        assert np.hypot(x2 - x, y2 - y).max() < 1e-3, path.name  # < 1 mm
        assert np.abs(d2 - d).max() < 1e-3, path.name


def test_tum_track_follows_raw_points(shared_data):
    path = shared_data / "tracks" / "tum-racetrack-database" / "tracks" / "Monza.csv"
    raw = np.loadtxt(path, delimiter=",", comments="#")
    t = read_track_csv(path)
    _, d = t.to_frenet(raw[:, 0], raw[:, 1])
    assert np.abs(d).max() < 0.5  # smoothing moves the line by centimetres, not metres
    assert t.length_m == pytest.approx(5790, rel=0.01)


def test_resampled_keeps_geometry(circle_track):
    t = circle_track.resampled(0.5)
    assert t.step_m == pytest.approx(0.5, rel=0.01)
    assert np.allclose(t.kappa_radpm, 0.01, rtol=1e-4)


def test_check_fits_names_first_narrow_s(circle_track):
    circle_track.check_fits(9.0)
    with pytest.raises(InputError, match=r"too narrow .* at s = 0\.0 m"):
        circle_track.check_fits(10.5)


# ------------------------------------------------------------------- bad input
def write(tmp_path, text, name="t.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def csv_text(x, y, wr, wl):
    rows = "\n".join(f"{a:.6f},{b:.6f},{c:.3f},{d:.3f}" for a, b, c, d in zip(x, y, wr, wl))
    return "# x_m,y_m,w_tr_right_m,w_tr_left_m\n" + rows + "\n"


@pytest.fixture
def good_rows():
    return [list(r) for r in zip(*circle_points(50.0, n=60, half_width_m=4.0))]


def rows_text(rows):
    return csv_text(*zip(*rows))


def test_good_csv_loads(tmp_path, good_rows):
    t = read_track_csv(write(tmp_path, rows_text(good_rows)))
    assert t.name == "t" and t.length_m == pytest.approx(2 * np.pi * 50, rel=1e-3)


def test_non_numeric_names_file_and_line(tmp_path, good_rows):
    text = rows_text(good_rows).splitlines()
    text[5] = "1.0,abc,4,4"
    p = write(tmp_path, "\n".join(text))
    with pytest.raises(InputError, match=r"t\.csv: line 6: not a number"):
        read_track_csv(p)


def test_wrong_column_count(tmp_path, good_rows):
    text = rows_text(good_rows).splitlines()
    text[3] = "1.0,2.0,4"
    with pytest.raises(InputError, match=r"line 4: expected 4 comma-separated values, got 3"):
        read_track_csv(write(tmp_path, "\n".join(text)))


def test_nan_names_row_and_column(tmp_path, good_rows):
    good_rows[7][2] = float("nan")
    with pytest.raises(InputError, match=r"row 8: w_tr_right_m is not a finite number"):
        read_track_csv(write(tmp_path, rows_text(good_rows)))


@pytest.mark.parametrize("value", [0.0, -1.5])
def test_non_positive_width(tmp_path, good_rows, value):
    good_rows[10][3] = value
    with pytest.raises(InputError, match=r"row 11: w_tr_left_m must be > 0"):
        read_track_csv(write(tmp_path, rows_text(good_rows)))


def test_too_few_points(tmp_path, good_rows):
    with pytest.raises(InputError, match=r"at least 8 points \(got 5\)"):
        read_track_csv(write(tmp_path, rows_text(good_rows[:5])))


def test_empty_file(tmp_path):
    with pytest.raises(InputError, match="no data rows"):
        read_track_csv(write(tmp_path, "# x_m,y_m,w_tr_right_m,w_tr_left_m\n"))


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_track_csv(tmp_path / "nope.csv")


def test_non_closed_line(tmp_path, good_rows):
    with pytest.raises(InputError, match="not closed"):
        read_track_csv(write(tmp_path, rows_text(good_rows[:40])))  # two thirds of a circle


@pytest.mark.parametrize("n", [80, 81])  # through a shared vertex, and between vertices
def test_figure_eight_is_a_crossover_not_an_error(tmp_path, n):
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    x, y = 100 * np.sin(phi), 50 * np.sin(2 * phi)  # a figure eight: passes half a lap apart
    w = np.full(n, 3.0)
    with pytest.warns(UserWarning, match=r"t\.csv: crossover at \(-?0\.0, -?0\.0\) m: s = .* passes s = .* at 90°"):
        track = read_track_csv(write(tmp_path, csv_text(x, y, w, w)))
    (c,) = track.crossovers
    assert c.s_b_m - c.s_a_m == pytest.approx(track.length_m / 2, rel=0.01)


@pytest.mark.parametrize("a_m, b_m", [(30.0, 20.0), (30.0, 25.0)])
def test_small_loop_close_along_the_line_is_an_error(tmp_path, a_m, b_m):
    # a limaçon's inner loop: the passes cross only ~30 m apart along the line (< 2π·6 m)
    th = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = b_m + a_m * np.cos(th)
    w = np.full(400, 3.0)
    with pytest.raises(InputError, match=r"t\.csv: reference line intersects itself: the segment after row \d+ crosses"):
        read_track_csv(write(tmp_path, csv_text(r * np.cos(th), r * np.sin(th), w, w)))


def test_crossing_close_along_the_grid_names_both_s():
    # the same loop on an exact grid (no raw rows): the error names both s
    th = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    r = 20.0 + 30.0 * np.cos(th)
    x, y = r * np.cos(th), r * np.sin(th)
    u = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x, append=x[0]), np.diff(y, append=y[0])))])
    s = np.linspace(0.0, u[-1], 300, endpoint=False)  # a constant arc-length grid
    gx, gy = np.interp(s, u, np.append(x, x[0])), np.interp(s, u, np.append(y, y[0]))
    with pytest.raises(InputError, match=r"^loop: reference line intersects itself at s = [\d.]+ m and s = [\d.]+ m, only"):
        Track.from_grid(gx, gy, np.full(300, 3.0), np.full(300, 3.0), length_m=float(u[-1]), name="loop")


def test_bad_step():
    with pytest.raises(InputError, match="step_m must be > 0"):
        Track.from_points(*circle_points(50.0), name="c", step_m=0.0)


def test_ring_narrower_than_its_width_is_rejected_naming_track_and_s(tmp_path):
    # a 3 m ring with ±6 m: the inner border lies 3 m beyond the centre of the ring
    x, y, w, _ = circle_points(3.0, n=120, half_width_m=6.0)
    path = write(tmp_path, csv_text(x, y, w, w), name="ring.csv")
    with pytest.raises(InputError, match=r"ring\.csv: at s = 0\.0 m the left border \(6\.00 m from the "
                                         r"reference line\) lies beyond the centre of curvature \(radius 2\.99 m"):
        read_track_csv(path, step_m=0.5)
    th = np.linspace(0.0, 2 * np.pi, 60, endpoint=False)  # the same on an exact grid
    with pytest.raises(InputError, match=r"^ring: at s = 0\.0 m the left border .*folds over itself there$"):
        Track.from_grid(3 * np.cos(th), 3 * np.sin(th), np.full(60, 6.0), np.full(60, 6.0),
                        length_m=6 * np.pi, name="ring")
    # clockwise: the right border is the inner one; the error names where it first folds
    w_r = np.full(60, 1.0)
    w_r[40:] = 6.0
    with pytest.raises(InputError, match=r"at s = 1[0-9]\.\d m the right border"):
        Track.from_grid(3 * np.cos(-th), 3 * np.sin(-th), w_r, np.full(60, 1.0), length_m=6 * np.pi, name="cw")


def test_width_up_to_the_radius_is_accepted():
    # R = 10 m, ±4 m (the ring) and a border exactly at the centre of curvature
    Track.from_points(*circle_points(10.0, n=200, half_width_m=4.0), name="ring10", step_m=0.5)
    th = np.linspace(0.0, 2 * np.pi, 100, endpoint=False)
    Track.from_grid(8 * np.cos(th), 8 * np.sin(th), np.full(100, 1.0), np.full(100, 8.0),
                    length_m=16 * np.pi, name="ring8")


def test_a_track_file_beyond_the_point_limit_is_refused_in_one_line(tmp_path):
    from racebench.limits import MAX_TRACK_POINTS

    rows = "1,2,3,4\n" * (MAX_TRACK_POINTS + 1)  # refused while reading, before any fit
    with pytest.raises(InputError, match=r"t.csv: data rows: 100,001 exceeds .*limits.MAX_TRACK_POINTS"):
        read_track_csv(write(tmp_path, rows))


def test_a_track_file_beyond_the_size_limit_is_refused_unread(tmp_path):
    from racebench.limits import MAX_TRACK_FILE_BYTES

    path = tmp_path / "huge.csv"
    with open(path, "wb") as fh:
        fh.truncate(MAX_TRACK_FILE_BYTES + 1)
    with pytest.raises(InputError, match=r"huge.csv: .* bytes exceed .*MAX_TRACK_FILE_BYTES"):
        read_track_csv(path)


@pytest.mark.parametrize("scale", [1e300, 3e6])
def test_absurd_coordinates_are_refused_naming_row_and_column(tmp_path, good_rows, scale):
    rows = [[x * scale, y * scale, wr, wl] for x, y, wr, wl in good_rows]
    with pytest.raises(InputError, match=r"t.csv: row 1: x_m = .* is beyond ±1e\+08 m .*MAX_COORD_M"):
        read_track_csv(write(tmp_path, rows_text(rows)))


def test_a_track_longer_than_the_limit_is_refused_before_it_is_sampled(tmp_path, good_rows):
    rows = [[x * 1e4, y * 1e4, wr, wl] for x, y, wr, wl in good_rows]  # a 3 000 km circle
    with pytest.raises(InputError, match=r"t.csv: the reference line is 3,14.* m long, .*MAX_TRACK_LENGTH_M"):
        read_track_csv(write(tmp_path, rows_text(rows)))


def test_absurd_widths_are_refused(tmp_path, good_rows):
    good_rows[3][3] = 5e4
    with pytest.raises(InputError, match=r"row 4: w_tr_left_m = 50000 is beyond ±1000 m .*MAX_HALF_WIDTH_M"):
        read_track_csv(write(tmp_path, rows_text(good_rows)))


def test_a_step_that_makes_too_many_grid_points_is_refused_with_the_smallest_step():
    with pytest.raises(InputError, match=r"a 0.0001 m step gives 62,831,853 grid points .*MAX_GRID_POINTS.*"
                                         r"use a step of at least 0.0251 m"):
        Track.from_points(*circle_points(1000.0), name="big", step_m=1e-4)


def dumbbell(gap_m: float, neck_m: float = 300.0, lobe_m: float = 60.0, n: int = 2000):
    """Two round lobes joined by a neck where the passes run parallel ``gap_m`` apart (centre to
    centre); its tightest radius is 17 m, so only the corridors' overlap can be wrong with it."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    x = (neck_m / 2 + lobe_m) * np.cos(t)
    squeeze = np.exp(-(x / (neck_m / 3)) ** 4)
    y = np.sign(np.sin(t)) * (lobe_m * np.abs(np.sin(t)) * (1 - squeeze) + gap_m / 2 * squeeze)
    return x, y


def test_passes_whose_corridors_overlap_are_rejected_naming_both_s():
    x, y = dumbbell(8.0)
    narrow = Track.from_points(x, y, np.full(len(x), 3.5), np.full(len(x), 3.5), name="apart")  # 1 m between
    assert 1 / np.abs(narrow.kappa_radpm).max() > 15.0
    with pytest.raises(InputError, match=r"wide: the left border at s = \d+\.\d m crosses the left border at "
                                         r"s = \d+\.\d m \(\d+ m apart along the line\): the corridors of two passes"):
        Track.from_points(x, y, np.full(len(x), 7.0), np.full(len(x), 7.0), name="wide")  # 14 m wide, 8 m apart


def test_one_wide_side_that_reaches_the_other_pass_is_rejected():
    x, y = dumbbell(8.0)
    left, right = np.full(len(x), 1.0), np.full(len(x), 1.0)
    left[(np.abs(x) < 50) & (y < 0)] = 10.0  # the lower pass's inner border reaches past the upper pass
    with pytest.raises(InputError, match=r"lopsided: the left border at .* crosses the (left|right) border"):
        Track.from_points(x, y, right, left, name="lopsided")
