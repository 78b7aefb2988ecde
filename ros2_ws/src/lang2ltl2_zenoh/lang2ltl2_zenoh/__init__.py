"""The Lang2LTL-2 graph across machines over zenoh: the zenoh_bridge node and a ROS-free client.

``core``: zenoh session settings (explicit loopback endpoints, no scouting), key expressions and
the declared allow-lists, CDR encoding and decoding with rosbags; no rclpy.
``client``: ``lang2ltl2 ground --zenoh ENDPOINT`` (ROS-free).
``nodes.zenoh_bridge_node``: the bridge between a ROS graph and zenoh.
"""
