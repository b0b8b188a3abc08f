"""The line message, its JSON and CDR encodings, key expressions, and the import layering."""

import subprocess
import sys

import numpy as np
import pytest

from racebench.bridge import LineMessage, LineMeta, RosTargets, default_key, message_from_raceline, rmw_zenoh_key, ros2dds_key
from racebench.bridge.keys import Attachment, check_key, parse_rmw_attachment, rmw_attachment
from racebench.bridge.ros import PATH, WPNT_ARRAY, decode_path, decode_wpnt_array, path_cdr, type_hash, wpnt_array_cdr
from racebench.errors import InputError
from racebench.plugins.solvers.qss import solve_qss
from racebench.plugins.tracks.builtin import BuiltinTracks
from racebench.raceline import Raceline
from tests.bridge.helpers import ROOT, circle_message, env


@pytest.fixture(scope="module")
def robo_message(roboracer):
    track = BuiltinTracks().load("roboracer-l", 0.1)
    line = solve_qss(Raceline(track, np.zeros(track.n_points)), roboracer)
    return message_from_raceline(line, LineMeta(track=track.name, vehicle="roboracer", initializer="cl",
                                                solver="qss", run_key="abc"))


def test_message_from_raceline_and_json_round_trip(robo_message):
    m = robo_message
    assert m.meta.lap_time_s == pytest.approx(6.89, abs=0.05) and m.meta.created_utc
    assert m.columns["s_m"][0] == 0 and np.all(np.diff(m.columns["s_m"]) > 0)
    assert np.all(np.abs(m.columns["psi_rad"]) <= np.pi)
    assert np.allclose(m.columns["d_left_m"] + m.columns["d_right_m"], 1.8)  # the track is 1.8 m wide
    back = LineMessage.from_json(m.to_json())
    assert back.meta == m.meta and back.content_hash() == m.content_hash()
    for c in m.columns:
        assert np.allclose(back.columns[c], m.columns[c], atol=1e-8)


def test_cdr_bytes_decode_back(robo_message):
    m = robo_message
    line, stamp = decode_wpnt_array(wpnt_array_cdr(m, 1_700_000_000_123_456_789))
    assert stamp == 1_700_000_000_123_456_789 and line.meta.frame_id == "map"
    for c in m.columns:
        assert np.array_equal(line.columns[c], m.columns[c]), c
    x, y, yaw = decode_path(path_cdr(m, 5))
    assert np.array_equal(x, m.x_m) and np.allclose(yaw, m.psi_rad)


def test_key_expressions():
    assert default_key("roboracer") == "racebench/roboracer/raceline"
    # rmw_zenoh's documented example: std_msgs/String on /chatter
    assert type_hash("std_msgs/msg/String") == "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    key = rmw_zenoh_key("/global_waypoints", WPNT_ARRAY, domain_id=3, namespace="/car1")
    assert key.startswith("3/car1/global_waypoints/f110_msgs::msg::dds_::WpntArray_/RIHS01_")
    assert rmw_zenoh_key("global_path", PATH).startswith("0/global_path/nav_msgs::msg::dds_::Path_/RIHS01_")
    assert ros2dds_key("/global_waypoints") == "global_waypoints"
    assert ros2dds_key("global_waypoints", namespace="car1") == "car1/global_waypoints"
    with pytest.raises(InputError, match="key"):
        check_key("racebench/*/raceline")


def test_attachments():
    a = Attachment("p1", 7, 123, "ab" * 32)
    assert Attachment.from_bytes(a.to_bytes()) == a and Attachment.from_bytes(b"junk") is None


