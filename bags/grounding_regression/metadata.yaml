rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 1405592098
  files:
  - duration:
      nanoseconds: 1405592098
    message_count: 24
    path: grounding_regression.mcap
    starting_time:
      nanoseconds_since_epoch: 1797161672095975610
  message_count: 24
  relative_file_paths:
  - grounding_regression.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1797161672095975610
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 8
    topic_metadata:
      name: /nl_command
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  - message_count: 8
    topic_metadata:
      name: /grounded_ltl
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: lang2ltl2_msgs/msg/GroundedLTL
      type_description_hash: 
        RIHS01_d2451d11bd0a078e7a12067a603a05c66d44aa951f341d90d9d0f06945c1816d
  - message_count: 8
    topic_metadata:
      name: /plan
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: lang2ltl2_msgs/msg/Plan
      type_description_hash: 
        RIHS01_36db7f7f924f83887eeadcef11224ce731f7bb43def5a813d97c04802350330a
  version: 9
