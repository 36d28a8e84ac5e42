rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    swift.gaps: '{"/swift/imu": [0, 0, 0.0], "/swift/actuators/demand": [0, 0, 0.0],
      "/swift/actuators/state": [0, 0, 0.0]}'
  duration:
    nanoseconds: 149980000000
  files:
  - duration:
      nanoseconds: 29980000000
    message_count: 6361
    path: sil_elevator_loe50_closed_loop_0.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  - duration:
      nanoseconds: 29980000000
    message_count: 6349
    path: sil_elevator_loe50_closed_loop_1.mcap
    starting_time:
      nanoseconds_since_epoch: 30000000000
  - duration:
      nanoseconds: 29980000000
    message_count: 6351
    path: sil_elevator_loe50_closed_loop_2.mcap
    starting_time:
      nanoseconds_since_epoch: 60000000000
  - duration:
      nanoseconds: 29980000000
    message_count: 6351
    path: sil_elevator_loe50_closed_loop_3.mcap
    starting_time:
      nanoseconds_since_epoch: 90000000000
  - duration:
      nanoseconds: 29980000000
    message_count: 6354
    path: sil_elevator_loe50_closed_loop_4.mcap
    starting_time:
      nanoseconds_since_epoch: 120000000000
  message_count: 31766
  relative_file_paths:
  - sil_elevator_loe50_closed_loop_0.mcap
  - sil_elevator_loe50_closed_loop_1.mcap
  - sil_elevator_loe50_closed_loop_2.mcap
  - sil_elevator_loe50_closed_loop_3.mcap
  - sil_elevator_loe50_closed_loop_4.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 7500
    topic_metadata:
      name: /swift/imu
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 7502
    topic_metadata:
      name: /swift/actuators/command
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 7500
    topic_metadata:
      name: /swift/actuators/demand
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 7500
    topic_metadata:
      name: /swift/actuators/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 1764
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  version: 9
