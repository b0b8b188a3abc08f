"""Publish a line on zenoh: racebench's JSON key and, optionally, the ROS 2 bridges' CDR keys.

On every key each sample carries a sequence number, a timestamp and (racebench keys) the
SHA-256 of its payload as its zenoh attachment (:class:`~racebench.bridge.keys.Attachment`;
rmw_zenoh keys get rmw_zenoh's own attachment layout instead). Late joiners get the current
line: the racebench key answers queries with it, and the rmw_zenoh key keeps it in an
advanced-publisher cache (what a TRANSIENT_LOCAL subscription asks). A liveliness token says
the planner is up. Congestion control is BLOCK everywhere: a large line is delayed, never
dropped. On rmw_zenoh keys the publisher also declares rmw_zenoh's graph tokens (a node
``racebench_bridge`` and its publishers, TRANSIENT_LOCAL, depth 1), and each publisher's samples
carry the GID rmw_zenoh derives from its token (:func:`~racebench.bridge.gid.rmw_gid`), in the
attachment layout of ``RosTargets.rmw_attachment``. Sequence numbers start at 1, as rmw_zenoh's.
With ``republish_period_s`` the latest line is sent again periodically (a heartbeat that also
reaches VOLATILE subscribers that joined late).
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
import uuid
from dataclasses import dataclass

from racebench.bridge.gid import rmw_gid
from racebench.bridge.keys import (RMW_ATTACHMENT_LAYOUTS, Attachment, check_key, liveliness_key, rmw_attachment,
                                   rmw_liveliness_keys, rmw_zenoh_key, ros2dds_key)
from racebench.bridge.message import LineMessage
from racebench.errors import InputError

ROS_FLAVORS = ("none", "rmw_zenoh", "ros2dds", "both")


@dataclass(frozen=True)
class RosTargets:
    """Which ROS 2 keys also get the line (CDR), and under which topic names."""

    flavor: str = "none"
    waypoints_topic: str = "global_waypoints"
    """``f110_msgs/msg/WpntArray`` (the ForzaETH race stack's topic)."""
    path_topic: str = "global_path"
    """``nav_msgs/msg/Path``; empty: not published."""
    domain_id: int = 0
    namespace: str = ""
    rmw_attachment: str = "compact"
    """rmw_zenoh's attachment layout: ``compact`` (rmw_zenoh ≥ 0.2.4) or ``labelled`` (0.2.0–0.2.3)."""

    def __post_init__(self):
        if self.flavor not in ROS_FLAVORS:
            raise InputError(f"ros flavor must be one of {', '.join(ROS_FLAVORS)} (got {self.flavor!r})")
        if self.rmw_attachment not in RMW_ATTACHMENT_LAYOUTS:
            raise InputError(f"rmw attachment layout must be one of {', '.join(RMW_ATTACHMENT_LAYOUTS)} "
                             f"(got {self.rmw_attachment!r})")

    def rmw_topics(self) -> list[tuple[str, str]]:
        """(topic, ROS type) published on rmw_zenoh keys."""
        from racebench.bridge.ros import PATH, WPNT_ARRAY

        if self.flavor not in ("rmw_zenoh", "both"):
            return []
        return [(self.waypoints_topic, WPNT_ARRAY)] + ([(self.path_topic, PATH)] if self.path_topic else [])

    def keys(self) -> list[tuple[str, str, str]]:
        """(flavor, ROS type, key) for every key to publish on."""
        from racebench.bridge.ros import PATH, WPNT_ARRAY

        topics = [(WPNT_ARRAY, self.waypoints_topic)] + ([(PATH, self.path_topic)] if self.path_topic else [])
        out = []
        for ros_type, topic in topics:
            if self.flavor in ("rmw_zenoh", "both"):
                out.append(("rmw_zenoh", ros_type, rmw_zenoh_key(topic, ros_type, domain_id=self.domain_id,
                                                                 namespace=self.namespace)))
            if self.flavor in ("ros2dds", "both"):
                out.append(("ros2dds", ros_type, ros2dds_key(topic, namespace=self.namespace)))
        return out


def _encode_ros(ros_type: str, msg: LineMessage, stamp_ns: int) -> bytes:
    from racebench.bridge.ros import WPNT_ARRAY, path_cdr, wpnt_array_cdr

    return wpnt_array_cdr(msg, stamp_ns) if ros_type == WPNT_ARRAY else path_cdr(msg, stamp_ns)


class LinePublisher:
    """Publishes lines on ``key`` within an open session; use it as a context manager.

    >>> with open_session(cfg) as session, LinePublisher(session, "racebench/car/raceline") as pub:
    ...     pub.publish(message)
    """

    def __init__(self, session, key: str, *, ros: RosTargets | None = None,
                 republish_period_s: float | None = None):
        import zenoh
        import zenoh.ext

        if republish_period_s is not None and not republish_period_s > 0:
            raise InputError(f"republish_period_s must be > 0 (got {republish_period_s})")
        self.key = check_key(key)
        self.ros = ros or RosTargets()
        self.publisher_id = uuid.uuid4().hex[:16]
        self._lock = threading.Lock()
        self._seq = 0  # the first sample is 1, as in rmw_zenoh
        self._latest: tuple[bytes, bytes] | None = None  # payload, attachment of the racebench key
        self._latest_msg: LineMessage | None = None
        self._declared: list = []
        block = zenoh.CongestionControl.BLOCK
        reliable = zenoh.Reliability.RELIABLE
        self._pub = session.declare_publisher(self.key, congestion_control=block, reliability=reliable,
                                              encoding=zenoh.Encoding.APPLICATION_JSON)
        self._declared.append(self._pub)
        self._declared.append(session.declare_queryable(self.key, self._answer, complete=True))
        rmw_topics = self.ros.rmw_topics()
        tokens = rmw_liveliness_keys(str(session.zid()), rmw_topics, domain_id=self.ros.domain_id,
                                     namespace=self.ros.namespace) if rmw_topics else []
        gids = {ros_type: rmw_gid(token) for (_topic, ros_type), token in zip(rmw_topics, tokens[1:])}
        self._ros_pubs = []
        for flavor, ros_type, ros_key in self.ros.keys():
            if flavor == "rmw_zenoh":
                pub = zenoh.ext.declare_advanced_publisher(
                    session, ros_key, congestion_control=block, reliability=reliable,
                    encoding=zenoh.Encoding.APPLICATION_CDR, cache=zenoh.ext.CacheConfig(max_samples=1),
                    publisher_detection=True)
            else:
                pub = session.declare_publisher(ros_key, congestion_control=block, reliability=reliable,
                                                encoding=zenoh.Encoding.APPLICATION_CDR)
            gid = gids[ros_type] if flavor == "rmw_zenoh" else None
            self._ros_pubs.append((flavor, ros_type, ros_key, pub, gid))
            self._declared.append(pub)
        self._declared.append(session.liveliness().declare_token(liveliness_key(self.key)))
        for token_key in tokens:  # rmw_zenoh's graph: the node and its publishers appear in ros2 node/topic list
            self._declared.append(session.liveliness().declare_token(token_key))
        self._stop = threading.Event()
        self._thread = None
        if republish_period_s:
            self._thread = threading.Thread(target=self._heartbeat, args=(republish_period_s,), daemon=True,
                                            name=f"racebench-republish-{os.getpid()}")
            self._thread.start()

    # ------------------------------------------------------------------ publishing
    @property
    def ros_keys(self) -> list[str]:
        return [k for _f, _t, k, _p, _g in self._ros_pubs]

    @property
    def sequence(self) -> int:
        """The sequence number of the last sample sent (1, 2, ...; 0 before the first)."""
        return self._seq

    def publish(self, msg: LineMessage, *, sequence: int | None = None) -> Attachment:
        """Send ``msg`` on every key; returns the racebench attachment that went with it.

        ``sequence`` overrides the next sequence number (replays, tests of loss detection).
        """
        payload = msg.to_json()
        with self._lock:
            self._seq = self._seq + 1 if sequence is None else int(sequence)
            stamp_ns = time.time_ns()
            att = Attachment(self.publisher_id, self._seq, stamp_ns, hashlib.sha256(payload).hexdigest())
            self._latest = (payload, att.to_bytes())
            self._latest_msg = msg
            self._pub.put(payload, attachment=self._latest[1])
            self._put_ros(msg, self._seq, stamp_ns)
        return att

    def _put_ros(self, msg: LineMessage, seq: int, stamp_ns: int) -> None:
        for flavor, ros_type, _key, pub, gid in self._ros_pubs:
            data = _encode_ros(ros_type, msg, stamp_ns)
            if flavor == "rmw_zenoh":
                pub.put(data, attachment=rmw_attachment(seq, stamp_ns, gid, self.ros.rmw_attachment))
            else:
                pub.put(data)

    def _heartbeat(self, period_s: float) -> None:
        while not self._stop.wait(period_s):
            msg = self._latest_msg
            if msg is not None:
                self.publish(msg)

    def _answer(self, query) -> None:
        latest = self._latest
        if latest is not None:
            query.reply(self.key, latest[0], attachment=latest[1])

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Stop the heartbeat and undeclare everything (the liveliness token goes away)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        while self._declared:
            obj = self._declared.pop()
            try:
                obj.undeclare()
            except Exception:  # the session may already be closed
                pass

    def __enter__(self) -> "LinePublisher":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
