# driver_node parameters: the single source of its other defaults (the node reads this shipped
# file for its declared defaults; a user file given with --ros-args --params-file overrides
# any subset). Types and choices are in ipmc_motor_ros/settings/driver.py (DriverSettings), the
# drive's ranges in ipmc_motor_ros/model/limits.py.
# Write doubles with a dot (1.0, not 1): ROS refuses an integer for a double parameter.
# The drive itself (amplitude, period, min_period, phase_offsets, max_voltage, max_speed
# and the closed-loop gains kp, ki, kd, advance, handoff_overlap) is a property of the
# motor: those defaults come from the drive: section of the model_config's motor YAML
# (config/models/paper_stepping.yaml: the paper's drive, eq 7, U = 1.0 V, Ts = 12.5 s, so
# no command is needed). Override them with -p or your own --params-file; the node refuses
# to start with them in this shipped file (one source per value).
# (keyed /**/driver_node: the file applies to driver_node in any namespace)
/**/driver_node:
  ros__parameters:
    mode: open_loop               # open_loop | closed_loop (encoder commutation)
    command: velocity             # velocity | position (velocity_command / position_command)
    direction: 1                  # +1 or -1 (phase order)
    ramp_time: 0.0                # s of amplitude ramp-in at start
    output_deadband: 0.0          # V: |U| below it is published as 0 V (0.0 = off)
    control_rate: 100.0           # Hz on the ROS clock (use_sim_time:=true follows /clock)
    model_config: paper_stepping  # the motor the closed loop commutates for (= the sim's)
    max_position: 10000.0         # rad, largest |position_command| accepted
    encoder_timeout: 0.5          # s without an encoder reading in closed loop -> 0 V
    # s in closed loop with less than a quarter stage gained toward the target -> stalled:
    # it holds where it is and reports ERROR on /diagnostics until a new command, a
    # parameter change or ~/enable (0.0 = off)
    stall_timeout: 10.0
    start_enabled: true           # read-only
    wait_for_encoder: false       # read-only; true: nothing until the first encoder reading
    joint_prefix: ''              # read-only; m1_: joint m1_rotor_joint (urdf --prefix)
