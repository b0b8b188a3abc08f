"""Key expressions and sample attachments.

Three families of keys carry a line:

* racebench's own, JSON: ``racebench/<vehicle>/raceline`` (default); its liveliness token is
  ``racebench/<vehicle>/raceline/@planner`` and the same key answers queries with the latest line.
* rmw_zenoh (ROS 2 with the zenoh RMW), CDR: ``<domain_id>/<fully qualified topic, no leading
  slash>/<DDS type name>/<type hash>``, e.g.
  ``0/global_waypoints/f110_msgs::msg::dds_::WpntArray_/RIHS01_745a…``.
* zenoh-bridge-ros2dds (DDS behind a bridge), CDR: the plain topic name without its leading
  slash, prefixed by the bridge's namespace if it has one: ``global_waypoints``.
"""

from __future__ import annotations

import json
import re
import struct
from dataclasses import asdict, dataclass

from racebench.errors import InputError

_CHUNK = re.compile(r"^[A-Za-z0-9_.\-:%@]+$")
_SHA256 = re.compile(r"[0-9a-f]{64}")
MAX_ATTACHMENT_BYTES = 4096


def check_key(key: str, what: str = "key") -> str:
    """A concrete key expression (no wildcards, no empty chunks)."""
    chunks = key.split("/")
    if not key or any(not c or not _CHUNK.match(c) for c in chunks):
        raise InputError(f"{what} '{key}' is not a valid zenoh key (chunks of [A-Za-z0-9_.-:%@], no '*', '$', '?', '#')")
    return key


def default_key(vehicle: str) -> str:
    return check_key(f"racebench/{vehicle or 'car'}/raceline")


def liveliness_key(key: str) -> str:
    return f"{key}/@planner"


def _topic(topic: str, namespace: str = "") -> str:
    parts = [p for p in (namespace.strip("/"), topic.strip("/")) if p]
    if not parts:
        raise InputError("topic: must not be empty")
    return "/".join(parts)


def rmw_zenoh_key(topic: str, ros_type: str, *, domain_id: int = 0, namespace: str = "") -> str:
    """rmw_zenoh's data key of a topic (see the module docstring)."""
    from racebench.bridge.ros import dds_type_name, type_hash

    if domain_id < 0 or domain_id > 232:
        raise InputError(f"domain_id must be in 0..232 (got {domain_id})")
    return check_key(f"{domain_id}/{_topic(topic, namespace)}/{dds_type_name(ros_type)}/{type_hash(ros_type)}",
                     "rmw_zenoh key")


def ros2dds_key(topic: str, *, namespace: str = "") -> str:
    """zenoh-bridge-ros2dds' key of a topic: its name, no leading slash, bridge namespace first."""
    return check_key(_topic(topic, namespace), "ros2dds key")


RMW_NODE_NAME = "racebench_bridge"
RMW_QOS_TRANSIENT_LOCAL_DEPTH1 = ":1:,1:,:,:,,"
"""rmw_zenoh's compact QoS: reliable (default), TRANSIENT_LOCAL, keep-last (default) depth 1."""


def _mangle(name: str) -> str:
    return "%" + name.strip("/").replace("/", "%") if name.strip("/") else "%"


def rmw_liveliness_keys(zid: str, topics: list[tuple[str, str]], *, domain_id: int = 0, namespace: str = "",
                        node_name: str = RMW_NODE_NAME) -> list[str]:
    """The graph tokens rmw_zenoh declares for a node and its publishers, so that the line's topics
    show up in ``ros2 node list`` / ``ros2 topic list``: one ``NN`` token, one ``MP`` per (topic,
    ROS type)::

        @ros2_lv/<domain>/<zid>/<node id>/<entity id>/MP/<enclave>/<namespace>/<node>/<topic>/<type>/<hash>/<qos>
    """
    from racebench.bridge.ros import dds_type_name, type_hash

    ns = _mangle(namespace)
    node = f"@ros2_lv/{domain_id}/{zid}/0/0/NN/%/{ns}/{node_name}"
    out = [node]
    for eid, (topic, ros_type) in enumerate(topics, start=1):
        out.append(f"@ros2_lv/{domain_id}/{zid}/0/{eid}/MP/%/{ns}/{node_name}/{_mangle(_topic(topic, namespace))}/"
                   f"{dds_type_name(ros_type)}/{type_hash(ros_type)}/{RMW_QOS_TRANSIENT_LOCAL_DEPTH1}")
    return out


