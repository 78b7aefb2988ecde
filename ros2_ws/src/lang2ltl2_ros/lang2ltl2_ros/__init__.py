"""What every Lang2LTL-2 node package shares on the ROS side.

``parameters``: one way to declare a node's parameters from a frozen config dataclass.
``asyncio_bridge``: coroutines on an asyncio loop thread that await rclpy futures without polling.
``qos``: the named QoS profiles of the public contract (map, command/plan streams, pose).
Topic and service names are not here: each package defines its own in its ``names`` module.
"""