def test_rmw_attachment_layouts_byte_for_byte():
    """seq 7, stamp 123 ns, GID 00 01 … 0f: the bytes of rmw_zenoh ≥ 0.2.4 (compact) and 0.2.0–0.2.3
    (labelled), which zenoh's own serializer writes for the same values."""
    from zenoh.ext import Int64, z_serialize

    gid = bytes(range(16))
    compact = bytes.fromhex("0700000000000000" "7b00000000000000" "10" "000102030405060708090a0b0c0d0e0f")
    labelled = bytes.fromhex("0f" + b"sequence_number".hex() + "0700000000000000"
                             "10" + b"source_timestamp".hex() + "7b00000000000000"
                             "0a" + b"source_gid".hex() + "10" "000102030405060708090a0b0c0d0e0f")
    assert rmw_attachment(7, 123, gid) == compact == z_serialize((Int64(7), Int64(123), gid)).to_bytes()
    assert rmw_attachment(7, 123, gid, "labelled") == labelled == z_serialize(
        ("sequence_number", Int64(7), "source_timestamp", Int64(123), "source_gid", gid)).to_bytes()
    assert len(compact) == 33 and len(labelled) == 77
    assert parse_rmw_attachment(compact) == parse_rmw_attachment(labelled, "labelled") == (7, 123, gid)
    with pytest.raises(InputError, match="not the compact layout"):
        parse_rmw_attachment(labelled)
    with pytest.raises(InputError, match="'sequence_number' not found"):
        parse_rmw_attachment(compact, "labelled")
    with pytest.raises(InputError, match="layout must be one of compact, labelled"):
        rmw_attachment(7, 123, gid, "v0")
    with pytest.raises(InputError, match="layout must be one of compact, labelled"):
        RosTargets("rmw_zenoh", rmw_attachment="v0")


def test_bad_messages_are_one_line_errors():
    m = circle_message()
    with pytest.raises(InputError, match="missing column"):
        LineMessage(LineMeta(), {k: v for k, v in m.columns.items() if k != "vx_mps"})
    with pytest.raises(InputError, match="schema"):
        LineMessage.from_json(b'{"schema": "other"}')


def test_bridge_library_does_not_import_harness_or_plugins():
    code = ("import sys, racebench.bridge, racebench.bridge.drive, racebench.bridge.plot, racebench.bridge.lines;"
            "bad = sorted(m for m in sys.modules if m.startswith(('racebench.harness', 'racebench.plugins')));"
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env(), cwd=ROOT,
                          timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_schema_checks_name_the_field():
    import json

    good = json.loads(circle_message(n=10).to_json())
    assert LineMessage.from_json(json.dumps(good)).meta.lap_time_s == pytest.approx(good["meta"]["lap_time_s"])
    cases = [({"meta": {**good["meta"], "lap_time_s": True}}, "meta.lap_time_s"),
             ({"meta": {**good["meta"], "lap_time_s": -1}}, "meta.lap_time_s"),
             ({"meta": {**good["meta"], "run_key": "k" * 300}}, "meta.run_key must be a string of at most 256"),
             ({"meta": {**good["meta"], "n_points": 11}}, "meta.n_points is 11 but the columns have 10"),
             ({"columns": {**good["columns"], "y_m": [[1.0]] * 10}}, "column y_m must be a flat list"),
             ({"columns": {**good["columns"], "y_m": [1.0] * 9}}, "one length in 3..100000"),
             ({"columns": {k: v for k, v in good["columns"].items() if k != "d_m"}}, "missing column d_m")]
    for change, reason in cases:
        with pytest.raises(InputError, match=reason.replace("(", r"\(").replace(".", r"\.")):
            LineMessage.from_json(json.dumps({**good, **change}))
    with pytest.raises(InputError, match=r"column vx_mps: 1 value\(s\) not finite"):
        LineMessage(LineMeta(), {**circle_message().columns, "vx_mps": np.r_[np.inf, np.ones(199)]})


def test_attachment_fields_are_checked():
    good = Attachment("p1", 7, 123, "ab" * 32)
    assert Attachment.parse(good.to_bytes()) == good
    for raw, reason in ((b'{"publisher_id": "p1", "seq": true, "stamp_ns": 1, "sha256": "' + b"ab" * 32 + b'"}', "seq"),
                        (b'{"publisher_id": "p1", "seq": -1, "stamp_ns": 1, "sha256": "' + b"ab" * 32 + b'"}', "seq"),
                        (b'{"publisher_id": "", "seq": 1, "stamp_ns": 1, "sha256": "' + b"ab" * 32 + b'"}', "publisher_id"),
                        (b'{"publisher_id": "p1", "seq": 1, "stamp_ns": 1, "sha256": "AB"}', "sha256"),
                        (b"x" * 5000, "above the limit of 4096"), (None, "missing")):
        with pytest.raises(InputError, match=reason):
            Attachment.parse(raw)
