"""ROS 2 CDR encodings of a line, in pure Python (the ``rosbags`` typestore; no ROS install).

Two message types:

``f110_msgs/msg/WpntArray`` (the ForzaETH race stack's ``/global_waypoints``)::

    std_msgs/Header header
    Wpnt[] wpnts          # int32 id; float64 s_m, d_m, x_m, y_m, d_right, d_left,
                          # psi_rad, kappa_radpm, vx_mps, ax_mps2

``nav_msgs/msg/Path``: a header and ``geometry_msgs/PoseStamped[] poses`` (position and yaw as a
quaternion about z).

Field mapping of a :class:`~racebench.bridge.message.LineMessage`: ``s_m``, ``x_m``, ``y_m``,
``psi_rad`` (REP 103), ``kappa_radpm``, ``vx_mps``, ``ax_mps2`` one to one; ``d_m`` the line's
offset from the reference line; ``d_left`` / ``d_right`` the room to the borders.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from racebench.bridge.message import LineMessage, LineMeta

WPNT_MSG = """\
int32 id
float64 s_m
float64 d_m
float64 x_m
float64 y_m
float64 d_right
float64 d_left
float64 psi_rad
float64 kappa_radpm
float64 vx_mps
float64 ax_mps2
"""
WPNT_ARRAY_MSG = """\
std_msgs/Header header
Wpnt[] wpnts
"""
WPNT_ARRAY = "f110_msgs/msg/WpntArray"
PATH = "nav_msgs/msg/Path"


@lru_cache(maxsize=1)
def typestore():
    """The ROS 2 Humble typestore with the f110_msgs types registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    types.update(get_types_from_msg(WPNT_MSG, "f110_msgs/msg/Wpnt"))
    types.update(get_types_from_msg(WPNT_ARRAY_MSG, WPNT_ARRAY))
    store.register(types)
    return store


def dds_type_name(ros_type: str) -> str:
    """``f110_msgs/msg/WpntArray`` → ``f110_msgs::msg::dds_::WpntArray_`` (the DDS type name)."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def type_hash(ros_type: str) -> str:
    """The REP-2016 type hash ``RIHS01_<sha256>`` that rmw_zenoh puts in its key expressions."""
    return typestore().hash_rihs01(ros_type)


def _header(stamp_ns: int, frame_id: str):
    ts = typestore()
    Time, Header = ts.types["builtin_interfaces/msg/Time"], ts.types["std_msgs/msg/Header"]
    return Header(stamp=Time(sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000)),
                  frame_id=frame_id)


def wpnt_array_cdr(msg: LineMessage, stamp_ns: int) -> bytes:
    """The line as a CDR-serialized ``f110_msgs/msg/WpntArray`` (little endian, with header)."""
    ts = typestore()
    Wpnt, WpntArray = ts.types["f110_msgs/msg/Wpnt"], ts.types[WPNT_ARRAY]
    c = msg.columns
    rows = np.column_stack([c["s_m"], c["d_m"], c["x_m"], c["y_m"], c["d_right_m"], c["d_left_m"],
                            c["psi_rad"], c["kappa_radpm"], c["vx_mps"], c["ax_mps2"]]).tolist()
    wpnts = [Wpnt(i, *row) for i, row in enumerate(rows)]
    out = WpntArray(header=_header(stamp_ns, msg.meta.frame_id), wpnts=wpnts)
    return bytes(ts.serialize_cdr(out, WPNT_ARRAY))


def path_cdr(msg: LineMessage, stamp_ns: int) -> bytes:
    """The line as a CDR-serialized ``nav_msgs/msg/Path`` (orientation = yaw about z)."""
    ts = typestore()
    T = ts.types
    Pose, PoseStamped = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseStamped"]
    Point, Quaternion = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    header = _header(stamp_ns, msg.meta.frame_id)
    half = 0.5 * msg.columns["psi_rad"]
    qz, qw = np.sin(half).tolist(), np.cos(half).tolist()
    poses = [PoseStamped(header=header, pose=Pose(position=Point(x=x, y=y, z=0.0),
                                                  orientation=Quaternion(x=0.0, y=0.0, z=z, w=w)))
             for x, y, z, w in zip(msg.columns["x_m"].tolist(), msg.columns["y_m"].tolist(), qz, qw)]
    return bytes(ts.serialize_cdr(T[PATH](header=header, poses=poses), PATH))


def decode_wpnt_array(data: bytes) -> tuple[LineMessage, int]:
    """CDR bytes of a ``WpntArray`` → the line (metadata: frame only) and the stamp [ns]."""
    ts = typestore()
    m = ts.deserialize_cdr(data, WPNT_ARRAY)
    fields = ("s_m", "d_m", "x_m", "y_m", "d_right", "d_left", "psi_rad", "kappa_radpm", "vx_mps", "ax_mps2")
    arr = np.array([[getattr(w, f) for f in fields] for w in m.wpnts], float).reshape(-1, len(fields))
    cols = dict(zip(fields, arr.T))
    cols["d_right_m"], cols["d_left_m"] = cols.pop("d_right"), cols.pop("d_left")
    stamp_ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
    return LineMessage(LineMeta(frame_id=m.header.frame_id), cols), stamp_ns


def decode_path(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CDR bytes of a ``nav_msgs/Path`` → x [m], y [m], yaw [rad] arrays."""
    m = typestore().deserialize_cdr(data, PATH)
    p = np.array([[q.pose.position.x, q.pose.position.y, q.pose.orientation.z, q.pose.orientation.w]
                  for q in m.poses], float).reshape(-1, 4)
    return p[:, 0], p[:, 1], 2.0 * np.arctan2(p[:, 2], p[:, 3])
