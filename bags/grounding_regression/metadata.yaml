rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 15633719274
  files:
  - duration:
      nanoseconds: 15633719274
    message_count: 24
    path: grounding_regression.mcap
    starting_time:
      nanoseconds_since_epoch: 1798066320757637294
  message_count: 24
  relative_file_paths:
  - grounding_regression.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1798066320757637294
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
        RIHS01_a309d1e1f6c0d06d395e08443789e3054b68840574615b3ed5b3d464823b4aaf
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
        RIHS01_c91b30dd0ea8a7ae0a9b374141af3ebe47c6e0a4137fe537f3f4bd4dcce2293e
  version: 9
