"""The subscriber against hostile samples: every one rejected with its reason, none poisons the link.

One zenoh session on loopback (no multicast, no other process): samples put on it reach its own
subscriber, so each test is fast.
"""

import hashlib
import json
import time

from racebench.bridge import Attachment, LinePublisher, LineSubscriber, open_session
from racebench.bridge.message import MAX_POINTS
from racebench.bridge.subscriber import MAX_SEQ_JUMP
from tests.bridge.helpers import circle_message, free_port, listen_config

KEY = "racebench/hostile/raceline"


def _body(**changes) -> dict:
    body = json.loads(circle_message(n=20).to_json())
    for path, value in changes.items():
        where, name = path.split("__")
        body[where][name] = value
    return body


def _put(session, payload: bytes, *, publisher_id="forger", seq=1, attachment: bytes | None = None) -> None:
    """Put ``payload`` with a valid hash (a forger can compute one) unless ``attachment`` is given."""
    att = attachment or Attachment(publisher_id, seq, time.time_ns(), hashlib.sha256(payload).hexdigest()).to_bytes()
    session.put(KEY, payload, attachment=att)


HOSTILE = {
    "lap_time_s": (json.dumps(_body(meta__lap_time_s="fast")).encode(), "meta.lap_time_s must be a finite number"),
    "NaN column": (json.dumps(_body(columns__x_m=[float("nan")] * 20)).encode(), "column x_m: 20 value(s) not finite"),
    "track object": (json.dumps(_body(meta__track={"x": 1})).encode(), "meta.track must be a string"),
    "column of strings": (json.dumps(_body(columns__vx_mps=["1"] * 20)).encode(), "column vx_mps must be a flat list"),
    "columns a list": (json.dumps({**_body(), "columns": [1, 2]}).encode(), "columns must be an object"),
    "zero speed": (json.dumps(_body(columns__vx_mps=[0.0] * 20)).encode(), "speeds must be > 0"),
    "too many points": (json.dumps({"schema": "racebench.raceline/1", "meta": {},
                                    "columns": {c: [1] * (MAX_POINTS + 1) for c in _body()["columns"]}}).encode(),
                        f"at most {MAX_POINTS} numbers"),
    "not JSON": (b"\xff\xfe", "not valid JSON"),
}


def test_hostile_payloads_are_rejected_with_their_reason():
    port = free_port()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub:
        for payload, _reason in HOSTILE.values():
            _put(session, payload)
        for bad_att in (b'{"publisher_id": "p", "seq": "1", "stamp_ns": 1, "sha256": "' + b"a" * 64 + b'"}',
                        b'{"publisher_id": "p", "seq": 1.5, "stamp_ns": 1, "sha256": "' + b"a" * 64 + b'"}',
                        b'[1, 2]', b"junk"):
            _put(session, circle_message().to_json(), attachment=bad_att)
        n = len(HOSTILE) + 4
        assert sub.wait_for(lambda s: s.stats.received == n, 10.0), sub.stats
        assert sub.stats.corrupt == n and sub.latest is None and sub.stats.lines == 0
        events = "\n".join(sub.stats.events)
        for name, (_payload, reason) in HOSTILE.items():
            assert reason in events, (name, events)
        for reason in ("seq must be an integer in 0..2^63-1 (got '1')", "(got '1.5')", "must be a JSON object",
                       "attachment: not JSON"):
            assert reason in events, (reason, events)
        # the link still works: a real line after all that is taken
        with LinePublisher(session, KEY) as pub:
            pub.publish(circle_message(v_mps=2.0))
            assert sub.wait_for(lambda s: s.latest is not None, 5.0) and sub.stats.corrupt == n


def test_a_spoofed_huge_sequence_number_does_not_stop_the_real_line():
    """A forger with the real publisher's id and seq 10^15: rejected, never the baseline, so the
    real publisher's next sample (seq 2) is still taken."""
    port = free_port()
    real_1, forged, real_2 = circle_message(v_mps=2.0), circle_message(v_mps=9.0), circle_message(v_mps=2.5)
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub, \
            LinePublisher(session, KEY) as pub:
        pub.publish(real_1)
        assert sub.wait_for(lambda s: s.latest is not None, 5.0)
        _put(session, forged.to_json(), publisher_id=pub.publisher_id, seq=10**15)
        assert sub.wait_for(lambda s: s.stats.corrupt == 1, 5.0), sub.stats
        last = sub.stats.events[-1]
        assert f"seq jumps from 1 to {10**15}" in last and f"more than {MAX_SEQ_JUMP}" in last, last
        assert pub.publish(real_2).seq == 2
        assert sub.wait_for(lambda s: s.latest.content_hash == real_2.content_hash(), 5.0), sub.stats
        assert sub.stats.gaps == 0 and sub.stats.lines == 2 and sub.stats.corrupt == 1  # (the start query may
        # repeat seq 1: a duplicate)


def test_a_second_publisher_on_the_key_is_reported():
    port = free_port()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub, \
            LinePublisher(session, KEY) as first, LinePublisher(session, KEY) as second:
        first.publish(circle_message(v_mps=2.0))
        assert sub.wait_for(lambda s: s.latest is not None, 5.0)
        second.publish(circle_message(v_mps=3.0))
        assert sub.wait_for(lambda s: s.stats.conflicts == 1, 5.0), sub.stats
        assert f"publisher {second.publisher_id} on '{KEY}' while {first.publisher_id} is still up" in sub.stats.events[-1]
        first.publish(circle_message(v_mps=2.0))
        assert sub.wait_for(lambda s: s.stats.conflicts == 2, 5.0), sub.stats
        assert f"publisher {first.publisher_id} is back after {second.publisher_id} took over" in sub.stats.events[-1]
        assert sub.stats.restarts == 0 and sub.stats.corrupt == 0


def test_a_late_replay_of_a_replaced_publisher_is_a_duplicate_not_a_conflict():
    """A start query answered late replays the first publisher's last sample after a second one took
    over (seen in CI under load): the subscriber knows that seq and counts a duplicate."""
    port = free_port()
    with open_session(listen_config(port)) as session, LineSubscriber(session, KEY) as sub, \
            LinePublisher(session, KEY) as first, LinePublisher(session, KEY) as second:
        first_msg = circle_message(v_mps=2.0)
        first.publish(first_msg)
        assert sub.wait_for(lambda s: s.latest is not None, 5.0)
        second.publish(circle_message(v_mps=3.0))
        assert sub.wait_for(lambda s: s.stats.conflicts == 1, 5.0), sub.stats
        duplicates = sub.stats.duplicates
        _put(session, first_msg.to_json(), publisher_id=first.publisher_id, seq=1)
        assert sub.wait_for(lambda s: s.stats.duplicates == duplicates + 1, 5.0), sub.stats
        assert sub.stats.conflicts == 1 and sub.latest.attachment.publisher_id == second.publisher_id
