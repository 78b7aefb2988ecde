"""Every ROS name the zenoh bridge touches, defined once, relative, and the allow-lists.

Relative names resolve under the bridge node's namespace, like the rest of the graph's. Only
the names below can cross between ROS and zenoh: a bridge configured with any other name
refuses to start, and the bridge declares zenoh entities for exactly the configured names.
"""

from __future__ import annotations

__all__ = [
    "BRIDGE_LIVELINESS_NAME",
    "CROSSING_SERVICES",
    "CROSSING_TOPICS",
    "GROUNDED_LTL_TOPIC",
    "GROUND_COMMAND_SERVICE",
    "KEY_PREFIX",
    "NL_COMMAND_TOPIC",
    "PLAN_TOPIC",
    "TASK_STATUS_TOPIC",
]

#: The public contract's streams (DESIGN.md), relative.
NL_COMMAND_TOPIC = "nl_command"
GROUNDED_LTL_TOPIC = "grounded_ltl"
PLAN_TOPIC = "plan"
TASK_STATUS_TOPIC = "task_status"
#: The public contract's service, relative.
GROUND_COMMAND_SERVICE = "ground_command"

#: Allow-list of topics that may cross, with their ROS 2 interface type (the CDR schema).
CROSSING_TOPICS: dict[str, str] = {
    NL_COMMAND_TOPIC: "std_msgs/msg/String",
    GROUNDED_LTL_TOPIC: "lang2ltl2_msgs/msg/GroundedLTL",
    PLAN_TOPIC: "lang2ltl2_msgs/msg/Plan",
    TASK_STATUS_TOPIC: "lang2ltl2_msgs/msg/TaskStatus",
}
#: Allow-list of services that may cross (as zenoh queryables), with their interface type.
CROSSING_SERVICES: dict[str, str] = {
    GROUND_COMMAND_SERVICE: "lang2ltl2_msgs/srv/GroundCommand",
}

#: First chunk of every key expression the project uses: lang2ltl2/<namespace>/<name>.
KEY_PREFIX = "lang2ltl2"
#: Last chunk of the liveliness token each bridge declares (lang2ltl2/<namespace>/zenoh_bridge).
BRIDGE_LIVELINESS_NAME = "zenoh_bridge"
