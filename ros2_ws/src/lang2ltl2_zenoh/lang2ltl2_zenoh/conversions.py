"""The one place the bridge's messages meet its core: carried types and failure answers."""

from __future__ import annotations

from typing import Any

from lang2ltl2_msgs.msg import GroundedLTL, Plan, TaskStatus
from lang2ltl2_msgs.srv import GroundCommand
from std_msgs.msg import String

from lang2ltl2_zenoh.names import CROSSING_TOPICS

__all__ = ["MESSAGE_TYPES", "failed_grounding", "failed_response"]

#: The message class of each allow-listed topic (CROSSING_TOPICS gives the type names).
MESSAGE_TYPES: dict[str, Any] = {
    name: {"std_msgs/msg/String": String, "lang2ltl2_msgs/msg/GroundedLTL": GroundedLTL,
           "lang2ltl2_msgs/msg/Plan": Plan, "lang2ltl2_msgs/msg/TaskStatus": TaskStatus}[kind]
    for name, kind in CROSSING_TOPICS.items()
}


def failed_grounding(command: str, error: str, stamp: Any = None) -> GroundedLTL:
    """Return the GroundedLTL of a command that could not be grounded, with its reason."""
    message = GroundedLTL(command=command, success=False, error=error)
    message.header.frame_id = "map"
    if stamp is not None:
        message.header.stamp = stamp
    return message


def failed_response(command: str, error: str, stamp: Any = None) -> GroundCommand.Response:
    """Return the GroundCommand response of a command that could not be grounded."""
    return GroundCommand.Response(
        success=False, error=error, result=failed_grounding(command, error, stamp))
