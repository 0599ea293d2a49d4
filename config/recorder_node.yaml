# recorder_node parameters (ros2 run ipmc_motor_ros recorder_node --ros-args --params-file ...)
# (keyed /**/recorder_node: the file applies to recorder_node in any namespace)
/**/recorder_node:
  ros__parameters:
    # Bag directory to create; empty: runs/<YYYYmmdd-HHMMSS> under the working directory.
    output: ''
    # Topics to record; relative names resolve in the recorder's namespace.
    topics:
      - joint_states
      - actuator_currents
      - actuator_curvatures
      - actuator_voltages
      - actuator_states
      - encoder
      - visualization
      - phase_voltages
      - /clock
      - /diagnostics
      - /parameter_events       # every parameter change (fault.* injections among them)
    all_topics: false          # record every topic with a publisher instead
    chunk_size: 262144         # bytes of uncompressed chunk; SIGKILL loses at most one chunk
    chunk_interval: 1.0        # s; a chunk is also closed after this long (0: by size only)
    max_file_size: 0           # bytes per .mcap file before splitting to _1, _2 ... (0: never)
    compression: zstd          # zstd, lz4 or none
    discovery_period: 0.2      # s between looks for new topics and publishers
    queue_depth: 1000          # subscription history depth
    max_duration: 0.0          # s of wall time, then stop (0: until SIGINT/SIGTERM)
    status_period: 10.0        # s between progress log lines (0: none)
