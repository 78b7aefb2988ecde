"""QoS profiles of the semantic map topic, shared by the map server and its subscribers."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["MAP_QOS", "MAP_TOPIC", "GET_MAP_SERVICE"]

#: The map topic and service names (relative, so a namespace applies).
MAP_TOPIC = "semantic_map"
GET_MAP_SERVICE = "get_map"

#: The map is latched: reliable, transient local, depth 1 (a late subscriber gets the last map).
MAP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
