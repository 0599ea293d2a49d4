# sim_node parameters: the single source of its node defaults (the node reads this shipped file
# for its declared defaults; a user file given with --ros-args --params-file overrides any
# subset). Types and read-only flags are in ipmc_motor_ros/settings/sim.py (SimSettings), the
# model's ranges in ipmc_motor_ros/model/limits.py.
# Write doubles with a dot (1.0, not 1): ROS refuses an integer for a double parameter.
# (keyed /**/sim_node: the file applies to sim_node in any namespace)
/**/sim_node:
  ros__parameters:
    # Motor model: a shipped name (paper_stepping, paper_literal) or a path to a motor YAML.
    model_config: paper_stepping
    # physics_rate (Hz of simulated time, an integer multiple of publish_rate) comes from
    # the motor model: 1 / model_config's physics.time_step_s (1000 Hz for paper_stepping).
    publish_rate: 100.0           # Hz of simulated time (state topics, /clock)
    visualization_rate: 10.0      # Hz of wall time (MarkerArray; 0.0 = off)
    visualization_full_mesh: false  # true: every surface triangle (3D); false: mid-lines
    # 1.0 = wall clock; > 1.0 faster; 0.0 = as fast as possible. Not 1.0: /clock is
    # published and every stamp is simulated time (give other nodes use_sim_time:=true).
    real_time_factor: 1.0
    command_timeout: 0.5          # s without a valid phase_voltages -> 0 V (0.0 = off)
    # max_voltage (V, applied voltages clamped to +-max_voltage) comes from the motor
    # model: model_config's drive.max_voltage_v (2.5 V for paper_stepping).
    reject_voltage: 10.0          # V, a command with |U| above this is refused as a fault
    # load_torque (N m on the rotor, changeable while running) comes from the motor model:
    # model_config's rotor.load_torque_nm (0 for the shipped motors).
    encoder_counts_per_rev: 4096
    encoder_noise: 0.0            # counts (standard deviation)
    encoder_seed: 0
    encoder_velocity_filter: 0.05   # s, time constant of the velocity estimate
    actuator_names: [ipmc_1, ipmc_2, ipmc_3, ipmc_4]   # read-only
    frame_id: ''                  # read-only; markers' frame ('': <joint_prefix>motor)
    joint_prefix: ''              # read-only; m1_: joint m1_rotor_joint (urdf --prefix)
    publish_robot_description: true   # read-only; URDF on robot_description (latched)
    start_paused: false           # read-only
    wait_for_subscribers: 0.0     # read-only; s to hold t = 0 for a recorder (0 = off)
    live: false                   # read-only; true: the Foxglove live view (docs/live.md)
    live_host: 127.0.0.1          # read-only; 0.0.0.0 serves every interface
    live_port: 8765               # read-only; 0 = any free port (logged)
    live_driver: driver_node      # read-only; the driver the view's amplitude/period/enabled go to
    live_rate: 20.0               # read-only; Hz (wall) of state messages at most
    live_scene_rate: 10.0         # read-only; Hz (wall) of 3D scene updates at most
    # Faults to inject (all changeable at run time with ros2 param set; docs/faults.md).
    # Per actuator (defaults: healthy): fault.<actuator name>.resistance_factor (1.0),
    # .open_circuit, .short_circuit, .stuck (false), .dehydration_rate (0.0, 1/s).
    fault:
      encoder_dropout: false      # the encoder publishes nothing
      encoder_frozen: false       # it repeats one count
      encoder_noise: 0.0          # counts, on top of encoder_noise
      command_delay: 0.0          # s (simulated) from a phase_voltages to its effect
