# Parameters of the zenoh_bridge node (lang2ltl2_zenoh), at their defaults: the whole graph in
# one place, reachable over zenoh. `make up ZENOH_LISTEN=tcp/127.0.0.1:7447` loads this file
# and sets listen (or connect). For a robot whose grounding runs elsewhere: zenoh_robot.yaml.
/**/zenoh_bridge:
  ros__parameters:
    # zenoh session mode: peer, client or router.
    mode: peer
    # Endpoints, comma-separated; only tcp/127.0.0.1:PORT unless allow_non_loopback.
    listen: ""
    connect: ""
    # Key namespace (lang2ltl2/<it>/...); "" = the node's ROS namespace.
    zenoh_namespace: ""
    # Topics put on zenoh (ROS -> zenoh) and taken from it (zenoh -> ROS).
    export_topics: grounded_ltl,plan,task_status
    import_topics: nl_command
    # Answer lang2ltl2/<namespace>/ground_command with this graph's ground_command service.
    serve_ground_command: true
    # A graph without grounding nodes: ground through another graph's queryable instead.
    ground_over_zenoh: false
    grounding_namespace: ""
    query_timeout_s: 60.0
    max_payload_bytes: 262144
    allow_non_loopback: false
    # zenoh JSON5 configuration applied first (TLS, access control); scouting stays off.
    zenoh_config_file: ""
    executor_threads: 4
