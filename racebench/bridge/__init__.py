"""racebench.bridge: get a line to a car over zenoh, and drive it in simulation.

Library code below the plugin layer (it imports no harness or plugin module). The pieces:

* :mod:`~racebench.bridge.message`: the line message and its JSON encoding;
  :mod:`~racebench.bridge.ros`: its ROS 2 CDR encodings (``f110_msgs/WpntArray``, ``nav_msgs/Path``);
  :mod:`~racebench.bridge.keys`: key expressions and attachments.
* :mod:`~racebench.bridge.session`, :mod:`~racebench.bridge.publisher`,
  :mod:`~racebench.bridge.subscriber`: zenoh sessions, the planner side, the controller side.
* :mod:`~racebench.bridge.model`, :mod:`~racebench.bridge.controller`,
  :mod:`~racebench.bridge.drive`, :mod:`~racebench.bridge.plot`: the simulated car, its
  predictive pure-pursuit controller, closed-loop laps and their metrics, the PNG.

Closed-loop laps: ``racebench.bridge.drive.drive(line, vehicle, laps)``. See docs/bridge.md.
"""

from racebench.bridge.controller import ControllerConfig, LineGeometry, PurePursuit
from racebench.bridge.drive import DriveResult, LapResult
from racebench.bridge.keys import Attachment, default_key, liveliness_key, rmw_zenoh_key, ros2dds_key
from racebench.bridge.message import COLUMNS, SCHEMA, LineMessage, LineMeta, message_from_raceline
from racebench.bridge.model import ModelConfig, SingleTrackModel
from racebench.bridge.publisher import LinePublisher, RosTargets
from racebench.bridge.session import SessionConfig, open_session
from racebench.bridge.subscriber import LineSubscriber, LineUpdate, LinkStats

__all__ = [
    "Attachment", "COLUMNS", "ControllerConfig", "DriveResult", "LapResult", "LineGeometry", "LineMessage", "LineMeta", "LinePublisher", "LineSubscriber", "LineUpdate",
    "LinkStats", "ModelConfig", "PurePursuit", "RosTargets", "SCHEMA", "SingleTrackModel", "SessionConfig", "default_key", "liveliness_key",
    "message_from_raceline", "open_session", "rmw_zenoh_key", "ros2dds_key",
]
