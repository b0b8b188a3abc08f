"""Publisher and subscriber in two processes over real zenoh sessions on loopback (no multicast).

Every wait is bounded (``wait_for`` / ``PublisherProcess.ask`` time out) and every child process
is told to exit, or killed, when its ``with`` block ends.
"""

import hashlib
import time

import pytest

from racebench.bridge import Attachment, LineSubscriber, open_session, rmw_zenoh_key, ros2dds_key
from racebench.bridge.gid import rmw_gid
from racebench.bridge.keys import parse_rmw_attachment
from racebench.bridge.ros import WPNT_ARRAY, decode_wpnt_array
from tests.bridge.helpers import PublisherProcess, circle_message, free_port, listen_config

KEY = "racebench/test/raceline"


def test_received_line_equals_sent_and_gap_is_detected():
    port = free_port()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub, \
            PublisherProcess(port, KEY) as pub:
        sent = pub.ask("publish 2.0")
        assert sub.wait_for(lambda s: s.latest is not None and s.latest.content_hash == sent, 10.0)
        got = sub.latest
        assert got.content_hash == sent == got.message.content_hash()
        assert got.message.to_json() == circle_message(v_mps=2.0).to_json()  # same content, byte for byte
        assert sub.planner_alive and sub.age_s() < 10.0 and not sub.is_stale(10.0) and sub.is_stale(0.0)
        # sequence 1 was sent; 4 now: 2 and 3 are missing
        pub.ask("publish 2.0 4")
        assert sub.wait_for(lambda s: s.stats.gaps == 1, 10.0), sub.stats
        assert sub.stats.lost == 2 and sub.stats.lines == 1  # same content: no new line
        assert sub.stats.corrupt == 0 and sub.stats.restarts == 0


def test_a_large_line_arrives_whole():
    port = free_port()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub, \
            PublisherProcess(port, KEY) as pub:
        sent = pub.ask("publish 2.0 - 50000")  # ~5 MB of JSON: far above one zenoh batch
        assert sub.wait_for(lambda s: s.latest is not None and s.latest.content_hash == sent, 20.0)
        assert sub.latest.message.n_points == 50000 and sub.stats.corrupt == 0


def test_late_joiner_gets_the_current_line():
    port = free_port()
    with open_session(listen_config(port)) as session:
        with PublisherProcess(port, KEY) as pub:
            sent = pub.ask("publish 2.5")
            time.sleep(0.3)  # published before anyone listens: only the queryable can deliver it now
            with LineSubscriber(session, KEY) as sub:
                update = sub.wait(10.0)
                assert update.content_hash == sent and update.via == "query"
                assert update.message.columns["vx_mps"][0] == pytest.approx(2.5)


def test_publisher_restart_is_picked_up():
    port = free_port()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub:
        with PublisherProcess(port, KEY) as pub:
            first = pub.ask("publish 2.0")
            assert sub.wait_for(lambda s: s.latest is not None and s.latest.content_hash == first, 10.0)
        assert sub.wait_for(lambda s: not s.planner_alive, 10.0)  # liveliness token gone
        with PublisherProcess(port, KEY) as pub:
            second = pub.ask("publish 3.0")
            assert sub.wait_for(lambda s: s.latest.content_hash == second, 10.0)
            assert sub.planner_alive
        assert sub.stats.restarts == 1 and sub.stats.gaps == 0 and sub.stats.lines == 2


def test_corrupt_payload_is_rejected():
    port = free_port()
    msg = circle_message()
    payload = msg.to_json()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub:
        bad = Attachment("forger", 0, time.time_ns(), hashlib.sha256(b"something else").hexdigest())
        session.put(KEY, payload, attachment=bad.to_bytes())
        assert sub.wait_for(lambda s: s.stats.corrupt == 1, 5.0)
        assert sub.latest is None


def test_ros_keys_carry_cdr_that_decodes_back():
    port = free_port()
    rmw_key, dds_key = rmw_zenoh_key("global_waypoints", WPNT_ARRAY), ros2dds_key("global_waypoints")
    got, graph = {}, []
    with open_session(listen_config(port)) as session:
        subs = [session.liveliness().declare_subscriber("@ros2_lv/0/**", lambda s: graph.append(str(s.key_expr)),
                                                        history=True)]
        subs += [session.declare_subscriber(k, lambda s, k=k: got.setdefault(k, (
            s.payload.to_bytes(), s.attachment.to_bytes() if s.attachment else b""))) for k in (rmw_key, dds_key)]
        with PublisherProcess(port, KEY, "--ros") as pub:
            deadline = time.monotonic() + 10.0
            while len(got) < 2 and time.monotonic() < deadline:
                pub.ask("publish 2.0")
                time.sleep(0.2)
        for s in subs:
            s.undeclare()
    assert set(got) == {rmw_key, dds_key}
    sent = circle_message(v_mps=2.0)
    for key, (data, att) in got.items():
        line, stamp_ns = decode_wpnt_array(data)
        assert line.n_points == sent.n_points and stamp_ns > 0
        for col in ("x_m", "y_m", "vx_mps", "d_left_m", "psi_rad"):
            assert line.columns[col] == pytest.approx(sent.columns[col]), (key, col)
    assert any("/NN/%/%/racebench_bridge" in k for k in graph), graph
    assert any(k.endswith("/%global_waypoints/f110_msgs::msg::dds_::WpntArray_/" + rmw_key.split("/")[-1]
                          + "/:1:,1:,:,:,,") for k in graph), graph
    seq, stamp, gid = parse_rmw_attachment(got[rmw_key][1])
    assert seq >= 1 and stamp > 0
    tokens = {k.split("/MP/")[1].split("/")[3]: k for k in graph if "/MP/" in k}  # topic → its publisher token
    assert gid == rmw_gid(tokens["%global_waypoints"]) != rmw_gid(tokens["%global_path"])