# ---------------------------------------------------------------------------- attachments
@dataclass(frozen=True)
class Attachment:
    """What every racebench sample carries besides its payload (JSON in the zenoh attachment)."""

    publisher_id: str
    """Random per publisher instance: a new id means the publisher restarted."""
    seq: int
    """1, 2, 3, ... per publisher; a jump means lost samples."""
    stamp_ns: int
    """Publication time, ns since the UNIX epoch."""
    sha256: str
    """SHA-256 of the payload bytes."""
    encoding: str = "json"

    def to_bytes(self) -> bytes:
        return json.dumps(asdict(self), separators=(",", ":")).encode()

    @classmethod
    def parse(cls, data: bytes | None) -> "Attachment":
        """The attachment of a received sample, every field checked; InputError names the first
        one that is missing or wrong (``seq``/``stamp_ns`` integers in 0..2⁶³−1, ``sha256`` 64 hex
        digits, ``publisher_id`` 1..64 characters)."""
        if not data:
            raise InputError("attachment: missing")
        if len(data) > MAX_ATTACHMENT_BYTES:
            raise InputError(f"attachment: {len(data)} bytes, above the limit of {MAX_ATTACHMENT_BYTES}")
        try:
            d = json.loads(data)
        except (ValueError, RecursionError):
            raise InputError("attachment: not JSON") from None
        if not isinstance(d, dict):
            raise InputError("attachment: must be a JSON object")
        pid, sha, enc = d.get("publisher_id"), d.get("sha256"), d.get("encoding", "json")
        if not isinstance(pid, str) or not 1 <= len(pid) <= 64:
            raise InputError("attachment: publisher_id must be a string of 1..64 characters")
        for name in ("seq", "stamp_ns"):
            v = d.get(name)
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**63:
                raise InputError(f"attachment: {name} must be an integer in 0..2^63-1 (got {str(v)[:40]!r})")
        if not isinstance(sha, str) or not _SHA256.fullmatch(sha):
            raise InputError("attachment: sha256 must be 64 lowercase hex digits")
        if not isinstance(enc, str) or len(enc) > 32:
            raise InputError("attachment: encoding must be a short string")
        return cls(pid, d["seq"], d["stamp_ns"], sha, enc)

    @classmethod
    def from_bytes(cls, data: bytes | None) -> "Attachment | None":
        """:meth:`parse`, or None where it fails."""
        try:
            return cls.parse(data)
        except InputError:
            return None


RMW_ATTACHMENT_LAYOUTS = ("compact", "labelled")
"""rmw_zenoh's publication attachment, two generations (both zenoh's serializer, little endian):

* ``compact`` (rmw_zenoh ≥ 0.2.4): int64 sequence number, int64 source timestamp [ns], the GID
  as a byte buffer (LEB128 length 16, then 16 bytes): 33 bytes.
* ``labelled`` (rmw_zenoh 0.2.0–0.2.3, early Jazzy): each value after its name as a string
  (LEB128 length, UTF-8): ``"sequence_number"``, int64, ``"source_timestamp"``, int64,
  ``"source_gid"``, the GID buffer: 77 bytes. Each generation fails to parse the other's.
"""
_LABELS = ("sequence_number", "source_timestamp", "source_gid")


def _leb128(n: int) -> bytes:
    out = bytearray()
    while True:
        byte, n = n & 0x7F, n >> 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _zstr(text: str) -> bytes:
    raw = text.encode()
    return _leb128(len(raw)) + raw


def rmw_attachment(seq: int, stamp_ns: int, gid: bytes, layout: str = "compact") -> bytes:
    """rmw_zenoh's attachment of a publication in ``layout`` (see ``RMW_ATTACHMENT_LAYOUTS``)."""
    if len(gid) != 16:
        raise InputError(f"gid must be 16 bytes (got {len(gid)})")
    if layout == "compact":
        return struct.pack("<qq", seq, stamp_ns) + _leb128(16) + gid
    if layout == "labelled":
        seq_label, stamp_label, gid_label = (_zstr(x) for x in _LABELS)
        return (seq_label + struct.pack("<q", seq) + stamp_label + struct.pack("<q", stamp_ns) + gid_label
                + _leb128(16) + gid)
    raise InputError(f"rmw attachment layout must be one of {', '.join(RMW_ATTACHMENT_LAYOUTS)} (got {layout!r})")


def parse_rmw_attachment(data: bytes, layout: str = "compact") -> tuple[int, int, bytes]:
    """(seq, stamp [ns], GID) of an rmw_zenoh attachment; InputError if it is not in ``layout``."""
    data = bytes(data)
    if layout == "compact":
        if len(data) != 33 or data[16] != 16:
            raise InputError(f"rmw attachment: not the compact layout ({len(data)} bytes)")
        seq, stamp = struct.unpack_from("<qq", data)
        return seq, stamp, data[17:]
    pos, values = 0, []
    for label in _LABELS:
        want = _zstr(label)
        if data[pos:pos + len(want)] != want:
            raise InputError(f"rmw attachment: '{label}' not found at byte {pos} (not the labelled layout)")
        pos += len(want)
        if label != "source_gid":
            values.append(struct.unpack_from("<q", data, pos)[0])
            pos += 8
    if data[pos:pos + 1] != b"\x10" or len(data) != pos + 17:
        raise InputError("rmw attachment: source_gid is not 16 bytes")
    return values[0], values[1], data[pos + 1:]
