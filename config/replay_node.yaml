# replay_node parameters (ros2 run ipmc_motor_ros replay_node --ros-args --params-file ...)
# (keyed /**/replay_node: the file applies to replay_node in any namespace)
/**/replay_node:
  ros__parameters:
    bag: ''                    # bag directory or .mcap file (required: -p bag:=PATH)
    rate: 1.0                  # playback speed factor
    loop: false                # start over at the end
    start_offset: 0.0          # s of the bag to skip
    topics: ['']               # recorded topics to replay ('' entries ignored; none: all)
    remap: ['']                # from:=to renames of recorded topics
    publish_clock: true        # generate /clock (bag time) when the bag has no /clock topic
    clock_rate: 100.0          # Hz of the generated /clock
    delay: 0.5                 # s to wait after creating the publishers
    wait_for_matched: 0.0      # s to wait for a subscriber on every topic first (0: no wait)
